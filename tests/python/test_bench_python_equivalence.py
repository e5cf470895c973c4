# SPDX-License-Identifier: MIT
"""The pure-Python reference of the benchmark comparison (bench/python/dmref.py) computes the
same thing as the C++ library through the bindings, to 1e-9, over seeded random cases:

- Pid: random gains, limits, anti-windup scheme, derivative filter, set-points, measurements,
  feedforward and periods, with bumpless enable()/reset_to() and non-finite inputs mixed in;
- ForceController: every paper preset with perturbed parameters, random forces, load-cell
  sample ages (fresh, stale, negative), speeds, periods and offset switching;
- one physics step (the mechanics of Plant::step()): random plant parameters, random
  commands (brake opening and closing: stick, slip and the transitions), every step compared
  from the state the C++ plant was in before it.

Errors are relative, |py - cpp| / max(1, |cpp|) (absolute below 1). A last test perturbs the
reference and checks that these comparisons notice.
"""
import math
import os
import random
import sys

import pytest

dm = pytest.importorskip("dualmotor")
for _name in ("Pid", "ForceController", "SimulatedActuator", "PlantConfig"):
    if not hasattr(dm, _name):
        pytest.skip(f"the {_name} binding is not built", allow_module_level=True)

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bench",
                                "python"))
import dmref  # noqa: E402

TOL = 1e-9


def err(a, b):
    """Relative difference (absolute below 1); booleans must be equal."""
    if isinstance(b, bool):
        return 0.0 if bool(a) == b else math.inf
    if math.isnan(b) or math.isnan(a):
        return 0.0 if math.isnan(a) and math.isnan(b) else math.inf
    return abs(a - b) / max(1.0, abs(b))


class Worst:
    """Largest error seen, and where."""

    def __init__(self):
        self.value, self.where = 0.0, None

    def add(self, got, want, names, where):
        for n, g, w in zip(names, got, want):
            e = err(g, w)
            if e > self.value or (e == math.inf and self.where is None):
                self.value, self.where = e, (where, n, g, w)

    def __repr__(self):
        return f"{self.value:.3g} at {self.where}"


# ---- Pid ------------------------------------------------------------------------------------
PID_FIELDS = ("output", "p", "i", "d", "saturated", "input_rejected")


def pid_config(rng):
    c = dm.PidConfig()
    c.kp = rng.choice((0.0, rng.uniform(0.0, 5.0)))
    c.ki = rng.choice((0.0, rng.uniform(0.0, 50.0)))
    c.kd = rng.choice((0.0, rng.uniform(0.0, 0.2)))
    c.derivative_time_constant = rng.choice((0.0, rng.uniform(1e-4, 0.1)))
    lo = rng.uniform(-100.0, 0.0)
    c.output_min, c.output_max = lo, lo + rng.uniform(0.1, 200.0)
    c.anti_windup = rng.choice(list(dm.AntiWindup.__members__.values()))
    c.kb = rng.uniform(0.1, 100.0)
    return c


def compare_pid(seed, cases, steps, make_ref=None):
    """Worst error over `cases` random Pids of `steps` steps each (make_ref(config dict) builds
    the reference, dmref.Pid by default)."""
    rng = random.Random(seed)
    worst = Worst()
    for case in range(cases):
        c = pid_config(rng)
        cpp, ref = dm.Pid(c), (make_ref or dmref.Pid)(c.to_dict())
        dt = rng.choice((1e-3, 4e-3, rng.uniform(1e-4, 0.02)))
        span = c.output_max - c.output_min
        for k in range(steps):
            r = rng.random()
            if r < 0.02:
                u = rng.uniform(c.output_min - span, c.output_max + span)
                cpp.enable(u)
                ref.enable(u)
            elif r < 0.04:
                u, y = rng.uniform(c.output_min, c.output_max), rng.uniform(-50.0, 50.0)
                cpp.reset_to(u, y)
                ref.reset_to(u, y)
            elif r < 0.05:
                dt = rng.uniform(1e-4, 0.02)
            sp, y, ff = rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-20, 20)
            h = dt
            if rng.random() < 0.01:
                sp = rng.choice((math.nan, math.inf))
            if rng.random() < 0.005:
                h = rng.choice((0.0, -1e-3, math.nan))
            o = cpp.step(sp, y, ff, h)
            got = ref.step(sp, y, ff, h) + (ref.integral,)
            want = tuple(getattr(o, n) for n in PID_FIELDS) + (cpp.integral,)
            worst.add(got, want, PID_FIELDS + ("integral",), (seed, case, k))
    return worst


