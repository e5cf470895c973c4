# SPDX-License-Identifier: MIT
"""Error paths: invalid configuration -> ValueError naming the field and the range; wrong types
-> TypeError; NaN, huge values and wrong shapes never crash the interpreter."""
import math

import numpy as np
import pytest

import dualmotor as dm

P = dm.prototype_params()

RANGE = r"is outside the valid range"


@pytest.mark.parametrize("make, pattern", [
    (lambda: dm.LowPass1(dm.FirstOrderConfig(cutoff=0.0)), r"filter\.cutoff = 0 " + RANGE),
    (lambda: dm.LowPass2(dm.SecondOrderConfig(damping=20.0)), r"filter\.damping = 20 " + RANGE),
    (lambda: dm.Derivative(dm.DerivativeConfig(time_constant=-1)), r"derivative\.time_constant"),
    (lambda: dm.LuGre(dm.LuGreConfig(Fs=0.01)), r"lugre\.Fs = 0\.01 " + RANGE),
    (lambda: dm.Pid(dm.PidConfig(output_min=1, output_max=0)), r"pid\.output_max = 0 " + RANGE),
    (lambda: dm.Pid(dm.PidConfig(kp=math.nan)), r"pid\.kp = nan " + RANGE),
    (lambda: dm.ForceController(dm.ForceControlConfig(dob_cutoff=-2), P), r"dob_cutoff"),
    (lambda: dm.FallDetector(dm.FallDetectorConfig(v_detect=0.1, hysteresis=0.2)),
     r"fall_detector\.hysteresis = 0\.2 " + RANGE),
    (lambda: dm.FallArrest(dm.FallArrestConfig(k=-1), P, dm.BrakeCalibration()),
     r"fall_arrest\.k = -1 " + RANGE),
    (lambda: dm.BrakeLaw(dm.BrakeLawConfig(a_d=50), P), r"law\.a_d = 50 " + RANGE),
    (lambda: dm.Weighing(dm.WeighingConfig(min_samples=1)), r"weighing\.min_samples = 1 "),
    (lambda: dm.ModeFsm(dm.FsmConfig(mass_max=10)), r"fsm\.mass_max = 10 " + RANGE),
    (lambda: dm.SafetyMonitor(dm.SafetyConfig(dt_max=1e-5), P), r"safety\.dt_max"),
    (lambda: dm.LiftController(dm.LiftConfig(transfer_speed=5.0)), r"lift\.transfer_speed = 5"),
    (lambda: dm.SimulatedActuator(dm.SimConfig(seed=1, plant=dm.PlantConfig(dt=1.0))),
     r"plant\.dt = 1 " + RANGE),
    (lambda: dm.Kinematics(dm.ActuatorParams(r=-1)), r"actuator\.r = -1 " + RANGE),
])
def test_invalid_configuration_raises_value_error_naming_field_and_range(make, pattern):
    with pytest.raises(ValueError, match=pattern):
        make()


def test_validate_lists_every_problem_and_check_raises():
    c = dm.LiftConfig.prototype()
    assert c.validate() == []
    c.transfer_speed = -1.0
    c.force.dob_cutoff = 0.0
    msgs = c.validate()
    assert len(msgs) >= 2 and any("transfer_speed" in m for m in msgs)
    with pytest.raises(ValueError, match="dob_cutoff"):
        c.check()
    lc = dm.LiftController()
    with pytest.raises(ValueError, match="transfer_speed"):
        lc.configure(c)
    assert lc.config == dm.LiftConfig.prototype()  # the old configuration is kept


def test_scenario_errors_name_the_field_path():
    d = dm.builtin_scenario("sit_to_stand").to_dict()
    d["phases"][1]["duration"] = -1
    with pytest.raises(ValueError, match=r"phases\[1\]\.duration = -1"):
        dm.Scenario.from_dict(d)
    d = dm.builtin_scenario("sit_to_stand").to_dict()
    d["patient"]["weight"] = 70
    with pytest.raises(ValueError, match="weight"):
        dm.Scenario.from_dict(d)
    with pytest.raises(ValueError, match="sit_to_stand"):
        dm.builtin_scenario("no_such_scenario")  # lists the known names
    with pytest.raises(ValueError):
        dm.load_scenario("/nonexistent/file.json")
    with pytest.raises(ValueError):
        dm.Scenario.from_json("{not json")
    s = dm.builtin_scenario("fall")
    with pytest.raises(ValueError, match="phase_count"):
        s.phases = [dm.Phase()] * 49
    with pytest.raises(ValueError, match="unknown controller 'z'"):
        dm.parse_algorithm("z")


