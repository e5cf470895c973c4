# SPDX-License-Identifier: MIT
"""Python side of the benchmarks (issue 6), every figure measured in ONE run of this script:

1. ``binding_step``: one LiftController.step() called from Python through the bindings, over the
   recorded inputs of the complete trial (Measurements/OperatorInput objects built beforehand;
   only the call is timed);
2. ``python_step``: the same step in the pure-Python reference (bench/python/dmref.py) on the
   same inputs (tuples built beforehand);
3. ``binding_loop``: the whole scenario stepped from Python through the bindings
   (SimulatedActuator.read/write/advance + LiftController.step per period);
4. ``binding_run``: the whole scenario through the bindings in one call, ScenarioRunner.run()
   (the loop runs in C++, GIL released): the C++ speed seen from Python (the runner, with
   its recorder, is built outside the timed region, as in the C++ benchmark);
5. ``python_run``: the whole scenario in the pure-Python reference (controller + simulator;
   built outside the timed region too). The binding loop (3) includes its set-up (a few ms).

Ratios are computed between these figures of the same run. Each figure is the best (minimum)
of ``--repeat`` repetitions (the least disturbed by other load on the machine), with the median
also kept. The scenario is the built-in complete trial stretched to ``--duration`` seconds at
1 kHz control / 10 kHz physics, its identified controller (lift_config_for with the prototype
identification), DOB assistance. Writes JSON (``--out``).

Usage: PYTHONPATH=build/<dir>/python python3 bench/python/bench_python.py --out FILE
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dmref  # noqa: E402

import dualmotor as dm  # noqa: E402


# ---- scenario, configurations and a recorded run (shared with the equivalence test) ----------
def scenario(duration=60.0, control_rate=1000.0, physics_rate=10000.0, algorithm=None):
    """The built-in complete trial stretched (or cut) to `duration` [s]."""
    s = dm.builtin_scenario("complete_trial")
    extra = duration - s.sim.duration
    if extra != 0:
        # The last phase (the fall, then recovery and transfer) absorbs the change; events after
        # the end are dropped (the 16 s version ends during the recovery).
        ph = s.phases
        ph[-1].duration = ph[-1].duration + extra
        s.phases = ph
        s.events = [e for e in s.events if e.time <= duration]
    sp = s.sim
    sp.duration = duration
    sp.control_rate = control_rate
    sp.physics_rate = physics_rate
    s.sim = sp
    if algorithm is not None:
        c = s.controller
        c.algorithm = algorithm
        s.controller = c
    s.check()
    return s


def configs(s):
    """(SimConfig, LiftConfig) of scenario `s`: the simulated prototype and the identified
    controller, as run_trial uses them."""
    sim = dm.make_sim_config(s, dm.prototype_sim_config(s.sim.seed))
    lift = dm.lift_config_for(s, dm.prototype_identification())
    return sim, lift


def as_dicts(sim, lift):
    """Nested plain dicts for dmref (C++ field names) and the trajectory's knots."""
    sd = sim.to_dict()
    tr = sd["plant"]["trajectory"]
    if not isinstance(tr, dict):
        tr = tr.to_dict()
    knots = list(zip(tr["t"], tr["y"], tr["v"]))
    return sd, lift.to_dict(), knots


def scenario_events(s):
    """[(time, action, value)] with dmref's action numbers."""
    names = {"ASSIST": dmref.ACT_ASSIST, "TRANSFER": dmref.ACT_TRANSFER, "MOVE": dmref.ACT_MOVE,
             "STOP": dmref.ACT_STOP, "SET_MASS": dmref.ACT_SET_MASS, "RESET": dmref.ACT_RESET}
    return [(e.time, names[e.action.name], e.value) for e in s.events]


_REQ = None


def _requests():
    global _REQ
    if _REQ is None:
        R = dm.Request
        _REQ = {dmref.REQ_NONE: R.NONE, dmref.REQ_STOP: R.STOP,
                dmref.REQ_TO_ASSIST: R.SWITCH_TO_ASSISTANCE,
                dmref.REQ_TO_TRANSFER: R.SWITCH_TO_TRANSFER,
                dmref.REQ_SET_FORCE: R.SET_UNLOADING_FORCE, dmref.REQ_SET_MASS: R.SET_PATIENT_MASS,
                dmref.REQ_RESET: R.RESET}
    return _REQ


