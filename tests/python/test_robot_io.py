# SPDX-License-Identifier: MIT
"""Robot description files from Python: load_robot, Robot.to_json, errors, and every field of
every field list reachable both through the bindings and through the JSON file."""
import json
import math
from pathlib import Path

import pytest

import dualmotor as dm

ROBOTS = Path(__file__).resolve().parents[2] / "robots"


def test_prototype_file_is_the_prototype():
    r = dm.load_robot(str(ROBOTS / "prototype.json"))
    assert isinstance(r, dm.Robot)
    assert r.name == "prototype"
    assert r.lift == dm.LiftConfig.prototype()
    assert r.sim == dm.prototype_sim_config()


def test_second_robot_loads_and_round_trips():
    r = dm.load_robot(str(ROBOTS / "alt_333_16.json"))
    assert (r.lift.actuator.R1, r.lift.actuator.R2, r.lift.actuator.r) == (333.0, 16.0, 0.05)
    assert r.lift.validate() == [] and r.sim.validate() == []
    again = dm.Robot.from_json(r.to_json())
    assert again == r
    assert again.to_json() == r.to_json()
    caps = dm.capabilities(r.lift.actuator)
    assert caps.hs_reflected_inertia == pytest.approx(8.0)


@pytest.mark.parametrize("old,new,message", [
    ('"R1": 600.0', '"R1": -1.0', "lift.actuator.R1 = -1 is outside the valid range"),
    ('"R1": 600.0', '"R9": 600.0', "lift.actuator.R9 is not a field of lift.actuator"),
    ('"R1": 600.0', '"R1": 600.0, "R1": 1.0', "lift.actuator.R1 appears twice"),
    ('"R1": 600.0', '"R1": 1e999', "lift.actuator.R1 is outside the double range"),
    ('"seed": 1', '"seed": -1', "sim.seed = -1 is outside the valid range"),
])
def test_errors_are_value_errors_naming_the_path(old, new, message):
    text = dm.prototype_robot().to_json()
    assert old in text
    with pytest.raises(ValueError, match=message.replace("[", r"\[")):
        dm.Robot.from_json(text.replace(old, new, 1), "t.json")


def test_unreadable_file_is_a_value_error(tmp_path):
    with pytest.raises(ValueError, match="cannot open the robot file"):
        dm.load_robot(str(tmp_path / "none.json"))


def _keys(d, prefix=""):
    out = set()
    for k, v in d.items():
        out.add(prefix + k)
        if isinstance(v, dict):
            out |= _keys(v, prefix + k + ".")
    return out


def test_python_fields_are_the_json_fields():
    """The bound classes and the robot file come from the same field lists."""
    r = dm.prototype_robot()
    doc = json.loads(r.to_json())
    lift_py = _keys(r.lift.to_dict())
    assert lift_py == _keys(doc["lift"])
    sim_py = {k for k in _keys(r.sim.to_dict()) if not k.startswith("plant.trajectory.")}
    sim_json = _keys(doc["sim"])
    # The JSON writes sim.plant.actuator only where it differs from lift.actuator; the
    # trajectory belongs to the scenario, not to the robot.
    act = {"plant.actuator." + k for k in _keys(r.lift.actuator.to_dict())}
    assert sim_py - act - {"plant.trajectory"} == sim_json - act
    assert sim_json & act <= act


def _leaves(obj, path=()):
    for name, v in obj.to_dict().items():
        if name == "trajectory":  # the scenario's, not the robot's
            continue
        child = getattr(obj, name)
        if isinstance(v, dict):
            yield from _leaves(child, path + (name,))
        elif isinstance(v, float) and not isinstance(v, bool):
            yield path + (name,)


def _get(obj, path):
    for p in path:
        obj = obj[p] if isinstance(obj, dict) else getattr(obj, p)
    return obj