def test_wrong_types_raise_type_error():
    with pytest.raises(TypeError):
        dm.Pid("gains")
    with pytest.raises(TypeError):
        dm.PidConfig(kp="fast")
    with pytest.raises(TypeError, match="unknown field 'gain'"):
        dm.PidConfig(gain=1.0)
    with pytest.raises(TypeError):
        dm.LiftController().step(dm.Command(), dm.OperatorInput(), 0.004)
    with pytest.raises(TypeError):
        dm.run_scenario("fall")
    with pytest.raises(TypeError):
        dm.run_scenario(dm.builtin_scenario("fall"), lift_config=dm.PidConfig())
    with pytest.raises(TypeError):
        dm.PidConfig.from_dict([1, 2])
    with pytest.raises(TypeError):
        dm.LowPass1().run(["a", "b"], 0.01)
    with pytest.raises(TypeError):
        dm.Measurements(faults=-1)


def test_wrong_shapes_and_lengths_raise_value_error():
    with pytest.raises(ValueError, match="one-dimensional"):
        dm.LowPass1().run(np.ones((3, 3)), 0.01)
    with pytest.raises(ValueError, match="same length"):
        dm.fit_tanh_friction([1, 2, 3], [1, 2], [1, 2, 3])
    with pytest.raises(ValueError, match="same length"):
        dm.fit_brake_calibration([1, 2, 3], [1, 2])
    with pytest.raises(ValueError, match="length"):
        dm.LuGre().run(np.ones(4), np.ones(3), 0.001)
    with pytest.raises(ValueError, match=r"dt = .* \(0, inf\)"):
        dm.LowPass1().run(np.ones(3), 0.0)
    with pytest.raises(ValueError):
        dm.Trajectory([0, 1], [0, 1], [0])
    with pytest.raises(ValueError, match="times must increase"):
        dm.Trajectory([0, 0], [0, 1], [0, 0])
    with pytest.raises(ValueError):
        dm.SimulatedActuator().advance(math.nan)


def test_nan_and_huge_inputs_do_not_crash():
    lp = dm.LowPass2()
    y = lp.run(np.array([1e308, -1e308, math.nan, math.inf, 1.0]), 1e-3)
    assert y.shape == (5,)
    f = dm.TanhFriction()
    assert math.isnan(f.torque(math.nan, 0.0))
    assert np.isfinite(f.torque(1e300, 1e300)) or True  # may overflow to inf, must not crash
    fit = dm.fit_tanh_friction([1, math.nan, 3, 4], [1, 2, 3, 4], [1, 2, 3, 4])
    assert not fit.ok
    fit = dm.fit_tanh_friction([], [], [])
    assert not fit.ok
    k = dm.Kinematics(P)
    assert np.isnan(k.output_speed(math.nan, 1.0))
    # A gain at the double range is refused with the field and its range, not run to inf.
    with pytest.raises(ValueError, match=r"kp = 1e\+308 is outside the valid range"):
        dm.Pid(dm.PidConfig(kp=1e308, output_min=-1e308, output_max=1e308))
    pid = dm.Pid(dm.PidConfig(kp=1e6, output_min=-1e6, output_max=1e6))
    out = pid.step(1e308, -1e308, 0.0, 0.01)
    assert out.input_rejected and math.isfinite(out.output)
    sim = dm.SimulatedActuator()
    sim.write(dm.Command(em2_torque=math.nan, em1_velocity=math.inf, brake_angle=math.nan))
    sim.advance(0.004)
    assert sim.plant.nonfinite_commands >= 2 and math.isfinite(sim.plant.x0)
    sim.write(dm.Command(em2_torque=1e300))
    sim.advance(0.004)
    assert math.isfinite(sim.plant.v0)
    with pytest.raises(ValueError):
        dm.Recorder(capacity=1 << 40)
