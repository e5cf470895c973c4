# SPDX-License-Identifier: MIT
"""Python side of the benchmarks: the bindings against the small pure-Python reference
(bench/python/dmref.py), every figure measured in ONE run of this script:

1. ``pid_binding`` / ``pid_python``: one Pid.step() through the bindings / in pure Python, over
   the same seeded random measurements (the configuration of bench_blocks BM_Pid);
2. ``force_binding`` / ``force_python``: one ForceController.step() (preset
   FRICTION_OFFSET_DOB: friction compensation, EM1 offset, DOB) through the bindings / in pure
   Python, over the same seeded random inputs (a fresh load-cell sample every 4th period);
3. ``step_binding``: one physics step through the bindings, SimulatedActuator.advance(dt) with
   dt = the physics step (Plant::step() with its drivers, LuGre lines, servo and patient, plus
   the sensors), from the prototype's initial state with a constant command;
   ``step_python``: the pure-Python step of the plant's mechanics (dmref.Mechanics: strap
   tension, free velocity, brake stick/slip, positions), fed with the sub-models' torques
   recorded from the binding run. It does less work than the C++ step, so step_python /
   step_binding is a lower bound of what a pure-Python plant would cost;
4. ``scenario_run``: the whole scenario through the bindings in one call, ScenarioRunner.run()
   (the loop runs in C++, GIL released; the runner is built outside the timed region): the
   built-in complete trial stretched to ``--duration`` seconds at 1 kHz control / 10 kHz
   physics, its identified controller, DOB assistance.

Inputs are built before the timed loops (binding objects for the bindings, floats/tuples for
Python); only the calls are timed. Each figure is the best (minimum) of ``--repeat``
repetitions (the least disturbed by other load), the median also kept. Ratios are between
figures of this run. Writes JSON (``--out``).

Usage: PYTHONPATH=build/<dir>/python python3 bench/python/bench_python.py --out FILE
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import random
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dmref  # noqa: E402

import dualmotor as dm  # noqa: E402


def scenario(duration=60.0, control_rate=1000.0, physics_rate=10000.0):
    """The built-in complete trial stretched (or cut) to `duration` [s]."""
    s = dm.builtin_scenario("complete_trial")
    extra = duration - s.sim.duration
    if extra != 0:
        # The last phase absorbs the change; events after the end are dropped.
        ph = s.phases
        ph[-1].duration = ph[-1].duration + extra
        s.phases = ph
        s.events = [e for e in s.events if e.time <= duration]
    sp = s.sim
    sp.duration, sp.control_rate, sp.physics_rate = duration, control_rate, physics_rate
    s.sim = sp
    s.check()
    return s


def _cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "?"


def _best(fn, repeat):
    """Best and median of `repeat` calls of `fn`, which returns its own timed duration [s]."""
    times = [fn() for _ in range(repeat)]
    return min(times), statistics.median(times)


def _timed(loop):
    t0 = time.perf_counter()
    loop()
    return time.perf_counter() - t0


# ---- the cases ------------------------------------------------------------------------------
def pid_case(n, seed=5):
    """BM_Pid's set-up: ForceControlConfig's PID (kp 0.3, ki 3, back-calculation) with
    kd = 0.01, set-point 150 N, measurements uniform in [130, 170] N, dt = 1 ms."""
    c = dm.ForceControlConfig.preset(dm.ForceAlgorithm.PID, dm.prototype_params()).pid
    c.kd = 0.01
    rng = random.Random(seed)
    return c, [rng.uniform(130.0, 170.0) for _ in range(n)]


def force_case(n, seed=6):
    p = dm.prototype_params()
    c = dm.ForceControlConfig.preset(dm.ForceAlgorithm.FRICTION_OFFSET_DOB, p)
    rng = random.Random(seed)
    xs = [(150.0, 150.0 + rng.gauss(0.0, 10.0), 0.0015, k % 4 == 0, rng.uniform(-0.2, 0.2),
           rng.uniform(-600.0, 0.0), rng.uniform(-30.0, 30.0)) for k in range(n)]
    return p, c, xs


def step_case(n, seed=7):
    """A prototype SimulatedActuator from its initial state, brake commanded open, constant
    torques; records what the mechanics step takes from the sub-models."""
    cfg = dm.prototype_sim_config(seed)
    cmd = dm.Command()
    cmd.em1_velocity, cmd.em2_torque, cmd.brake_angle = 100.0, 1.0, 0.0

    def make():
        a = dm.SimulatedActuator(cfg)
        a.write(cmd)
        return a

    a = make()
    pl = a.plant
    dt = cfg.plant.dt
    x0_ref, start = pl.x0, (pl.theta1, pl.theta2, pl.w1, pl.w2, pl.stuck)
    rec, ys = [], []
    for _ in range(n):
        ys.append((pl.patient.y, pl.patient.yd))
        a.advance(dt)
        rec.append((pl.tau1, pl.tau2, pl.friction1, pl.friction2, pl.brake_capacity))
    return cfg, make, dt, x0_ref, start, rec, ys


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=100000, help="calls per block/step figure")
    ap.add_argument("--duration", type=float, default=60.0, help="scenario length [s]")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", default=None, help="JSON output file")
    a = ap.parse_args(argv)
    n = a.n

    # 1. Pid.
    pc, ys = pid_case(n)
    pd = pc.to_dict()

    def pid_binding():
        pid = dm.Pid(pc)
        step = pid.step

        def loop():
            for y in ys:
                step(150.0, y, 0.0, 0.001)
        return _timed(loop)

    def pid_python():
        step = dmref.Pid(pd).step

        def loop():
            for y in ys:
                step(150.0, y, 0.0, 0.001)
        return _timed(loop)

    # 2. ForceController.
    params, fc, xs = force_case(n)
    fd = fc.to_dict()
    ins = []
    for x in xs:
        i = dm.ForceControlInput()
        (i.force_desired, i.force_measured, i.force_age, i.force_new, i.v0, i.w1, i.w2) = x
        ins.append(i)

    def force_binding():
        step = dm.ForceController(fc, params).step

        def loop():
            for i in ins:
                step(i, 0.001)
        return _timed(loop)

    def force_python():
        step = dmref.ForceController(fd, params.R1, params.R2, params.r).step

        def loop():
            for x in xs:
                step(*x, 0.001)
        return _timed(loop)

    # 3. One physics step.
    cfg, make, dt, x0_ref, start, rec, pys = step_case(n)
    mech = dmref.Mechanics(cfg.to_dict()["plant"])

    def step_binding():
        adv = make().advance

        def loop():
            for _ in range(n):
                adv(dt)
        return _timed(loop)

    def step_python():
        x0, tension, step = mech.x0, mech.tension, mech.step

        def loop():
            th1, th2, w1, w2, stuck = start
            for (t1, t2, f1, f2, cap), (y, yd) in zip(rec, pys):
                ten = tension(x0(th1, th2, x0_ref), w1, w2, y, yd)
                th1, th2, w1, w2, stuck, _ = step(th1, th2, w1, w2, stuck, ten, t1, t2, f1, f2,
                                                  cap)
        return _timed(loop)

    # 4. The whole scenario through the bindings.
    s = scenario(a.duration)
    lift = dm.lift_config_for(s, dm.prototype_identification())
    periods = round(s.sim.duration * s.sim.control_rate)

    def scenario_run():
        r = dm.ScenarioRunner(s, dm.prototype_sim_config(s.sim.seed), lift)  # not timed
        t0 = time.perf_counter()
        r.run()
        return time.perf_counter() - t0

    res = {}
    for name, fn, calls, unit in (("pid_binding", pid_binding, n, "step"),
                                  ("pid_python", pid_python, n, "step"),
                                  ("force_binding", force_binding, n, "step"),
                                  ("force_python", force_python, n, "step"),
                                  ("step_binding", step_binding, n, "physics step"),
                                  ("step_python", step_python, n, "physics step"),
                                  ("scenario_run", scenario_run, periods, "control period")):
        best, med = _best(fn, a.repeat)
        res[name] = {"best_s": best, "median_s": med, "calls": calls, "per": unit,
                     "per_call_ns": best / calls * 1e9}
        print(f"{name:14s} best {best:8.4f} s  median {med:8.4f} s  "
              f"{best / calls * 1e9:10.1f} ns/{unit}", file=sys.stderr)
    per = {k: v["per_call_ns"] for k, v in res.items()}
    ratios = {
        "pid_python / pid_binding": per["pid_python"] / per["pid_binding"],
        "force_python / force_binding": per["force_python"] / per["force_binding"],
        "step_python / step_binding": per["step_python"] / per["step_binding"],
    }
    for k, v in ratios.items():
        print(f"{k:30s} {v:8.2f}", file=sys.stderr)
    out = {
        "method": 2,
        "context": {"python": sys.version.split()[0],
                    "implementation": platform.python_implementation(),
                    "machine": platform.machine(), "cpu": _cpu_name(), "cpus": os.cpu_count(),
                    "load_avg": os.getloadavg(), "repeat": a.repeat, "calls": n,
                    "duration_s": s.sim.duration, "control_rate_hz": s.sim.control_rate,
                    "physics_rate_hz": s.sim.physics_rate,
                    "scenario": "complete_trial (stretched)", "algorithm": "dob"},
        "results": res,
        "ratios": ratios,
        "real_time_factor": {"scenario_run": s.sim.duration / res["scenario_run"]["best_s"]},
    }
    if a.out:
        with open(a.out, "w") as f:
            json.dump(out, f, indent=2)
    return out


if __name__ == "__main__":
    main()
