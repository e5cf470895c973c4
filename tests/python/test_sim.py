# SPDX-License-Identifier: MIT
"""Whole-scenario runs: numpy arrays out, deterministic bit for bit, equal to the CSV the C++
writer produces (and to the CLI's log when the CLI is built), GIL released while running."""
import os
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import dualmotor as dm

ROOT = Path(__file__).resolve().parents[2]


def short(name, duration=None, physics_rate=2500.0):
    s = dm.builtin_scenario(name)
    s.sim.physics_rate = physics_rate
    if duration is not None:
        s.sim.duration = duration
        keep, t = [], 0.0
        for p in s.phases:
            if t + p.length() > duration + 1e-9:
                if p.kind == dm.PhaseKind.FALL or not keep:
                    p.duration = max(duration - t, 1e-3)
                    keep.append(p)
                break
            keep.append(p)
            t += p.length()
        s.phases = keep
        s.events = [e for e in s.events if e.time <= duration]
    s.check()
    return s


@pytest.fixture(scope="module")
def sit_to_stand_log():
    return dm.run_scenario(short("sit_to_stand"))


def test_run_returns_numpy_columns(sit_to_stand_log):
    log = sit_to_stand_log
    s = short("sit_to_stand")
    n = int(round(s.sim.duration * s.sim.control_rate))
    for name in ("time", "mode", "x0", "v0", "force_measured", "force_true", "force_desired",
                 "em1_speed", "em2_speed", "brake_angle", "patient_y", "saturation"):
        assert isinstance(log[name], np.ndarray) and log[name].dtype == np.float64
        assert log[name].ndim == 1
    lengths = {len(v) for v in log.values()}
    assert len(lengths) == 1 and 0.9 * n < lengths.pop() <= n
    np.testing.assert_allclose(np.diff(log["time"]), 1.0 / s.sim.control_rate, rtol=1e-9)
    # Kinematics of the recorded signals: v0 = em1 + em2 contributions (plant identity).
    np.testing.assert_allclose(log["v0"], log["em1_speed"] + log["em2_speed"], atol=1e-12)
    # The scenario happened: the patient stood up and was assisted.
    assert log["patient_y"].max() - log["patient_y"].min() > 0.3
    assert np.any(log["mode"] == int(dm.Mode.ASSISTANCE))


def test_two_runs_are_bit_identical_and_the_seed_matters(sit_to_stand_log):
    s = short("sit_to_stand")
    again = dm.run_scenario(s)
    for k, v in sit_to_stand_log.items():
        assert np.array_equal(v, again[k]), k
    s.sim.seed = s.sim.seed + 1
    other = dm.run_scenario(s)
    assert not np.array_equal(other["force_measured"], again["force_measured"])


def test_runner_stepping_equals_the_whole_run_and_its_csv(tmp_path, sit_to_stand_log):
    s = short("sit_to_stand")
    r = dm.ScenarioRunner(s, dm.prototype_sim_config(), dm.lift_config_for(s))
    n = 0
    while r.step():
        n += 1
        if n == 10:
            assert r.status.time > 0
    assert n == r.total_steps == r.steps
    log = r.log()
    for k, v in sit_to_stand_log.items():
        assert np.array_equal(v, log[k]), k
    path = tmp_path / "log.csv"
    r.write_csv(str(path))
    csv = dm.logs.load_log(str(path))
    assert list(csv.dtype.names) == list(log.keys())
    for k in log:
        assert np.array_equal(csv[k], log[k]), k  # %.17g: exact round trip
    st = dm.reports.as_structured(log)
    assert np.array_equal(st["x0"], log["x0"])


def test_run_trial_log_equals_run_scenario_with_the_identified_controller(tmp_path):
    s = short("fall_weight_test", duration=3.0)
    ident = dm.prototype_identification()
    path = tmp_path / "trial.csv"
    res = dm.run_trial(s, ident, csv_path=str(path))
    assert res.scenario == s.name and res.duration == s.sim.duration
    log = dm.run_scenario(s)  # the default controller is the identified one
    csv = dm.logs.load_log(str(path))
    for k in log:
        assert np.array_equal(csv[k], log[k]), k
    assert "fall_weight_test" in dm.reports.trial_summary(res)


def _cli():
    exe = os.environ.get("DUALMOTOR_CLI")
    if exe:
        return exe
    # The CLI of the build tree this module comes from (same sources), else none.
    own = Path(dm.__file__).resolve().parents[2] / "src" / "dualmotor"
    if own.is_file() and os.access(own, os.X_OK):
        return str(own)
    return None


def test_cli_log_equals_the_binding_for_the_same_scenario_and_seed(tmp_path):
    exe = _cli()
    if exe is None:
        pytest.skip("the dualmotor CLI is not built (set DUALMOTOR_CLI)")
    s = short("fall_weight_test", duration=3.0)
    f = tmp_path / "s.json"
    f.write_text(s.to_json())
    out = tmp_path / "out"
    p = subprocess.run([exe, "trial", "--scenario", str(f), "--out", str(out)],
                       capture_output=True, text=True, timeout=120)
    if p.returncode != 0 and "scenario" in p.stderr and "not" in p.stderr:
        pytest.skip(f"this CLI has no `trial --scenario`: {p.stderr.strip()}")
    assert p.returncode == 0, p.stderr
    csvs = sorted(out.glob("*.csv"))
    assert csvs, f"no CSV log in {out}: {list(out.iterdir())}"
    cli = dm.logs.load_log(str(csvs[0]))
    log = dm.run_scenario(s, lift_config=dm.lift_config_for(s, dm.prototype_identification()))
    for k in log:
        assert np.array_equal(cli[k], log[k]), k


def test_long_runs_release_the_gil():
    ticks = []
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    th = threading.Thread(target=spin)
    th.start()
    time.sleep(0.02)
    t0 = time.perf_counter()
    dm.identify_friction()  # a few hundred simulated seconds in C++
    t1 = time.perf_counter()
    stop.set()
    th.join()
    inside = [t for t in ticks if t0 + 0.2 * (t1 - t0) < t < t1 - 0.2 * (t1 - t0)]
    assert t1 - t0 > 0.05, "run too short to tell"
    assert len(inside) >= 5, f"the other thread ran {len(inside)} times during {t1 - t0:.2f} s"


def test_simulated_actuator_stepping_from_python():
    sim = dm.SimulatedActuator(dm.prototype_sim_config(2))
    ctrl = dm.LiftController()
    rec = dm.Recorder(capacity=100)
    while sim.read().force_stamp == dm.NO_STAMP:  # power-up: wait for the first conversion
        sim.advance(0.004)
    t0 = sim.time
    for _ in range(100):
        cmd = ctrl.step(sim.read(), dm.OperatorInput(), 0.004)
        sim.write(cmd)
        sim.advance(0.004)
        rec.record(sim, int(ctrl.status.mode))
    log = rec.to_dict()
    assert len(log["time"]) == 100 and rec.rows == 100
    np.testing.assert_allclose(log["time"][-1], t0 + 0.4, atol=1e-9)
    # Hanging 70 kg patient in Transfer: the load cell reads the weight.
    assert abs(np.median(log["force_measured"][50:]) - 70 * 9.80665) < 15
    assert ctrl.status.mode == dm.Mode.TRANSFER
