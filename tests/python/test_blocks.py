# SPDX-License-Identifier: MIT
"""Each block's step through the bindings against an independent numpy computation or the
closed-form response (never against a copy of the C++ code)."""
import math

import numpy as np
import pytest

import dualmotor as dm

G = 9.80665


# ---- friction -------------------------------------------------------------------------------
def test_tanh_friction_matches_the_paper_formula():
    f = dm.TanhFriction(b=7e-4, c=0.04, d=3e-4, w_s=1.5)
    rng = np.random.default_rng(1)
    w = rng.uniform(-200, 200, 500)
    load = rng.uniform(-300, 900, 500)
    expected = (7e-4 * np.abs(w) + 0.04 + 3e-4 * np.abs(load)) * np.tanh(w / 1.5)
    np.testing.assert_allclose(f.torque(w, load), expected, rtol=1e-13, atol=1e-15)
    assert np.all(f.torque(w, load) * w >= 0)  # dissipative
    assert np.all(np.abs(f.torque(w, load)) <= f.max_torque(900, 200) + 1e-12)


def test_stribeck_and_coulomb_viscous_formulas():
    s = dm.Stribeck(Fc=0.05, Fs=0.09, ws=2.0, delta=2.0, b=1e-3, mu_load=1e-4)
    w = np.linspace(-30, 30, 301)
    load = 250.0
    fc, fs = 0.05 + 1e-4 * load, 0.09 + 1e-4 * load
    expected = (fc + (fs - fc) * np.exp(-(np.abs(w) / 2.0) ** 2)) * np.sign(w) + 1e-3 * w
    np.testing.assert_allclose(s.torque(w, load), expected, rtol=1e-13, atol=1e-15)
    cv = dm.CoulombViscous(Fc=0.1, b=2e-3, w_s=0.0)
    np.testing.assert_allclose(cv.torque(w, 0.0), 0.1 * np.sign(w) + 2e-3 * w, rtol=1e-14)


def test_lugre_bristle_state_follows_the_exact_exponential():
    cfg = dm.LuGreConfig(Fc=0.05, Fs=0.08, ws=2.0, sigma0=50.0, sigma1=0.0, b=0.0)
    f = dm.LuGre(cfg)
    dt, w = 1e-3, 0.02
    g = 0.05 + 0.03 * math.exp(-((w / 2.0) ** 2))
    z_ss = g / 50.0
    n = 200
    tau = f.run(np.full(n, w), [0.0], dt)
    k = np.arange(1, n + 1)
    z_expected = z_ss * (1 - np.exp(-50.0 * w * k * dt / g))
    assert f.z == pytest.approx(z_expected[-1], rel=1e-12)
    # Mean torque over step k: sigma0 * mean of z over the step (sigma1 = b = 0).
    x = 50.0 * w * dt / g
    z0 = np.concatenate(([0.0], z_expected[:-1]))
    mean_z = z_ss + (z0 - z_ss) * (1 - np.exp(-x)) / x
    np.testing.assert_allclose(tau, 50.0 * mean_z, rtol=1e-10)
    # Settles to the Stribeck curve with the same parameters.
    f.run(np.full(20000, w), [0.0], dt)
    assert f.torque(w, 0.0) == pytest.approx(cfg.stribeck().torque(w, 0.0), rel=1e-6)


def test_friction_fit_recovers_known_parameters_within_its_standard_errors():
    rng = np.random.default_rng(5)
    w = rng.uniform(-60, 60, 400)
    load = rng.choice([100.0, 150.0, 250.0], 400)
    true = dm.TanhFriction(b=6e-4, c=0.05, d=2e-4)
    tau = true.torque(w, load) + rng.normal(0, 2e-3, 400)
    fit = dm.fit_tanh_friction(w, load, tau, w_s=1.0)
    assert fit.ok
    for name in ("b", "c", "d"):
        err = abs(getattr(fit.params, name) - getattr(true, name))
        se = getattr(fit, "std_error_" + name)
        assert err < 4 * se, f"{name}: error {err} > 4 standard errors {se}"
    assert fit.rms_residual == pytest.approx(2e-3, rel=0.15)


