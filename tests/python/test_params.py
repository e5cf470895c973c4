# SPDX-License-Identifier: MIT
"""Every configuration/result struct round-trips through dict and pickle, and copies."""
import copy
import inspect
import math
import pickle

import numpy as np
import pytest

import dualmotor as dm
from dualmotor import _dualmotor

STRUCTS = sorted(
    name for name, obj in inspect.getmembers(_dualmotor, inspect.isclass)
    if hasattr(obj, "to_dict") and hasattr(obj, "from_dict") and name != "Trajectory"
    and name != "Scenario")


def _default(cls):
    return cls()


def _perturbed(obj):
    """A copy with every float field changed (nested structs too), to see the values travel."""
    d = obj.to_dict()

    def bump(x):
        if isinstance(x, dict):
            return {k: bump(v) for k, v in x.items()}
        if isinstance(x, bool) or not isinstance(x, float):
            return x
        return x * 1.25 + 0.5 if math.isfinite(x) else x

    return type(obj).from_dict(bump(d))


def test_the_struct_list_is_complete():
    for name in ("ActuatorParams", "LiftConfig", "PidConfig", "ForceControlConfig", "SimConfig",
                 "PlantConfig", "FallArrestConfig", "LuGreConfig", "SafetyConfig", "FsmConfig",
                 "WeighingConfig", "BrakeCalibration", "FrictionSweepOptions", "TrialResult",
                 "Measurements", "Command", "OperatorInput", "LiftStatus", "Phase"):
        assert name in STRUCTS


@pytest.mark.parametrize("name", STRUCTS)
def test_dict_and_pickle_round_trip(name):
    cls = getattr(dm, name)
    for obj in (_default(cls), _perturbed(_default(cls))):
        d = obj.to_dict()
        assert type(obj).from_dict(d) == obj
        assert pickle.loads(pickle.dumps(obj)) == obj
        assert copy.deepcopy(obj) == obj
        assert copy.copy(obj) == obj
        assert repr(obj).startswith(name + "(")
    p = _perturbed(_default(cls))
    if p.to_dict() != _default(cls).to_dict():
        assert p != _default(cls)  # the round trips above were not vacuous


def test_prototype_configs_round_trip_with_nested_values():
    lc = dm.LiftConfig.prototype(dm.ForceAlgorithm.FRICTION_COMP_OFFSET)
    d = lc.to_dict()
    assert d["algorithm"] == "FRICTION_COMP_OFFSET"
    assert d["force"]["pid"]["anti_windup"] == "BACK_CALCULATION"
    assert dm.LiftConfig.from_dict(d) == lc
    sc = dm.prototype_sim_config(3)
    sc.plant.trajectory = dm.Trajectory([0, 1, 2], [0.5, 0.9, 0.9], [0, 0.1, 0])
    back = pickle.loads(pickle.dumps(sc))
    assert back == sc and len(back.plant.trajectory) == 3
    assert dm.SimConfig.from_dict(sc.to_dict()).plant.trajectory == sc.plant.trajectory
    assert math.isinf(dm.PatientConfig().to_dict()["fall_time"])


def test_list_fields_round_trip_as_lists_of_dicts():
    ident = dm.FrictionIdentification(points=[dm.FrictionPoint(v0=0.1, load=150.0),
                                              dm.FrictionPoint(v0=-0.2, offset=True)])
    d = ident.to_dict()
    assert d["points"][1] == dm.FrictionPoint(v0=-0.2, offset=True).to_dict()
    back = dm.FrictionIdentification.from_dict(d)
    assert back == ident and isinstance(back.points[0], dm.FrictionPoint)
    opts = dm.FrictionSweepOptions(speeds=[0.1, 0.2])
    assert pickle.loads(pickle.dumps(opts)).speeds == [0.1, 0.2]


def test_scenarios_round_trip_through_their_file_format():
    for name in dm.builtin_scenario_names():
        s = dm.builtin_scenario(name)
        assert dm.Scenario.from_dict(s.to_dict()) == s
        assert pickle.loads(pickle.dumps(s)) == s
        assert dm.Scenario.from_json(s.to_json()) == s
    s = dm.builtin_scenario("fall")
    t = copy.deepcopy(s)
    t.patient.mass = 90.0
    assert t != s and s.patient.mass == 70.0
    phases = t.phases
    phases[0].duration = 3.0
    t.phases = phases
    assert t.phases[0].duration == 3.0


def test_enums_by_name_and_unknown_names():
    p = dm.PidConfig.from_dict({"anti_windup": "CLAMPING"})
    assert p.anti_windup == dm.AntiWindup.CLAMPING
    with pytest.raises(ValueError, match="unknown value 'SOMETIMES' for field 'anti_windup'"):
        dm.PidConfig.from_dict({"anti_windup": "SOMETIMES"})


def test_recorder_like_numpy_values_are_accepted_by_fields():
    p = dm.ActuatorParams(R1=np.float64(500.0))
    assert p.R1 == 500.0
