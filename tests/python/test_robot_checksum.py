# SPDX-License-Identifier: MIT
"""Robot files' checksums from Python: the shipped robots verify, an edit without re-stamping
is a ValueError naming the field and both values, a missing checksum is refused unless
allow_unstamped=True (then a UserWarning)."""
import json
import random
from pathlib import Path

import pytest

import dualmotor as dm

ROBOTS = Path(__file__).resolve().parents[2] / "robots"
FILES = sorted(ROBOTS.glob("*.json"))


@pytest.mark.parametrize("path", FILES, ids=[p.name for p in FILES])
def test_shipped_robot_checksum_verifies(path):
    r = dm.load_robot(str(path))
    stamp = json.loads(path.read_text())["checksum"]
    assert stamp == "0x%08x" % dm.robot_checksum(r)


def _leaves(obj, prefix=()):
    for k, v in obj.items():
        if isinstance(v, dict):
            yield from _leaves(v, prefix + (k,))
        elif isinstance(v, (int, float)) and not isinstance(v, bool) and k != "note":
            yield prefix + (k,)


def test_edited_lift_number_without_restamp_is_value_error():
    text = (ROBOTS / "prototype.json").read_text()
    doc = json.loads(text)
    stamp = doc["checksum"]
    rng = random.Random(13)
    numbers = list(_leaves(doc["lift"]))
    assert len(numbers) > 100
    for path in rng.sample(numbers, 25):
        edited = json.loads(text)
        node = edited["lift"]
        for k in path[:-1]:
            node = node[k]
        v = node[path[-1]]
        if isinstance(v, int):  # a count stays an integer (a fraction would be a type error)
            node[path[-1]] = v + 1
        else:
            node[path[-1]] = v * 1.05 if v != 0 else 0.5
        edited_text = json.dumps(edited, indent=2)
        with pytest.raises(ValueError) as e:
            dm.Robot.from_json(edited_text, "edited.json")
        msg = str(e.value)
        assert 'checksum = "%s" (found in the file) but expected "0x' % stamp in msg, path
        assert "dualmotor robot --stamp edited.json" in msg
        # allow_unstamped does not accept a wrong checksum.
        with pytest.raises(ValueError, match="found in the file"):
            dm.Robot.from_json(edited_text, "edited.json", allow_unstamped=True)


def test_missing_checksum_refused_unless_allowed(tmp_path):
    doc = json.loads((ROBOTS / "prototype.json").read_text())
    del doc["checksum"]
    f = tmp_path / "unstamped.json"
    f.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="checksum is missing"):
        dm.load_robot(str(f))
    with pytest.warns(UserWarning, match="unstamped.json: checksum is missing"):
        r = dm.load_robot(str(f), allow_unstamped=True)
    assert r == dm.load_robot(str(ROBOTS / "prototype.json"))


def test_saved_robot_is_stamped(tmp_path):
    r = dm.prototype_robot()
    r.lift.transfer_speed = 0.03
    f = tmp_path / "r.json"
    r.save(str(f))
    assert json.loads(f.read_text())["checksum"] == "0x%08x" % dm.robot_checksum(r)
    assert dm.load_robot(str(f)) == r
