# SPDX-License-Identifier: MIT
"""Hostile JSON through the Python bindings (issue 13, "Bad input"): numbers beyond the double
range, duplicate keys, out-of-range enumerations and absurd configuration values are a
ValueError that names the field, never another exception type or a silently mapped value."""

import pytest

import dualmotor as dm

SCENARIO = '{"name": "s", "phases": [{"kind": "hold", "duration": 1}]}'
ROBOT = '{"schema": "dualmotor.robot/1", "name": "r", "lift": {"actuator": {%s}}, "sim": {}}'


def test_reference_texts_load():
    dm.Scenario.from_json(SCENARIO)  # no exception
    with pytest.warns(UserWarning, match="checksum is missing"):
        assert dm.Robot.from_json(ROBOT % "", allow_unstamped=True).name == "r"


@pytest.mark.parametrize("number", ["1e400", "-1e400", "1e309"])
def test_number_beyond_double_range_is_value_error(number):
    text = '{"name": "s", "sim": {"duration": %s}, "phases": []}' % number
    with pytest.raises(ValueError, match=r"sim\.duration is outside the double range"):
        dm.Scenario.from_json(text)
    with pytest.raises(ValueError, match=r"lift\.actuator\.R1 is outside the double range"):
        dm.Robot.from_json(ROBOT % ('"R1": %s' % number), "r.json")


def test_duplicate_keys_are_value_error():
    with pytest.raises(ValueError, match="name appears twice"):
        dm.Scenario.from_json('{"name": "a", "name": "b", "phases": []}')
    with pytest.raises(ValueError, match=r"lift\.actuator\.R1 appears twice"):
        dm.Robot.from_json(ROBOT % '"R1": 600, "R1": 601')


def test_unknown_enumeration_names_are_refused():
    with pytest.raises(ValueError, match='phases\\[0\\]\\.kind = "jump" is not a phase kind'):
        dm.Scenario.from_json('{"name": "s", "phases": [{"kind": "jump", "duration": 1}]}')
    with pytest.raises(ValueError, match=r"lift\.detector_kind"):
        dm.Robot.from_json(ROBOT.replace('{%s}', '{}, "detector_kind": 7'))


def test_absurd_configuration_values_are_refused_with_the_range():
    with pytest.raises(ValueError, match=r"lift\.actuator\.brake\.max_torque = 1e\+308 is outside "
                                         r"the valid range \(0, 10000\]"):
        dm.Robot.from_json(ROBOT % '"brake": {"max_torque": 1e308}')


def test_nesting_and_size_limits():
    deep = '{"name": "s", "note": ' + "[" * 40 + "]" * 40 + "}"
    with pytest.raises(ValueError, match="nesting deeper than 32 levels"):
        dm.Scenario.from_json(deep)
    huge = '{"name": "s", "description": "' + "x" * (2 << 20) + '"}'
    with pytest.raises(ValueError, match="at most 1048576"):
        dm.Scenario.from_json(huge)