# ---- filters --------------------------------------------------------------------------------
def test_lowpass1_step_response_is_exact_at_the_samples():
    fc, dt = 5.0, 0.004
    f = dm.LowPass1(dm.FirstOrderConfig(cutoff=fc))
    y = f.run(np.ones(300), dt)
    t = dt * np.arange(1, 301)
    np.testing.assert_allclose(y, 1 - np.exp(-2 * np.pi * fc * t), rtol=1e-12, atol=1e-14)
    assert f.value == y[-1]


def test_lowpass2_step_response_matches_the_underdamped_closed_form():
    fc, zeta, dt = 3.0, 0.4, 0.002
    f = dm.LowPass2(dm.SecondOrderConfig(cutoff=fc, damping=zeta))
    y = f.run(np.ones(500), dt)
    wn = 2 * np.pi * fc
    wd = wn * math.sqrt(1 - zeta**2)
    t = dt * np.arange(1, 501)
    phi = math.acos(zeta)
    exact = 1 - np.exp(-zeta * wn * t) * np.sin(wd * t + phi) / math.sqrt(1 - zeta**2)
    np.testing.assert_allclose(y, exact, atol=1e-10)


def test_derivative_of_a_ramp_is_exact_for_the_ramp_invariant_filter():
    tau, dt, slope = 0.02, 0.004, 3.0
    d = dm.Derivative(dm.DerivativeConfig(time_constant=tau))
    t = dt * np.arange(400)
    y = d.run(slope * t, dt)
    assert y[0] == 0.0  # primes
    k = np.arange(400)
    np.testing.assert_allclose(y[1:], slope * (1 - np.exp(-k[1:] * dt / tau)), rtol=1e-10)


def test_highpass_blocks_dc_and_filters_reject_nan():
    h = dm.HighPass1(dm.FirstOrderConfig(cutoff=2.0))
    y = h.run(np.full(3000, 4.0), 0.004)
    assert abs(y[-1]) < 1e-9
    lp = dm.LowPass1()
    lp.step(1.0, 0.01)
    v = lp.value
    assert lp.step(math.nan, 0.01) == v and lp.rejected
    assert lp.step(2.0, -1.0) == v and lp.rejected


# ---- PID ------------------------------------------------------------------------------------
def test_pid_pi_integrates_exactly_until_the_limit():
    p = dm.Pid(dm.PidConfig(kp=2.0, ki=5.0, output_min=-10, output_max=10,
                            anti_windup=dm.AntiWindup.CLAMPING))
    dt = 0.01
    for k in range(1, 21):
        out = p.step(setpoint=1.0, measurement=0.5, feedforward=0.25, dt=dt)
        assert out.p == pytest.approx(1.0)
        assert out.i == pytest.approx(5.0 * 0.5 * dt * k, rel=1e-12)
        assert out.output == pytest.approx(0.25 + 1.0 + 5.0 * 0.5 * dt * k, rel=1e-12)
    for _ in range(2000):
        out = p.step(1.0, 0.5, 0.25, dt)
    # Clamping (conditional integration): the integrator stops growing within one increment
    # ki e dt of the limit instead of winding up.
    assert 10.0 - 5.0 * 0.5 * dt - 1e-12 <= out.output <= 10.0
    held = out.i
    for _ in range(100):
        out = p.step(1.0, 0.5, 0.25, dt)
    assert out.i == held
    assert p.step(5.0, 0.5, 0.25, dt).saturated  # a large error saturates the output
    bad = p.step(math.nan, 0.0, 0.0, dt)
    assert bad.input_rejected and bad.output == 10.0