class _Schedule:
    """ScenarioRunner's operator schedule (requests queued, one per period; jog held)."""

    def __init__(self, s, transfer_speed):
        self.ev = scenario_events(s)
        self.half = 0.5 / s.sim.control_rate
        self.k = 0
        self.queue = []
        self.jog = 0.0
        self.speed = transfer_speed

    def next(self, t, mode_is_assistance):
        while self.k < len(self.ev) and self.ev[self.k][0] <= t + self.half:
            _, a, v = self.ev[self.k]
            self.k += 1
            if a == dmref.ACT_ASSIST:
                self.queue.append((dmref.REQ_SET_FORCE, v))
                if not mode_is_assistance:
                    self.queue.append((dmref.REQ_TO_ASSIST, 0.0))
            elif a == dmref.ACT_TRANSFER:
                self.queue.append((dmref.REQ_TO_TRANSFER, 0.0))
            elif a == dmref.ACT_MOVE:
                self.jog = v / self.speed if self.speed > 0 else 0.0
            elif a == dmref.ACT_STOP:
                self.jog = 0.0
                self.queue.append((dmref.REQ_STOP, 0.0))
            elif a == dmref.ACT_SET_MASS:
                self.queue.append((dmref.REQ_SET_MASS, v))
            elif a == dmref.ACT_RESET:
                self.queue.append((dmref.REQ_RESET, 0.0))
        req, val = self.queue.pop(0) if self.queue else (dmref.REQ_NONE, 0.0)
        return req, val, self.jog


def m_tuple(m):
    return (m.time, m.theta1, m.theta2, m.w1, m.w2, m.encoder_stamp, m.force, m.force_stamp,
            int(m.faults))


def c_tuple(c):
    return (c.em1_velocity, c.em1_torque, c.em2_torque, c.brake_torque, c.brake_angle)


def binding_loop(s, sim, lift, record=False):
    """The scenario stepped from Python through the bindings, as ScenarioRunner does it.
    With `record`, returns the per-period lists (m, (req, value, jog), command, true plant state
    (x0, w1, w2, strap tension) after the period, mode after the step)."""
    act = dm.SimulatedActuator(sim)
    ctrl = dm.LiftController(lift)
    dt = 1.0 / s.sim.control_rate
    total = round(s.sim.duration * s.sim.control_rate)
    m = act.read()
    warm = 0
    while warm < 1000 and not (m.force_stamp >= 0.0):
        act.advance(dt)
        m = act.read()
        warm += 1
    sched = _Schedule(s, lift.transfer_speed)
    req_map = _requests()
    op = dm.OperatorInput()
    assist = dm.Mode.ASSISTANCE
    rec = ([], [], [], [], []) if record else None
    for _ in range(total - warm):
        req, val, jog = sched.next(act.time, ctrl.status.mode == assist)
        op.request = req_map[req]
        op.value = val
        op.jog = jog
        m = act.read()
        c = ctrl.step(m, op, dt)
        act.write(c)
        act.advance(dt)
        if record:
            rec[0].append(m_tuple(m))
            rec[1].append((req, val, jog))
            rec[2].append(c_tuple(c))
            pl = act.plant
            rec[3].append((pl.x0, pl.w1, pl.w2, pl.strap_tension))
            rec[4].append(int(ctrl.status.mode))
    return rec