def test_every_float_field_set_in_python_reaches_the_json_file():
    r = dm.prototype_robot()
    paths = [("lift",) + p for p in _leaves(r.lift)] + \
            [("sim",) + p for p in _leaves(r.sim)]
    assert len(paths) > 150
    for k, p in enumerate(paths):
        setattr(_get(r, p[:-1]), p[-1], 1000.0 + k + 1.0 / 3.0)
    doc = json.loads(r.to_json())  # written by C++ from the structs Python changed
    for k, p in enumerate(paths):
        assert _get(doc, p) == 1000.0 + k + 1.0 / 3.0, ".".join(p)


def test_docstrings_come_from_the_field_lists():
    assert dm.ActuatorParams.r.__doc__ == "drum radius [m]"
    assert "[s]" in dm.ServoParams.delay.__doc__
    assert math.isfinite(dm.prototype_robot().lift.actuator.r)


# ---- every bound struct, not only the robot file's --------------------------------------------
import inspect  # noqa: E402
import pickle  # noqa: E402
import re  # noqa: E402

def _is_struct(c):
    """A class bound by StructBinder: to_dict/from_dict over its field-list attributes."""
    if not (hasattr(c, "to_dict") and hasattr(c, "from_dict")):
        return False
    return all(isinstance(c.__dict__.get(k), property) for k in c().to_dict())


STRUCTS = [c for _, c in inspect.getmembers(dm._dualmotor, inspect.isclass) if _is_struct(c)]


def test_the_field_lists_bind_the_io_and_status_structs():
    names = {c.__name__ for c in STRUCTS}
    for n in ("Measurements", "Command", "PidOutput", "ForceControlInput", "ForceControlOutput",
              "ServoPulse", "BrakeAngle", "BrakeFit", "FallDetection", "BrakeLawOutput",
              "FallArrestInput", "FallArrestOutput", "ArrestPlan", "WeighingResult", "Refusal",
              "FsmLimits", "GuardInputs", "FsmOutcome", "SafetyFault", "OperatorInput",
              "LiftStatus", "DynamicsInput", "FitResult", "Phase", "OperatorEvent",
              "PatientSpec", "ControllerSpec", "SimSpec", "TrajectoryBuild", "FrictionPoint",
              "FrictionIdentification", "BrakeIdentification", "Identification", "TrialResult",
              "FallStats", "AssistanceStats", "FidelityRow", "FallRow", "Participant"):
        assert n in names, n
    assert len(STRUCTS) > 60


@pytest.mark.parametrize("cls", STRUCTS, ids=lambda c: c.__name__)
def test_every_field_of_every_bound_struct_is_reachable_from_python(cls):
    """Each field is a documented attribute (list doc + [unit]); every scalar set from Python is
    read back, survives to_dict/from_dict and pickling, and nothing else changes."""
    obj = cls()
    d = obj.to_dict()
    assert d, cls.__name__
    changed = {}
    for k, name in enumerate(d):
        prop = cls.__dict__[name]
        assert isinstance(prop, property), f"{cls.__name__}.{name}"
        if name == "trajectory":  # the one hand-bound member (PlantConfig): the scenario's
            continue
        assert re.search(r"\[[^\]]+\]$", prop.__doc__ or ""), f"{cls.__name__}.{name}: no unit"
        v = getattr(obj, name)
        if isinstance(v, bool):
            new = not v
        elif isinstance(v, int) and not hasattr(type(v), "__members__"):
            new = v + k + 1
        elif isinstance(v, float):
            new = 1000.0 + k + 0.25  # exact in float and double
        else:
            continue
        setattr(obj, name, new)
        assert getattr(obj, name) == new, f"{cls.__name__}.{name}"
        changed[name] = new
    for name, new in changed.items():
        assert getattr(obj, name) == new, f"{cls.__name__}.{name} overwritten by another field"
    again = cls.from_dict(obj.to_dict())
    assert repr(again) == repr(obj)  # repr: NaN defaults compare equal
    assert repr(pickle.loads(pickle.dumps(obj))) == repr(obj)
    if changed:
        assert repr(obj) != repr(cls())
