# SPDX-License-Identifier: MIT
"""Small pure-Python reference for the Python-vs-C++ comparison (bench/python/bench_python.py).

Only what the ratios need, transcribed with the C++ operation order so that it agrees with the
bindings to round-off (tests/python/test_bench_python_equivalence.py checks 1e-9 over seeded
random cases):

- ``Pid`` (include/dualmotor/control/pid.hpp, with the Derivative filter of filters.hpp);
- ``ForceController`` (control/force_control.hpp: friction compensation with the TanhFriction
  model of core/friction.hpp, the EM1 nullspace offset ramp, PID or DOB load-cell feedback with
  the LowPass1 Q-filter);
- ``Mechanics``: the mechanical part of ONE physics step of the simulated lift
  (sim/plant.hpp ``Plant::step()``): strap tension, the 2-DOF free velocity
  ``w + dt M^-1 (B u - f - t^T T - D w)``, the implicit stick/slip brake law on w2 and the
  semi-implicit Euler position update. The sub-models that feed it (the two drivers, the two
  LuGre friction lines, the brake servo, the patient) are inputs here: their outputs for the
  step are what ``Plant`` reports (tau1, tau2, friction1, friction2, brake_capacity).

These blocks are the stable ones; the lift controller's mode logic and the whole simulator are
deliberately not transcribed (a whole-trial transcription had to be redone by hand after every
refactor of the C++; it is in the git history before the integer-time change, commit 1e44375).
Plain floats, no numpy (numpy's per-call overhead would make it slower on scalars and 2-vectors).
Configurations are the dicts of the bindings' ``to_dict()`` (C++ field names).
"""
from __future__ import annotations

import math

isfinite = math.isfinite
expm1 = math.expm1
exp = math.exp
tanh = math.tanh
fabs = math.fabs
TWO_PI = 6.283185307179586476925

AW_NONE, AW_CLAMP, AW_BACKCALC = 0, 1, 2
FB_NONE, FB_PID, FB_DOB = 0, 1, 2


def _enum(v, names):
    """An enum from to_dict() (its name), a pybind11 enum or an int -> int."""
    if isinstance(v, str):
        return names.index(v)
    return int(v.value) if hasattr(v, "value") else int(v)


def clamp(x, lo, hi):
    """dualmotor::clamp (NaN -> lo)."""
    return (x if x <= hi else hi) if x >= lo else lo


# ---- control blocks ------------------------------------------------------------------------
class LowPass1:
    """First-order low-pass, exact discretisation (filters.hpp LowPass1)."""

    def __init__(self, cutoff):
        self.cutoff, self.y, self.dt, self.alpha = cutoff, 0.0, -1.0, 0.0

    def reset(self, v=0.0):
        self.y = v

    def step(self, x, dt):
        if not isfinite(x) or not isfinite(dt) or not (dt > 0.0):
            return self.y
        if dt != self.dt:
            self.dt = dt
            self.alpha = -expm1(-TWO_PI * self.cutoff * dt)
        self.y += self.alpha * (x - self.y)
        return self.y


class Derivative:
    """Filtered derivative s/(tau s + 1), primed by its first sample (filters.hpp)."""

    def __init__(self, tc):
        self.tc = tc
        self.x_prev = self.y = self.beta = self.gain = 0.0
        self.dt = -1.0
        self.primed = False

    def reset(self, x=None, dy=0.0):
        """reset(): unprimed; reset(x, dy): primed at x with output dy."""
        self.primed = x is not None
        self.x_prev = 0.0 if x is None else x
        self.y = dy

    def step(self, x, dt):
        if not isfinite(x) or not isfinite(dt) or not (dt > 0.0):
            return self.y
        if not self.primed:
            self.primed, self.x_prev, self.y = True, x, 0.0
            return 0.0
        if dt != self.dt:
            self.dt = dt
            if self.tc > 0.0:
                r = dt / self.tc
                self.beta, self.gain = exp(-r), -expm1(-r) / dt
            else:
                self.beta, self.gain = 0.0, 1.0 / dt
        self.y = self.beta * self.y + self.gain * (x - self.x_prev)
        self.x_prev = x
        return self.y