# ---- the benchmark --------------------------------------------------------------------------
def _best(fn, repeat):
    """Best and median time of `repeat` calls; a function that returns a number has timed
    itself (to keep its set-up out of the measurement)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = fn()
        t1 = time.perf_counter()
        times.append(r if isinstance(r, float) else t1 - t0)
    return min(times), statistics.median(times)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=60.0, help="trial length [s]")
    ap.add_argument("--python-duration", type=float, default=None,
                    help="trial length for the pure-Python whole run [s] (default: --duration)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default=None, help="JSON output file")
    a = ap.parse_args(argv)

    s = scenario(a.duration)
    sim, lift = configs(s)
    sd, ld, knots = as_dicts(sim, lift)
    dt = 1.0 / s.sim.control_rate

    # Recorded inputs (one closed-loop run through the bindings).
    ms, ops, cmds, _, _ = binding_loop(s, sim, lift, record=True)
    n = len(ms)
    req_map = _requests()
    bm, bo = [], []
    for m, (req, val, jog) in zip(ms, ops):
        mm = dm.Measurements()
        (mm.time, mm.theta1, mm.theta2, mm.w1, mm.w2, mm.encoder_stamp, mm.force,
         mm.force_stamp, mm.faults) = m
        o = dm.OperatorInput()
        o.request, o.value, o.jog = req_map[req], val, jog
        bm.append(mm)
        bo.append(o)

    def binding_steps():
        c = dm.LiftController(lift)
        step = c.step
        for k in range(n):
            step(bm[k], bo[k], dt)

    def python_steps():
        c = dmref.LiftController(ld)
        step = c.step
        for k in range(n):
            req, val, jog = ops[k]
            step(ms[k], req, val, jog, dt)

    def binding_run():
        r = dm.ScenarioRunner(s, dm.prototype_sim_config(s.sim.seed), lift)  # not timed
        t0 = time.perf_counter()
        r.run()
        return time.perf_counter() - t0

    def binding_loop_run():
        binding_loop(s, sim, lift)

    sp = s
    if a.python_duration is not None and a.python_duration != a.duration:
        sp = scenario(a.python_duration)
    spd, _ = configs(sp)
    sdp, _, knotsp = as_dicts(spd, lift)

    def python_run():
        r = dmref.ScenarioRunner(scenario_events(sp), sp.sim.duration, sp.sim.control_rate, sdp,
                                 knotsp, ld)  # not timed (includes the power-up wait)
        t0 = time.perf_counter()
        r.run()
        return time.perf_counter() - t0

    res = {}
    for name, fn, steps in (("binding_step", binding_steps, n), ("python_step", python_steps, n),
                            ("binding_run", binding_run, n),
                            ("binding_loop", binding_loop_run, n),
                            ("python_run", python_run,
                             round(sp.sim.duration * sp.sim.control_rate))):
        best, med = _best(fn, a.repeat if name != "python_run" else max(1, a.repeat - 1))
        res[name] = {"best_s": best, "median_s": med, "periods": steps,
                     "per_period_ns": best / steps * 1e9}
        print(f"{name:14s} best {best:9.4f} s  median {med:9.4f} s  "
              f"{best / steps * 1e9:12.1f} ns/period", file=sys.stderr)
    per = {k: v["per_period_ns"] for k, v in res.items()}
    ratios = {
        "python_step / binding_step": per["python_step"] / per["binding_step"],
        "binding_loop / binding_run": per["binding_loop"] / per["binding_run"],
        "python_run / binding_run": per["python_run"] / per["binding_run"],
        "python_run / binding_loop": per["python_run"] / per["binding_loop"],
    }
    for k, v in ratios.items():
        print(f"{k:28s} {v:10.1f}", file=sys.stderr)
    out = {
        "context": {"python": sys.version.split()[0], "implementation": platform.python_implementation(),
                    "machine": platform.machine(), "load_avg": os.getloadavg(),
                    "repeat": a.repeat, "duration_s": a.duration,
                    "python_run_duration_s": sp.sim.duration,
                    "control_rate_hz": s.sim.control_rate, "physics_rate_hz": s.sim.physics_rate,
                    "scenario": "complete_trial (stretched)", "algorithm": "dob"},
        "results": res,
        "ratios": ratios,
        "real_time_factor": {k: (sp.sim.duration if k == "python_run" else s.sim.duration) /
                             res[k]["best_s"] for k in ("binding_run", "binding_loop",
                                                        "python_run")},
    }
    if a.out:
        with open(a.out, "w") as f:
            json.dump(out, f, indent=2)
    return out


if __name__ == "__main__":
    main()