# ---- brake, fall, weighing --------------------------------------------------------------------
def test_brake_calibration_round_trip_and_fit():
    cal = dm.BrakeCalibration(k=2.0, angle_contact=1.0, angle_max=2.5)
    taus = np.linspace(0.05, 2.9, 20)
    angles = np.array([cal.angle_for(t).angle for t in taus])
    np.testing.assert_allclose(angles, 1.0 + taus / 2.0, rtol=1e-14)
    np.testing.assert_allclose(cal.torque_at(angles), taus, rtol=1e-13)
    assert cal.angle_for(10.0).saturated and cal.angle_for(math.nan).invalid
    rng = np.random.default_rng(3)
    a = rng.uniform(1.1, 2.4, 50)
    fit = dm.fit_brake_calibration(a, 1.7 * (a - 0.9) + rng.normal(0, 1e-3, 50))
    assert fit.ok and fit.used == 50
    assert fit.k == pytest.approx(1.7, rel=2e-3)
    assert fit.angle_contact == pytest.approx(0.9, abs=2e-3)


def test_brake_law_reproduces_the_paper_theory_column():
    p = dm.prototype_params()
    p.brake.max_torque = 100.0  # unsaturated, to see the law itself
    law = dm.BrakeLaw(dm.BrakeLawConfig(a_d=2.0), p)
    out = law.torque(68.0)
    assert out.force_desired == pytest.approx(68 * (G + 2.0))
    assert abs(out.force_desired - 803.1) < 0.5  # paper Table fall, theory F
    assert out.torque == pytest.approx(p.r / p.R2 * 68 * (G + 2.0), rel=1e-14)
    assert dm.fall_stopping_distance(0.9, 1.0) == pytest.approx(0.405)
    assert dm.fall_arrest_force(90.0, G, 1.0) == pytest.approx(90.0 * (G + 1.0), rel=1e-15)
    assert law.torque(math.nan).invalid


def test_fall_detector_and_weighing():
    det = dm.FallDetector(dm.FallDetectorConfig(v_detect=0.9, min_periods=2, debounce_time=0.0))
    assert not det.step(-0.5, 1.0, 0, 0.004)  # times are integer microseconds
    assert not det.step(-0.95, 1.0, 4000, 0.004)
    assert det.step(-0.97, 0.99, 8000, 0.004)
    assert det.detection.speed == -0.97 and det.detection.crossing_time == 4000
    w = dm.Weighing(dm.WeighingConfig(settle_time=0.0, min_samples=4, g=G))
    for _ in range(4):
        r = w.step(0.0, 75 * G, True, 0.004)
    assert r.valid and r.mass == pytest.approx(75.0, rel=1e-12) and r.samples == 4


# ---- FSM, safety, lift controller ---------------------------------------------------------------
def test_fsm_refuses_assistance_without_a_mass_and_says_why():
    fsm = dm.ModeFsm(dm.FsmConfig(), dm.FsmLimits.for_actuator(dm.prototype_params()))
    o = fsm.handle(dm.Event.SWITCH_TO_ASSISTANCE, dm.GuardInputs(strap_force=100.0))
    assert not o.accepted and o.refusal.code == dm.RefusalCode.MASS_UNKNOWN
    assert "patient mass unknown" in o.refusal.message
    o = fsm.handle(dm.Event.SWITCH_TO_ASSISTANCE,
                   dm.GuardInputs(strap_force=2000.0, mass=70, mass_known=True))
    assert o.refusal.code == dm.RefusalCode.STRAP_LOAD_EXCEEDS_HS and "2000 N" in str(o.refusal)
    o = fsm.handle(dm.Event.SWITCH_TO_ASSISTANCE,
                   dm.GuardInputs(strap_force=100.0, mass=70, mass_known=True))
    assert o.accepted and fsm.mode == dm.Mode.ASSISTANCE
    rows = dm.transitions()
    assert any(t.from_mode == dm.Mode.ASSISTANCE and t.event == dm.Event.FALL_DETECTED and
               t.to_mode == dm.Mode.FALL_ARREST for t in rows)
    assert "stateDiagram-v2" in dm.fsm_mermaid()