def test_pid_matches_cpp():
    worst = compare_pid(seed=10, cases=150, steps=200)
    print(f"Pid: 30000 steps, largest relative error {worst}")
    assert worst.value <= TOL, worst


# ---- ForceController ------------------------------------------------------------------------
FC_FIELDS = ("em2_torque", "em1_velocity", "friction_torque", "feedback_force", "saturated",
             "invalid_input", "force_stale", "feedback_updated")


def force_config(rng, params):
    c = dm.ForceControlConfig.preset(rng.choice(list(dm.ForceAlgorithm.__members__.values())),
                                     params)
    d = c.to_dict()
    f = d["friction"]
    f["b"], f["c"], f["d"] = (x * rng.uniform(0.5, 2.0) for x in (f["b"], f["c"], f["d"]))
    f["w_s"] = rng.uniform(0.2, 5.0)
    d["em1_offset_speed"] = rng.uniform(-700.0, 700.0)
    d["em1_offset_ramp"] = rng.uniform(50.0, 5000.0)
    d["dob_cutoff"] = rng.uniform(0.5, 20.0)
    d["pid"]["kp"], d["pid"]["ki"] = rng.uniform(0.0, 1.0), rng.uniform(0.0, 10.0)
    d["max_feedback_force"] = rng.uniform(50.0, 1000.0)
    d["max_force_age"] = rng.uniform(0.01, 0.2)
    return dm.ForceControlConfig.from_dict(d)


def compare_force(seed, cases, steps, make_ref=None):
    rng = random.Random(seed)
    p = dm.prototype_params()
    worst = Worst()
    inp = dm.ForceControlInput()
    for case in range(cases):
        c = force_config(rng, p)
        cpp = dm.ForceController(c, p)
        ref = (make_ref or dmref.ForceController)(c.to_dict(), p.R1, p.R2, p.r)
        dt = rng.choice((1e-3, 4e-3))
        fd = rng.uniform(0.0, 300.0)
        for k in range(steps):
            if rng.random() < 0.02:
                fd = rng.uniform(-50.0, 400.0)
            if rng.random() < 0.01:
                a = rng.random() < 0.5
                cpp.set_offset_active(a)
                ref.offset_active = a
            x = (fd, fd + rng.gauss(0.0, 30.0), rng.choice((0.0, rng.uniform(-0.01, 0.25))),
                 rng.random() < 0.3, rng.uniform(-0.3, 0.3), rng.uniform(-800.0, 800.0),
                 rng.choice((0.0, rng.uniform(-3.0, 3.0), rng.uniform(-200.0, 200.0))))
            if rng.random() < 0.005:
                x = (math.nan,) + x[1:]
            (inp.force_desired, inp.force_measured, inp.force_age, inp.force_new, inp.v0,
             inp.w1, inp.w2) = x
            o = cpp.step(inp, dt)
            got = ref.step(*x, dt) + (ref.correction,)
            want = tuple(getattr(o, n) for n in FC_FIELDS) + (cpp.correction,)
            worst.add(got, want, FC_FIELDS + ("correction",), (seed, case, k))
    return worst


def test_force_controller_matches_cpp():
    worst = compare_force(seed=20, cases=100, steps=300)
    print(f"ForceController: 30000 steps, largest relative error {worst}")
    assert worst.value <= TOL, worst


# ---- one physics step -----------------------------------------------------------------------
STEP_FIELDS = ("theta1", "theta2", "w1", "w2", "stuck", "brake_torque")