class Pid:
    """pid.hpp Pid; step() returns (output, p, i, d, saturated, input_rejected)."""

    def __init__(self, c):
        self.kp, self.ki, self.kd, self.kb = c["kp"], c["ki"], c["kd"], c["kb"]
        self.omin, self.omax = c["output_min"], c["output_max"]
        self.aw = _enum(c["anti_windup"], ("NONE", "CLAMPING", "BACK_CALCULATION"))
        self.deriv = Derivative(c["derivative_time_constant"])
        self.bc_dt, self.bc_factor = -1.0, 0.0
        self.reset()

    def reset(self):
        self.integral = self.target = 0.0
        self.deriv.reset()
        self.pending = False
        self.last = (clamp(0.0, self.omin, self.omax), 0.0, 0.0, 0.0, False, False)

    def _arm(self, u):
        if isfinite(u):
            self.target, self.pending = u, True

    def enable(self, u):
        self.deriv.reset()
        self._arm(u)

    def reset_to(self, u, y):
        self.deriv.reset(y, 0.0)
        self._arm(u)

    def _rejected(self):
        return self.last[:5] + (True,)

    def step(self, sp, y, ff, dt):
        if not (isfinite(sp) and isfinite(y) and isfinite(ff) and isfinite(dt) and dt > 0.0):
            return self._rejected()
        dv = self.deriv
        saved = (dv.x_prev, dv.y, dv.dt, dv.beta, dv.gain, dv.primed)
        e = sp - y
        p = self.kp * e
        d = -self.kd * dv.step(y, dt)
        if self.pending:
            i = self.target - ff - p - d
        else:
            i_c = self.integral + self.ki * e * dt
            u_c = ff + p + i_c + d
            if self.aw == AW_CLAMP:
                hold = (u_c > self.omax and self.ki * e > 0.0) or \
                       (u_c < self.omin and self.ki * e < 0.0)
                i = self.integral if hold else i_c
            elif self.aw == AW_BACKCALC:
                if dt != self.bc_dt:
                    self.bc_dt, self.bc_factor = dt, -expm1(-self.kb * dt)
                i = i_c + self.bc_factor * (clamp(u_c, self.omin, self.omax) - u_c)
            else:
                i = i_c
        u = ff + p + i + d
        if self.aw != AW_NONE and (u > self.omax or u < self.omin):
            i = clamp(i, self.omin, self.omax)
            u = ff + p + i + d
        if not (isfinite(p) and isfinite(d) and isfinite(i) and isfinite(u)):
            dv.x_prev, dv.y, dv.dt, dv.beta, dv.gain, dv.primed = saved
            return self._rejected()
        self.integral, self.pending = i, False
        out = clamp(u, self.omin, self.omax)
        self.last = (out, p, i, d, out != u, False)
        return self.last


class ForceController:
    """force_control.hpp ForceController; step() returns
    (em2_torque, em1_velocity, friction_torque, feedback_force, saturated, invalid_input,
    force_stale, feedback_updated). Assumes a valid configuration."""

    def __init__(self, c, R1, R2, r):
        self.fcomp = c["friction_compensation"]
        f = c["friction"]
        self.fb, self.fc, self.fd, self.fws = f["b"], f["c"], f["d"], f["w_s"]
        self.offset = c["nullspace_offset"]
        self.off_speed, self.off_ramp = c["em1_offset_speed"], c["em1_offset_ramp"]
        self.w1_lim = c["em1_speed_limit"]
        self.feedback = _enum(c["feedback"], ("NONE", "PID", "DOB"))
        self.pid = Pid(c["pid"])
        self.dob = LowPass1(c["dob_cutoff"])
        self.limit, self.fmax = c["em2_torque_limit"], c["max_feedback_force"]
        self.max_age = c["max_force_age"]
        self.R1, self.R2, self.r = R1, R2, r
        self.reset()

    def reset(self):
        self.pid.reset()
        self.dob.reset(0.0)
        self.correction = self.em1_cmd = self.since_stamp = self.prev_net = 0.0
        self.offset_active = True
        self.have_sample = self.have_command = False

    def step(self, fd, fm, age, new, v0, w1, w2, dt):
        limit = self.limit
        if not (isfinite(fd) and isfinite(fm) and isfinite(age) and isfinite(v0) and
                isfinite(w1) and isfinite(w2) and isfinite(dt) and dt > 0.0):
            tau = fd * self.r / self.R2 if isfinite(fd) else 0.0
            t2 = clamp(tau, -limit, limit)
            return (t2, clamp(self.em1_cmd, -self.w1_lim, self.w1_lim), 0.0, 0.0, t2 != tau,
                    True, False, False)
        if self.since_stamp < 1e6:
            self.since_stamp += dt
        # c) EM1 nullspace offset, rate limited.
        target = self.off_speed if (self.offset and self.offset_active) else 0.0
        max_step = self.off_ramp * dt
        self.em1_cmd += clamp(target - self.em1_cmd, -max_step, max_step)
        em1_vel = clamp(self.em1_cmd, -self.w1_lim, self.w1_lim)
        # b) friction compensation, TanhFriction at the measured w2.
        tau_f = 0.0
        if self.fcomp:
            tau_f = clamp((self.fb * fabs(w2) + self.fc + self.fd * fabs(fd)) * tanh(w2 / self.fws),
                          -limit, limit)
        # d / e) load-cell feedback on fresh samples.
        stale = updated = False
        if self.feedback != FB_NONE and new:
            if age < 0.0 or age > self.max_age:
                stale = True
            else:
                elapsed = self.since_stamp - age
                if not self.have_sample and not (elapsed > 0.0):
                    elapsed = dt
                if elapsed > 0.0:
                    fmax = self.fmax
                    if self.feedback == FB_PID:
                        r = self.pid.step(fd, fm, 0.0, elapsed)
                        self.correction = clamp(r[0], -fmax, fmax)
                        updated = not r[5]
                    elif self.have_command:
                        raw = clamp(self.prev_net - fm, -2.0 * fmax, 2.0 * fmax)
                        self.correction = clamp(self.dob.step(raw, elapsed), -fmax, fmax)
                        updated = True
                    if updated:
                        self.have_sample, self.since_stamp = True, age
        # a) feedforward; force part and friction part each limited before the sum.
        tau_force = clamp((fd + self.correction) * self.r / self.R2, -2.0 * limit, 2.0 * limit)
        tau2 = tau_force + tau_f
        em2 = clamp(tau2, -limit, limit)
        self.prev_net = (em2 - tau_f) * self.R2 / self.r
        self.have_command = True
        return (em2, em1_vel, tau_f, self.correction, em2 != tau2, False, stale, updated)