def _measurements(t, force=700.0):
    us = round(t * dm.TICKS_PER_SECOND)  # stamps are integer microseconds
    return dm.Measurements(time=us, encoder_stamp=us, force=force, force_stamp=us)


def test_safety_monitor_latches_nan_with_the_field():
    p = dm.prototype_params()
    s = dm.SafetyMonitor(dm.SafetyConfig(), p)
    assert not s.step(_measurements(0.004), 0.004).active
    f = s.step(_measurements(0.008, force=math.nan), 0.004)
    assert f.cause == dm.FaultCause.NON_FINITE and f.field == dm.MeasurementField.FORCE
    assert "force is not finite" in f.message
    assert not s.request_reset()  # the cause persists... (current fault is still NaN)


def test_lift_controller_goes_to_the_safe_state_on_bad_measurements():
    cfg = dm.LiftConfig.prototype(dm.ForceAlgorithm.DOB)
    c = dm.LiftController(cfg)
    dt = 0.004
    cmd = c.step(_measurements(dt), dm.OperatorInput(), dt)
    assert c.status.mode == dm.Mode.TRANSFER
    # Non-finite load-cell samples are dropped (the last good one is held) until
    # force_nonfinite_samples arrive in a row; that one faults.
    n = cfg.safety.force_nonfinite_samples
    assert n >= 1
    for k in range(1, n + 1):
        cmd = c.step(_measurements((1 + k) * dt, force=math.inf), dm.OperatorInput(), dt)
        st = c.status
        if k < n:
            assert st.mode == dm.Mode.TRANSFER
    assert st.mode == dm.Mode.FAULT and st.fault.cause == dm.FaultCause.NON_FINITE
    safe = dm.safe_command(cfg.brake)
    assert cmd == safe
    assert cmd.em1_mode == dm.Em1Mode.VELOCITY and cmd.em1_velocity == 0 and cmd.em2_torque == 0
    assert cmd.brake_angle == cfg.brake.angle_max


def test_lift_controller_commands_stay_finite_and_limited_for_random_inputs():
    cfg = dm.LiftConfig.prototype()
    c = dm.LiftController(cfg)
    rng = np.random.default_rng(11)
    specials = [math.nan, math.inf, -math.inf, 1e300, -1e300, 0.0]
    t = 0.0
    for k in range(3000):
        t += 0.004
        vals = rng.normal(0, 100, 6)
        for i in range(6):
            if rng.random() < 0.05:
                vals[i] = specials[rng.integers(len(specials))]
        us = round(t * 1e6)
        m = dm.Measurements(time=us, theta1=vals[0], theta2=vals[1], w1=vals[2], w2=vals[3],
                            encoder_stamp=us, force=abs(vals[4]) * 5, force_stamp=us - 10000)
        op = dm.OperatorInput(request=dm.Request(int(rng.integers(0, 9))), value=vals[5],
                              jog=float(rng.uniform(-2, 2)))
        cmd = c.step(m, op, 0.004 if rng.random() > 0.02 else float(vals[5]))
        for v in (cmd.em1_velocity, cmd.em1_torque, cmd.em2_torque, cmd.brake_angle,
                  cmd.brake_torque):
            assert math.isfinite(v)
        assert abs(cmd.em2_torque) <= cfg.actuator.em2.peak_torque + 1e-12
        assert cfg.brake.angle_open - 1e-12 <= cmd.brake_angle <= cfg.brake.angle_max + 1e-12


def test_saturation_flags_are_distinct_contiguous_bits():
    # Every bit LiftStatus.saturation can carry is bound: the values are distinct single bits
    # from bit 0 up to the highest one bound, with no bit skipped (a flag added in C++ and
    # forgotten here leaves a gap or is missing at the top, next to the newest ones).
    bits = sorted(int(v) for k, v in dm.SaturationFlag.__members__.items() if k != "NONE")
    assert all(b > 0 and b & (b - 1) == 0 for b in bits)
    assert bits == [1 << i for i in range(len(bits))]
    assert int(dm.SaturationFlag.BRAKE_INEFFECTIVE) == bits[-1]
