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


# ---- read-only results, scenario sections and log columns: the same field lists --------------
READONLY = {
    "Capabilities": {"hf_max_force", "hf_continuous_force", "hf_loaded_speed", "hf_no_load_speed",
                     "hf_reflected_inertia", "hs_nominal_force", "hs_peak_force",
                     "hs_nominal_speed", "hs_peak_speed", "hs_reflected_inertia",
                     "brake_max_force"},
    "Kinematics": {"R1", "R2", "r"},
    "Transition": {"from_mode", "event", "guard", "to_mode"},
}


def _readonly_instances():
    p = dm.prototype_params()
    return {"Capabilities": dm.capabilities(p), "Kinematics": dm.Kinematics(p),
            "Transition": dm.transitions()[3]}


@pytest.mark.parametrize("name", sorted(READONLY))
def test_every_field_of_the_read_only_structs_is_reachable_from_python(name):
    obj = _readonly_instances()[name]
    cls = type(obj)
    d = obj.to_dict()
    assert set(d) == READONLY[name]  # the names written here by hand, an independent list
    for f, v in d.items():
        prop = cls.__dict__[f]
        assert isinstance(prop, property), f"{name}.{f}"
        assert re.search(r"\[[^\]]+\]$", prop.__doc__ or ""), f"{name}.{f}: no unit"
        got = getattr(obj, f)
        assert (got.name if hasattr(type(got), "__members__") else got) == v
        with pytest.raises(AttributeError):
            setattr(obj, f, got)  # computed results: read-only


def test_read_only_values_are_the_closed_forms():
    p = dm.prototype_params()
    k = dm.Kinematics(p)
    assert (k.R1, k.R2, k.r) == (p.R1, p.R2, p.r)
    c = dm.capabilities(p)
    assert c.brake_max_force == pytest.approx(p.R2 * p.brake.max_torque / p.r, rel=1e-12)
    assert c.hs_reflected_inertia == pytest.approx(p.em2.inertia * p.R2 ** 2 / p.r ** 2,
                                                   rel=1e-12)
    assert c.hf_reflected_inertia == pytest.approx(p.em1.inertia * p.R1 ** 2 / p.r ** 2,
                                                   rel=1e-12)
    t = dm.transitions()[3]  # Transfer --switch_to_assistance [assistance_allowed]--> Assistance
    assert t.to_dict() == {"from_mode": "TRANSFER", "event": "SWITCH_TO_ASSISTANCE",
                           "guard": "ASSISTANCE_ALLOWED", "to_mode": "ASSISTANCE"}
    assert "Capabilities(hf_max_force=" in repr(c)


def _changed(v, k):
    if isinstance(v, bool):
        return not v
    if isinstance(v, int) and not hasattr(type(v), "__members__"):
        return v + k + 1
    if isinstance(v, float):
        return v * 2.0 if v else 0.5  # exact in binary
    return None


def test_every_scenario_section_field_set_in_python_reaches_the_json_file_and_back():
    base = dm.builtin_scenario("complete_trial")
    read_back = 0
    total = 0
    for section in ("patient", "controller", "sim"):
        for k, (name, value) in enumerate(getattr(base, section).to_dict().items()):
            total += 1
            s = dm.Scenario.from_json(base.to_json())
            sec = getattr(s, section)
            if name == "algorithm":
                new = dm.ForceAlgorithm.PID if sec.algorithm != dm.ForceAlgorithm.PID \
                    else dm.ForceAlgorithm.OPEN_LOOP
            else:
                new = _changed(value, k)
            setattr(sec, name, new)
            setattr(s, section, sec)
            doc = json.loads(s.to_json())  # written by C++ from the struct Python changed
            assert name in doc[section], f"{section}.{name}"
            if name == "algorithm":
                want = "pid" if new == dm.ForceAlgorithm.PID else "open_loop"
            else:
                want = new
            assert doc[section][name] == want, f"{section}.{name}"
            try:
                again = dm.Scenario.from_json(s.to_json())
            except ValueError as e:  # an invalid changed value: refused naming the field
                assert f"{section}.{name}" in str(e)
                continue
            read_back += 1
            assert getattr(getattr(again, section), name) == new
    assert read_back >= total - 1  # patient.hanging = True is invalid with phases


def test_every_log_column_is_in_a_recorded_log():
    cols = dm.log_columns()
    names = [c[0] for c in cols]
    assert len(names) == len(set(names)) > 30
    for name, unit, doc in cols:
        assert unit and doc, name
    s = dm.builtin_scenario("complete_trial")
    s.phases = []
    s.events = []
    s.sim.duration = 0.2
    log = dm.run_scenario(s, lift_config=dm.LiftConfig.prototype())
    assert list(log) == names  # every listed column, in order, and nothing else
    assert all(len(v) == len(log["time"]) > 10 for v in log.values())
    # plotting.py and the docs read these by name
    for n in ("time", "mode", "force_true", "force_measured", "force_desired", "v_ref", "mass"):
        assert n in names