def sim_config(rng, seed):
    d = dm.prototype_sim_config(seed).to_dict()
    pl = d["plant"]
    a = pl["actuator"]
    a["output_mass"] *= rng.uniform(0.5, 2.0)
    a["b0"] *= rng.uniform(0.0, 2.0)
    a["em1"]["damping"] = rng.uniform(0.0, 1e-4)
    a["em2"]["damping"] = rng.uniform(0.0, 1e-4)
    pl["strap"]["stiffness"] *= rng.uniform(0.5, 2.0)
    pl["strap"]["damping"] *= rng.uniform(0.0, 2.0)
    pl["brake"]["static_ratio"] = rng.uniform(1.0, 1.5)
    pl["patient"]["mass"] = rng.uniform(40.0, 120.0)
    return dm.SimConfig.from_dict(d)


def compare_step(seed, configs, steps, make_ref=None):
    """Drives SimulatedActuators open loop with random commands, one physics step per
    advance(), and checks each step against the reference started from the C++ state."""
    rng = random.Random(seed)
    worst = Worst()
    events = {"stuck": 0, "slipping": 0, "switches": 0, "taut": 0}
    for case in range(configs):
        cfg = sim_config(rng, seed + case)
        act = dm.SimulatedActuator(cfg)
        ref = (make_ref or dmref.Mechanics)(cfg.to_dict()["plant"])
        pl = act.plant
        x0_ref = pl.x0  # theta = 0 at reset
        dt = ref.dt
        cmd = dm.Command()
        for k in range(steps):
            if k % 500 == 0:
                cmd.em1_mode = rng.choice(list(dm.Em1Mode.__members__.values()))
                cmd.em1_velocity = rng.uniform(-600.0, 600.0)
                cmd.em1_torque = rng.uniform(-0.4, 0.4)
                cmd.em2_torque = rng.uniform(-2.0, 2.0)
                cmd.brake_angle = rng.choice((0.0, 0.0, 2.4, rng.uniform(0.6, 2.4)))
                act.write(cmd)
            th1, th2, w1, w2, stuck = pl.theta1, pl.theta2, pl.w1, pl.w2, pl.stuck
            pa = pl.patient
            x0 = ref.x0(th1, th2, x0_ref)
            ten = ref.tension(x0, w1, w2, pa.y, pa.yd)
            worst.add((x0, ten), (pl.x0, pl.strap_tension), ("x0", "strap tension"),
                      (seed, case, k))
            act.advance(dt)
            got = ref.step(th1, th2, w1, w2, stuck, ten, pl.tau1, pl.tau2, pl.friction1,
                           pl.friction2, pl.brake_capacity)
            got = got[:5] + (abs(got[5]),)
            want = (pl.theta1, pl.theta2, pl.w1, pl.w2, pl.stuck, pl.brake_torque)
            worst.add(got, want, STEP_FIELDS, (seed, case, k))
            events["stuck" if pl.stuck else "slipping"] += 1
            events["switches"] += pl.stuck != stuck
            events["taut"] += ten > 0.0
    return worst, events


def test_physics_step_matches_cpp():
    worst, ev = compare_step(seed=30, configs=4, steps=5000)
    print(f"physics step: 20000 steps {ev}, largest relative error {worst}")
    assert worst.value <= TOL, worst
    # The cases cover both brake states, the transitions and a loaded strap.
    assert ev["stuck"] > 1000 and ev["slipping"] > 1000 and ev["switches"] >= 8, ev
    assert ev["taut"] > 10000, ev


# ---- the comparison detects a wrong reference -----------------------------------------------
def test_a_wrong_reference_is_detected():
    def pid_wrong(c):
        r = dmref.Pid(c)
        r.kp *= 1.0 + 1e-6
        return r

    def force_wrong(c, *k):
        r = dmref.ForceController(c, *k)
        r.fws *= 1.0 + 1e-6  # the friction model's speed scale
        return r

    def step_wrong(c):
        r = dmref.Mechanics(c)
        r.Mi[1][1] *= 1.0 + 1e-6  # (M^-1)_22: the EM2 response and the brake law
        return r

    assert compare_pid(seed=11, cases=20, steps=50, make_ref=pid_wrong).value > TOL
    assert compare_force(seed=21, cases=20, steps=100, make_ref=force_wrong).value > TOL
    assert compare_step(seed=31, configs=1, steps=3000, make_ref=step_wrong)[0].value > TOL
    # ... while the right reference passes on the same cases.
    assert compare_step(seed=31, configs=1, steps=3000)[0].value <= TOL
