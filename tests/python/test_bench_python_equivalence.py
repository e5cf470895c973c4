# SPDX-License-Identifier: MIT
"""The pure-Python reference used by the benchmark comparison (bench/python/dmref.py) computes
the same thing as the C++ library, to 1e-9.

Configuration (fixed, deterministic): the built-in ``complete_trial`` scenario (75 kg patient,
weighing in Transfer, DOB assistance at 150 N, sit/stand/walk, a fall, the arrest, the recovery
and the transfer lift; sensor-noise seed 7) at 1 kHz control / 10 kHz physics, with the
identified controller ``lift_config_for(scenario, prototype_identification())`` and the
simulated prototype ``make_sim_config(scenario, prototype_sim_config(7))``. The full 30 s run
visits every mode but Fault; DUALMOTOR_FAST=1 (make test) shortens it to 16 s (Transfer,
Assistance, FallArrest, FallRecovery).

The oracle is the C++ library itself run through the bindings; the reference is an independent
transcription, so agreement to round-off is evidence that the benchmark compares like with like.
Three checks: (1) the controller alone, replaying the inputs the C++ controller saw in a
closed-loop run (every command field, every period); (2) the simulator alone, driven open loop
by the commands the C++ controller gave (every measurement field, and the true x0, w1, w2 and
strap tension, every period); (3) the whole closed loop, pure Python vs ScenarioRunner (x0, w2, mode, EM2
command per period).
"""
import math
import os
import sys

import pytest

dm = pytest.importorskip("dualmotor")
if not hasattr(dm, "ScenarioRunner") or not hasattr(dm, "LiftController"):
    pytest.skip("the lift-controller and simulator bindings are not built", allow_module_level=True)

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bench",
                                "python"))
import bench_python as bp  # noqa: E402
import dmref  # noqa: E402

TOL = 1e-9
DURATION = 16.0 if os.environ.get("DUALMOTOR_FAST") else 30.0


def close(a, b):
    """|a - b| <= 1e-9 (1 + |b|): absolute near zero, relative for large values."""
    return abs(a - b) <= TOL * (1.0 + abs(b))


@pytest.fixture(scope="module")
def run():
    s = bp.scenario(DURATION)
    sim, lift = bp.configs(s)
    sd, ld, knots = bp.as_dicts(sim, lift)
    rec = bp.binding_loop(s, sim, lift, record=True)
    return s, sim, lift, sd, ld, knots, rec


def test_recorded_run_visits_the_modes(run):
    modes = set(run[6][4])
    want = {int(dm.Mode.TRANSFER), int(dm.Mode.ASSISTANCE), int(dm.Mode.FALL_ARREST),
            int(dm.Mode.FALL_RECOVERY)}
    assert want <= modes, f"modes visited {sorted(modes)}, expected at least {sorted(want)}"


def test_controller_matches_cpp_on_recorded_inputs(run):
    s, _, _, _, ld, _, (ms, ops, cmds, _, modes) = run
    c = dmref.LiftController(ld)
    dt = 1.0 / s.sim.control_rate
    names = ("em1_velocity", "em1_torque", "em2_torque", "brake_torque", "brake_angle")
    worst = 0.0
    for k, (m, (req, val, jog), want) in enumerate(zip(ms, ops, cmds)):
        got = c.step(m, req, val, jog, dt)
        assert c.mode == modes[k], f"period {k} (t = {m[0]:.3f} s): mode {c.mode}, C++ {modes[k]}"
        for n, g, w in zip(names, got, want):
            assert close(g, w), f"period {k} (t = {m[0]:.3f} s): {n} = {g!r}, C++ {w!r}"
            worst = max(worst, abs(g - w))
    print(f"controller: {len(ms)} periods, largest difference {worst:.3g}")


def test_simulator_matches_cpp_open_loop(run):
    s, _, _, sd, _, knots, (ms, _, cmds, states, _) = run
    a = dmref.SimulatedActuator(sd, knots)
    dt = 1.0 / s.sim.control_rate
    # The same power-up wait as the C++ runs (until the load cell has published).
    m = a.measure()
    for _ in range(1000):
        if m[7] >= 0.0:
            break
        a.advance(dt)
        m = a.measure()
    fields = ("time", "theta1", "theta2", "w1", "w2", "encoder_stamp", "force", "force_stamp",
              "faults")
    worst = 0.0
    for k, (want_m, cmd, want) in enumerate(zip(ms, cmds, states)):
        got = a.measure()
        for n, g, w in zip(fields, got, want_m):
            assert close(g, w), f"period {k}: measurement {n} = {g!r}, C++ {w!r}"
        a.write(cmd)
        a.advance(dt)
        p = a.plant
        for n, g, w in zip(("x0", "w1", "w2", "strap tension"),
                           (p.x0(), p.w1, p.w2, p.strap_tension()), want):
            assert close(g, w), f"period {k}: true {n} = {g!r}, C++ {w!r}"
        worst = max(worst, abs(p.x0() - want[0]))
    print(f"simulator: {len(ms)} periods, largest x0 difference {worst:.3g} m")


def test_closed_loop_matches_scenario_runner(run):
    s, sim, lift, sd, ld, knots, _ = run
    r = dm.ScenarioRunner(s, dm.prototype_sim_config(s.sim.seed), lift)
    r.run()
    log = r.log()
    py = dmref.ScenarioRunner(bp.scenario_events(s), s.sim.duration, s.sim.control_rate, sd, knots,
                              ld)
    t, mode, x0, w2, em2 = py.run()
    assert len(t) == len(log["time"]), f"{len(t)} periods, C++ {len(log['time'])}"
    for k in range(len(t)):
        assert close(t[k], log["time"][k]), f"row {k}: time {t[k]!r}, C++ {log['time'][k]!r}"
        assert mode[k] == int(log["mode"][k]), f"row {k} (t = {t[k]:.3f} s): mode {mode[k]}, " \
                                               f"C++ {log['mode'][k]}"
        for n, v in (("x0", x0[k]), ("w2", w2[k]), ("tau2_cmd", em2[k])):
            w = float(log[n][k])
            assert close(v, w), f"row {k} (t = {t[k]:.3f} s): {n} = {v!r}, C++ {w!r}"
    assert math.isfinite(x0[-1])