# ---- one physics step ----------------------------------------------------------------------
def _tht(T, A):
    """T^T A T for 2x2 tuples, in Eigen's evaluation order ((T^T A) T)."""
    P = [[T[0][i] * A[0][j] + T[1][i] * A[1][j] for j in range(2)] for i in range(2)]
    return [[P[i][0] * T[0][j] + P[i][1] * T[1][j] for j in range(2)] for i in range(2)]


class Mechanics:
    """The mechanics of sim/plant.hpp Plant::step() for a PlantConfig dict (``dt``,
    ``actuator``, ``strap``, ``brake.static_ratio``)."""

    def __init__(self, c):
        a = c["actuator"]
        self.dt = c["dt"]
        R1, R2, r = a["R1"], a["R2"], a["r"]
        self.R1, self.R2, self.r = R1, R2, r
        # core/dynamics.hpp H and D in (v0, w1), then M = T^T H T, Dm = T^T D T.
        m, I1, I2 = a["output_mass"], a["em1"]["inertia"], a["em2"]["inertia"]
        b0, b1, b2 = a["b0"], a["em1"]["damping"], a["em2"]["damping"]
        p, q = R2 / r, -R2 / R1
        H = [[m + I2 * p * p, I2 * p * q], [I2 * p * q, I1 + I2 * q * q]]
        D = [[b0 + b2 * p * p, b2 * p * q], [b2 * p * q, b1 + b2 * q * q]]
        self.alpha, self.beta = r / R1, r / R2
        T = [[self.alpha, self.beta], [1.0, 0.0]]
        M = _tht(T, H)
        self.Dm = _tht(T, D)
        inv = 1.0 / (M[0][0] * M[1][1] - M[1][0] * M[0][1])
        self.Mi = [[M[1][1] * inv, -M[0][1] * inv], [-M[1][0] * inv, M[0][0] * inv]]
        self.k, self.c = c["strap"]["stiffness"], c["strap"]["damping"]
        self.static_ratio = c["brake"]["static_ratio"]

    def x0(self, th1, th2, x0_ref):
        return self.r * (th1 / self.R1 + th2 / self.R2) + x0_ref

    def tension(self, x0, w1, w2, y, yd):
        """Strap tension max(0, k d + c d') while stretched, d = x0 - y."""
        d = x0 - y
        if d <= 0.0:
            return 0.0
        f = self.k * d + self.c * ((self.alpha * w1 + self.beta * w2) - yd)
        return f if f > 0.0 else 0.0

    def step(self, th1, th2, w1, w2, stuck, tension, tau1, tau2, tf1, tf2, cap_k):
        """One step from (th1, th2, w1, w2, stuck) with the strap tension at the step start,
        the driver torques, the line frictions and the kinetic brake capacity of the step.
        Returns (th1, th2, w1, w2, stuck, signed brake torque)."""
        dt, Dm, Mi = self.dt, self.Dm, self.Mi
        q0 = (tau1 - tf1 - self.alpha * tension) - (Dm[0][0] * w1 + Dm[0][1] * w2)
        q1 = (tau2 - tf2 - self.beta * tension) - (Dm[1][0] * w1 + Dm[1][1] * w2)
        wf0 = w1 + dt * (Mi[0][0] * q0 + Mi[0][1] * q1)
        wf1 = w2 + dt * (Mi[1][0] * q0 + Mi[1][1] * q1)
        # Brake: stick if the torque that stops w2 within the step is within the capacity.
        lam = -wf1 / (dt * Mi[1][1])
        cap = self.static_ratio * cap_k if stuck else cap_k
        if fabs(lam) <= cap:
            stuck = True
        else:
            lam = -cap_k if wf1 > 0.0 else cap_k
            stuck = False
        dl = dt * lam
        w1 = wf0 + dl * Mi[0][1]
        w2 = 0.0 if stuck else wf1 + dl * Mi[1][1]
        return th1 + dt * w1, th2 + dt * w2, w1, w2, stuck, lam
