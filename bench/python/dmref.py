# SPDX-License-Identifier: MIT
"""Pure-Python reference of the lift controller step and of the simulated lift, for the
performance comparison of issue 6 (bench/python/bench_python.py).

A line-by-line transcription of include/dualmotor/control/*.hpp (LiftController<double> and
every block it composes) and include/dualmotor/sim/*.hpp (Plant, drivers, LuGre lines, brake
servo, patient, sensors, SimulatedActuator, the ScenarioRunner schedule), written in plain
Python floats with the same operation order, so that it agrees with the C++ to round-off
(tests/python/test_bench_python_equivalence.py checks 1e-9). Plain floats are used instead of
numpy arrays: every quantity is a scalar or a 2-vector, and numpy's per-call overhead (~1 us)
would make a numpy version slower, not faster (see docs/performance.md).

Configurations are the nested dicts produced by the bindings' ``to_dict()`` (LiftConfig,
SimConfig), i.e. the C++ field names. Not used by the library itself.
"""
from __future__ import annotations

import math

isfinite = math.isfinite
fabs = math.fabs
exp = math.exp
expm1 = math.expm1
tanh = math.tanh
G = 9.80665
TWO_PI = 6.283185307179586476925
INF = math.inf

# Enum values (as in the C++ headers).
TRANSFER, ASSISTANCE, FALL_ARREST, FALL_RECOVERY, FAULT = 0, 1, 2, 3, 4
(EV_UP, EV_DOWN, EV_STOP, EV_TO_ASSIST, EV_TO_TRANSFER, EV_SET_FORCE, EV_SET_MASS, EV_RESET,
 EV_FALL, EV_EM2_STOPPED, EV_AT_REST, EV_RECOVERY_DONE, EV_FAULT) = range(13)
(REQ_NONE, REQ_UP, REQ_DOWN, REQ_STOP, REQ_TO_ASSIST, REQ_TO_TRANSFER, REQ_SET_FORCE,
 REQ_SET_MASS, REQ_RESET) = range(9)
FB_NONE, FB_PID, FB_DOB = 0, 1, 2
AW_NONE, AW_CLAMP, AW_BACKCALC = 0, 1, 2
PH_IDLE, PH_BRAKING, PH_HANDOVER, PH_STOPPED = 0, 1, 2, 3
FAULT_POWER_LOSS = 1 << 4


def _enum(v, names):
    """Enum value from to_dict() (its name), a pybind11 enum or an int -> int."""
    if isinstance(v, str):
        return names.index(v)
    return int(v) if not hasattr(v, "value") else int(v.value)


_FEEDBACK = ("NONE", "PID", "DOB")
_ANTI_WINDUP = ("NONE", "CLAMPING", "BACK_CALCULATION")
_PATIENT_MODE = ("IMPOSED", "FREE")


def clamp(x, lo, hi):
    """dualmotor::clamp: NaN -> lo."""
    return (x if x <= hi else hi) if x >= lo else lo


def sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


# ---------------------------------------------------------------------------------------------
# Controller blocks
# ---------------------------------------------------------------------------------------------
class LowPass1:
    __slots__ = ("cutoff", "y", "dt", "alpha")

    def __init__(self, cutoff):
        self.cutoff = cutoff
        self.y = 0.0
        self.dt = -1.0
        self.alpha = 0.0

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
    __slots__ = ("tc", "x_prev", "y", "dt", "beta", "gain", "primed")

    def __init__(self, tc):
        self.tc = tc
        self.x_prev = 0.0
        self.y = 0.0
        self.dt = -1.0
        self.beta = 0.0
        self.gain = 0.0
        self.primed = False

    def reset(self):
        self.primed = False
        self.y = 0.0

    def step(self, x, dt):
        if not isfinite(x) or not isfinite(dt) or not (dt > 0.0):
            return self.y
        if not self.primed:
            self.primed = True
            self.x_prev = x
            self.y = 0.0
            return 0.0
        if dt != self.dt:
            self.dt = dt
            if self.tc > 0.0:
                r = dt / self.tc
                self.beta = exp(-r)
                self.gain = -expm1(-r) / dt
            else:
                self.beta = 0.0
                self.gain = 1.0 / dt
        self.y = self.beta * self.y + self.gain * (x - self.x_prev)
        self.x_prev = x
        return self.y


class Pid:
    def __init__(self, c):
        self.kp, self.ki, self.kd = c["kp"], c["ki"], c["kd"]
        self.omin, self.omax = c["output_min"], c["output_max"]
        self.aw = _enum(c["anti_windup"], _ANTI_WINDUP)
        self.kb = c["kb"]
        self.deriv = Derivative(c["derivative_time_constant"])
        self.bc_dt = -1.0
        self.bc_factor = 0.0
        self.reset()

    def reset(self):
        self.integral = 0.0
        self.deriv.reset()
        self.pending = False
        self.target = 0.0
        self.last = (clamp(0.0, self.omin, self.omax), True)

    def step(self, sp, y, ff, dt):
        """Returns (output, input_rejected)."""
        if not isfinite(sp) or not isfinite(y) or not isfinite(ff) or not isfinite(dt) or \
                not (dt > 0.0):
            return (self.last[0], True)
        d_saved = (self.deriv.x_prev, self.deriv.y, self.deriv.dt, self.deriv.beta,
                   self.deriv.gain, self.deriv.primed)
        e = sp - y
        p = self.kp * e
        d = -self.kd * self.deriv.step(y, dt)
        bounded = self.aw != AW_NONE
        if self.pending:
            i = self.target - ff - p - d
        else:
            i_c = self.integral + self.ki * e * dt
            u_c = ff + p + i_c + d
            if self.aw == AW_CLAMP:
                hi = u_c > self.omax and self.ki * e > 0.0
                lo = u_c < self.omin and self.ki * e < 0.0
                i = self.integral if (hi or lo) else i_c
            elif self.aw == AW_BACKCALC:
                if dt != self.bc_dt:
                    self.bc_dt = dt
                    self.bc_factor = -expm1(-self.kb * dt)
                i = i_c + self.bc_factor * (clamp(u_c, self.omin, self.omax) - u_c)
            else:
                i = i_c
        u = ff + p + i + d
        if bounded and (u > self.omax or u < self.omin):
            i = clamp(i, self.omin, self.omax)
            u = ff + p + i + d
        if not (isfinite(p) and isfinite(d) and isfinite(i) and isfinite(u)):
            dv = self.deriv
            dv.x_prev, dv.y, dv.dt, dv.beta, dv.gain, dv.primed = d_saved
            return (self.last[0], True)
        self.integral = i
        self.pending = False
        out = clamp(u, self.omin, self.omax)
        self.last = (out, False)
        return (out, False)


class ForceController:
    def __init__(self, c, R1, R2, r):
        self.fc = c["friction_compensation"]
        f = c["friction"]
        self.fb_, self.fc_, self.fd_, self.fws = f["b"], f["c"], f["d"], f["w_s"]
        self.offset = c["nullspace_offset"]
        self.off_speed = c["em1_offset_speed"]
        self.off_ramp = c["em1_offset_ramp"]
        self.w1_lim = c["em1_speed_limit"]
        self.feedback = _enum(c["feedback"], _FEEDBACK)
        self.pid = Pid(c["pid"])
        self.dob = LowPass1(c["dob_cutoff"])
        self.limit = c["em2_torque_limit"]
        self.fmax = c["max_feedback_force"]
        self.max_age = c["max_force_age"]
        self.R1, self.R2, self.r = R1, R2, r
        self.reset()

    def reset(self):
        self.pid.reset()
        self.dob.reset(0.0)
        self.correction = 0.0
        self.em1_cmd = 0.0
        self.offset_active = True
        self.since_stamp = 0.0
        self.have_sample = False
        self.have_command = False
        self.prev_net = 0.0

    def step(self, fd, fm, age, new, v0, w1, w2, dt):
        """Returns (em2_torque, em1_velocity, friction_torque, feedback_force, saturated)."""
        if not (isfinite(fd) and isfinite(fm) and isfinite(age) and isfinite(v0) and
                isfinite(w1) and isfinite(w2) and isfinite(dt) and dt > 0.0):
            lim = self.limit
            tau = fd * self.r / self.R2 if isfinite(fd) else 0.0
            t2 = clamp(tau, -lim, lim)
            return (t2, clamp(self.em1_cmd, -self.w1_lim, self.w1_lim), 0.0, 0.0, t2 != tau)
        if self.since_stamp < 1e6:
            self.since_stamp += dt
        limit = self.limit
        target = self.off_speed if (self.offset and self.offset_active) else 0.0
        max_step = self.off_ramp * dt
        self.em1_cmd += clamp(target - self.em1_cmd, -max_step, max_step)
        em1_vel = clamp(self.em1_cmd, -self.w1_lim, self.w1_lim)
        if self.fc:
            tau_f = clamp((self.fb_ * fabs(w2) + self.fc_ + self.fd_ * fabs(fd)) *
                          tanh(w2 / self.fws), -limit, limit)
        else:
            tau_f = 0.0
        if self.feedback != FB_NONE and new:
            if age < 0.0 or age > self.max_age:
                pass
            else:
                elapsed = self.since_stamp - age
                if not self.have_sample and not (elapsed > 0.0):
                    elapsed = dt
                if elapsed > 0.0:
                    fmax = self.fmax
                    updated = False
                    if self.feedback == FB_PID:
                        out, rej = self.pid.step(fd, fm, 0.0, elapsed)
                        self.correction = clamp(out, -fmax, fmax)
                        updated = not rej
                    elif self.have_command:
                        raw = clamp(self.prev_net - fm, -2.0 * fmax, 2.0 * fmax)
                        self.correction = clamp(self.dob.step(raw, elapsed), -fmax, fmax)
                        updated = True
                    if updated:
                        self.have_sample = True
                        self.since_stamp = age
        f_cmd = fd + self.correction
        tau_force = clamp(f_cmd * self.r / self.R2, -2.0 * limit, 2.0 * limit)
        tau2 = tau_force + tau_f
        em2 = clamp(tau2, -limit, limit)
        self.prev_net = (em2 - tau_f) * self.R2 / self.r
        self.have_command = True
        return (em2, em1_vel, tau_f, self.correction, em2 != tau2)


class FallDetector:
    def __init__(self, c):
        self.v_detect = c["v_detect"]
        self.hyst = c["hysteresis"]
        self.min_periods = c["min_periods"]
        self.debounce = c["debounce_time"]
        self.reset()

    def reset(self):
        self.detected = False
        self.time = self.crossing = self.speed = self.height = 0.0
        self.count = 0
        self.counted = 0.0
        self.first = 0.0

    def step(self, v0, x0, t, dt):
        if self.detected:
            return True
        release = -(self.v_detect - self.hyst)
        if isfinite(v0) and v0 <= -self.v_detect:
            if self.count == 0:
                self.first = t
            self.count += 1
            if isfinite(dt) and dt > 0.0:
                self.counted += dt
            if self.count >= self.min_periods and self.counted >= self.debounce:
                self.detected = True
                self.time = t
                self.crossing = self.first
                self.speed = v0
                self.height = x0
        elif not (isfinite(v0) and v0 <= release):
            self.count = 0
            self.counted = 0.0
        return self.detected


class BrakeCal:
    def __init__(self, c):
        self.k = c["k"]
        self.open = c["angle_open"]
        self.contact = c["angle_contact"]
        self.amax = c["angle_max"]
        self.servo_speed = c["servo"]["max_speed"]

    def max_torque(self):
        return self.k * (self.amax - self.contact)

    def torque_at(self, a):
        if not (a > self.contact):
            return 0.0
        aa = a if a < self.amax else self.amax
        return self.k * (aa - self.contact)

    def angle_for(self, tau):
        """Returns (angle, saturated)."""
        if math.isnan(tau):
            return (self.amax, False)
        if tau <= 0.0:
            return (self.open, False)
        a = self.contact + tau / self.k
        if a >= self.amax:
            return (self.amax, a > self.amax)
        return (a, False)


class ServoTracker:
    __slots__ = ("angle", "speed")

    def __init__(self, angle, speed):
        self.angle = angle
        self.speed = speed

    def step(self, cmd, dt):
        if not isfinite(cmd) or not isfinite(dt) or not (dt > 0.0):
            return self.angle
        mm = self.speed * dt
        d = cmd - self.angle
        self.angle = self.angle + mm if d > mm else (self.angle - mm if d < -mm else cmd)
        return self.angle


class FallArrest:
    def __init__(self, c, act, cal):
        self.a_d = c["law"]["a_d"]
        self.max_force = c["law"]["max_force"]
        self.k = c["k"]
        self.em1_speed = c["em1_speed"]
        self.em1_max_accel = c["em1_max_accel"]
        self.w2_stop = c["w2_stop"]
        self.stop_time = c["stop_time"]
        self.v_rest = c["v_rest"]
        self.rest_time = c["rest_time"]
        self.max_braking_time = c["max_braking_time"]
        self.ff_on = c["em2_feedforward"]
        self.r, self.R1, self.R2, self.g = act["r"], act["R1"], act["R2"], act["g"]
        self.law_max = act["brake"]["max_torque"]
        self.cal = cal
        self.tau2_max = act["em2"]["peak_torque"]
        self.servo = ServoTracker(cal.open, cal.servo_speed)
        self.reset()

    def reset(self):
        self.phase = PH_IDLE
        self.t = 0.0
        self.phase_time = 0.0
        self.v_det = 0.0
        self.mass = 0.0
        self.w1_ref = 0.0

    def start(self, v_detect, mass, angle):
        self.reset()
        self.servo.angle = angle if (angle >= 0.0 and isfinite(angle)) else self.cal.open
        self.v_det = v_detect if (isfinite(v_detect) and v_detect < 0.0) else -0.9
        self.mass = mass
        self.phase = PH_BRAKING

    def _law(self):
        """BrakeLaw::torque -> (torque, torque_wanted, saturated, invalid)."""
        mx = self.law_max
        if self.max_force:
            return (mx, mx, False, False)
        m = self.mass
        if not (isfinite(m) and m > 0.0):
            return (mx, mx, False, True)
        fdes = m * (self.g + self.a_d)
        t = (self.r / self.R2) * fdes
        sat = t > mx
        return (mx if sat else t, t, sat, False)

    def _em2(self, v0, ff, v_ref):
        req = ff + self.k * (v_ref - v0)
        if not isfinite(req):
            return (0.0, True)
        t = clamp(req, -self.tau2_max, self.tau2_max)
        return (t, t != req)

    def step(self, v0, w1, w2, dt):
        """Returns (em1_velocity, em2_torque, brake_torque, brake_angle, v_ref, ff, phase,
        phase_changed, em2_saturated, brake_saturated)."""
        h = dt if (isfinite(dt) and dt > 0.0) else 0.0
        before = self.phase
        cal = self.cal
        em1 = em2 = btq = v_ref = ff = 0.0
        bang = 0.0
        em2_sat = b_sat = False
        ph = self.phase
        if ph == PH_IDLE:
            btq = cal.max_torque()
            bang = cal.amax
        elif ph == PH_BRAKING:
            self.t += h
            torque, wanted, sat, invalid = self._law()
            timeout = self.t >= self.max_braking_time
            b_sat = sat
            if timeout:
                btq = cal.max_torque()
                bang = cal.amax
            else:
                btq = torque
                bang, asat = cal.angle_for(torque)
                b_sat = b_sat or asat
            vr = 0.0 if self.max_force else self.v_det + self.a_d * self.t
            v_ref = vr if vr < 0.0 else 0.0
            em1 = -self.em1_speed
            est = cal.torque_at(self.servo.step(bang, h))
            if self.ff_on and not self.max_force and not invalid:
                f = wanted - est
                ff = f if f > 0.0 else 0.0
            em2, em2_sat = self._em2(v0, ff, v_ref)
            still = isfinite(w2) and fabs(w2) < self.w2_stop
            self.phase_time = self.phase_time + h if still else 0.0
            if (still and self.phase_time >= self.stop_time) or timeout:
                self.phase = PH_HANDOVER
                self.phase_time = 0.0
                self.w1_ref = w1 if isfinite(w1) else -self.em1_speed
        elif ph == PH_HANDOVER:
            self.t += h
            rate = self.em1_max_accel
            if not self.max_force:
                wanted = self.R1 * self.a_d / self.r
                if wanted < rate:
                    rate = wanted
            dw = rate * h
            w = self.w1_ref
            self.w1_ref = w + dw if w < -dw else (w - dw if w > dw else 0.0)
            em1 = self.w1_ref
            v_ref = self.r * self.w1_ref / self.R1
            btq = cal.max_torque()
            bang = cal.amax
            cal.torque_at(self.servo.step(bang, h))
            em2, em2_sat = self._em2(v0, 0.0, v_ref)
            rest = self.w1_ref == 0.0 and isfinite(v0) and fabs(v0) < self.v_rest
            self.phase_time = self.phase_time + h if rest else 0.0
            if rest and self.phase_time >= self.rest_time:
                self.phase = PH_STOPPED
                self.phase_time = 0.0
        else:
            self.t += h
            btq = cal.max_torque()
            bang = cal.amax
        return (em1, em2, btq, bang, v_ref, ff, self.phase, self.phase != before, em2_sat, b_sat)


class Weighing:
    def __init__(self, c):
        self.still_speed = c["still_speed"]
        self.settle = c["settle_time"]
        self.min_samples = c["min_samples"]
        self.max_sd = c["max_sd"]
        self.tare = c["tare_mass"]
        self.g = c["g"]
        self.reset()

    def reset(self):
        self.valid = False
        self.mass = self.force_mean = self.force_sd = 0.0
        self.samples = 0
        self.still_time = 0.0
        self.mean = 0.0
        self.m2 = 0.0

    def step(self, v0, force, new, dt):
        if not (isfinite(v0) and fabs(v0) < self.still_speed):
            self.reset()
            return
        if isfinite(dt) and dt > 0.0:
            self.still_time += dt
        if self.still_time < self.settle or not new:
            return
        if not isfinite(force):
            return
        x = force
        self.samples += 1
        d = x - self.mean
        self.mean += d / self.samples
        self.m2 += d * (x - self.mean)
        self.force_mean = self.mean
        var = self.m2 / (self.samples - 1) if self.samples > 1 else 0.0
        self.force_sd = math.sqrt(var)
        self.mass = self.mean / self.g - self.tare
        self.valid = self.samples >= self.min_samples and self.force_sd <= self.max_sd
        if self.samples >= self.min_samples and not self.valid:
            self.samples = 0
            self.mean = 0.0
            self.m2 = 0.0


class SafetyMonitor:
    """Returns only whether a fault is present (cause codes as in safety.hpp)."""

    def __init__(self, c, act):
        self.c = c
        self.dt_min, self.dt_max = c["dt_min"], c["dt_max"]
        self.tol = c["clock_tolerance"]
        self.margin, self.fmax = c["force_margin"], c["force_max"]
        self.stale = c["encoder_stale_periods"]
        self.max_age = c["load_cell_max_age"]
        # Not every binding exposes max_time_jump yet: the C++ default (1 s) then.
        self.max_jump = c.get("max_time_jump", 1.0)
        e1, e2 = act["em1"], act["em2"]
        self.w1_max = c["speed_factor"] * (e1["supply_voltage"] / e1["torque_constant"])
        self.w2_max = c["speed_factor"] * (e2["supply_voltage"] / e2["torque_constant"])
        self.reset()

    def reset(self):
        self.latched = 0
        self.current = 0
        self.have_time = False
        self.have_enc = False
        self.last_time = 0.0
        self.last_enc = 0.0
        self.enc_repeats = 0

    def step(self, m, dt):
        self.current = self.check(m, dt)
        if self.current and not self.latched:
            self.latched = self.current
        return self.latched

    def check(self, m, dt):
        t, th1, th2, w1, w2, enc, force, fstamp, faults = m
        time_back = self.have_time and isfinite(t) and t < self.last_time
        time_jump = self.have_time and isfinite(t) and t > self.last_time + self.max_jump
        if isfinite(t):
            self.last_time = t
            self.have_time = True
        if isfinite(enc):
            self.enc_repeats = self.enc_repeats + 1 if (self.have_enc and
                                                        not (enc > self.last_enc)) else 0
            self.last_enc = enc
            self.have_enc = True
        if not (isfinite(t) and isfinite(th1) and isfinite(th2) and isfinite(w1) and
                isfinite(w2) and isfinite(enc) and isfinite(force) and isfinite(fstamp) and
                isfinite(dt)):
            return 1
        if faults != 0:
            return 10
        if dt < self.dt_min or dt > self.dt_max:
            return 6
        if time_back or time_jump:
            return 9
        if enc > t + self.tol or fstamp > t + self.tol:
            return 9
        if fabs(w1) > self.w1_max:
            return 2
        if fabs(w2) > self.w2_max:
            return 3
        if force < -self.margin:
            return 4
        if force > self.fmax:
            return 5
        if self.enc_repeats >= self.stale:
            return 7
        if t - fstamp > self.max_age:
            return 8
        return 0


class LiftController:
    """LiftController<double>::step for a valid configuration (the benchmark's)."""

    def __init__(self, cfg):
        self.cfg = cfg
        a = cfg["actuator"]
        self.R1, self.R2, self.r = a["R1"], a["R2"], a["r"]
        self.cal = BrakeCal(cfg["brake"])
        self.fsm = cfg["fsm"]
        self.hs_capacity = self.fsm["hs_capacity"]
        self.safety = SafetyMonitor(cfg["safety"], a)
        self.det = FallDetector(cfg["detector"])
        self.arrest = FallArrest(cfg["arrest"], a, self.cal)
        self.weighing = Weighing(cfg["weighing"])
        self.force = ForceController(cfg["force"], self.R1, self.R2, self.r)
        self.t2_peak = a["em2"]["peak_torque"]
        e1 = a["em1"]
        self.w1_noload = e1["supply_voltage"] / e1["torque_constant"]
        pk = e1["peak_torque"]
        if e1["gearbox_torque_limit"] > 0.0:
            gg = e1["gearbox_torque_limit"] / e1["gearbox_ratio"]
            pk = gg if gg < pk else pk
        self.t1_peak = pk
        self.normally_closed = a["brake"]["normally_closed"]
        for k in ("transfer_speed", "recovery_speed", "recovery_gain", "recovery_tolerance",
                  "recovery_settle", "unloading_force", "unloading_rate", "brake_settle_time",
                  "em2_release_time"):
            setattr(self, k, cfg[k])
        self.reset()

    def reset(self):
        self.mode = TRANSFER
        self.safety.reset()
        self.det.reset()
        self.arrest.reset()
        self.weighing.reset()
        self.force.reset()
        self.servo = ServoTracker(self.cal.amax, self.cal.servo_speed)
        self.force_target = self.unloading_force
        self.have_ref = False
        self.x0_ref = 0.0
        self.last_force_stamp = 0.0
        self.have_force_stamp = False
        self.fresh = False
        self.dir = 0
        self.engaging = False
        self.engage_time = 0.0
        self.em2_hold = 0.0
        self.fd = 0.0
        self.mass = 0.0
        self.mass_valid = False
        self.recovery_target = 0.0
        self.recovery_time = 0.0
        self.last_em2 = 0.0
        self.detection_speed = 0.0
        self.detection_height = 0.0

    def safe(self):
        return (0.0, 0.0, 0.0, self.cal.max_torque(), self.cal.amax)

    def step(self, m, req, value, jog, dt):
        """m = (time, theta1, theta2, w1, w2, encoder_stamp, force, force_stamp, faults).
        Returns (em1_velocity, em1_torque, em2_torque, brake_torque, brake_angle)."""
        h = dt if (isfinite(dt) and dt > 0.0) else 0.0
        t, th1, th2, w1, w2, enc, force, fstamp, faults = m
        R1, R2, r = self.R1, self.R2, self.r
        v0 = r * (w1 / R1 + w2 / R2)
        x_abs = r * (th1 / R1 + th2 / R2)
        if not self.have_ref and isfinite(x_abs):
            self.x0_ref = x_abs
            self.have_ref = True
        x0 = x_abs - self.x0_ref
        self.fresh = not self.have_force_stamp or fstamp != self.last_force_stamp
        if isfinite(fstamp):
            self.last_force_stamp = fstamp
            self.have_force_stamp = True
        self.safety.step(m, dt)
        if self.safety.latched and self.mode != FAULT:
            self.event(EV_FAULT, m, v0, value)
        if req != REQ_NONE:
            self.event(_REQ_TO_EVENT[req], m, v0, value)
        mode = self.mode
        if mode == TRANSFER:
            c = self.transfer(force, v0, jog, h)
        elif mode == ASSISTANCE:
            c = self.assistance(m, v0, x0, value, h)
        elif mode == FALL_ARREST:
            c = self.fall_arrest(m, v0, value, h)
        elif mode == FALL_RECOVERY:
            c = self.fall_recovery(m, v0, x0, value, h)
        else:
            c = self.safe()
        if self.mode == FAULT:
            c = self.safe()
        c = self.output_stage(c, m, v0, value)
        self.servo.step(c[4], h)
        self.last_em2 = c[2]
        return c

    def guard(self, e, force, v0, value):
        """ModeFsm::handle -> (accepted, to)."""
        mode = self.mode
        to = _TABLE.get((mode, e))
        if to is None:
            return False
        f = self.fsm
        if e == EV_TO_ASSIST:
            if not (force <= f["hs_capacity"]) or not self.mass_valid:
                return False
            if not (f["mass_min"] <= self.mass <= f["mass_max"]):
                return False
            if not (self.mass * f["g"] <= f["brake_force"]):
                return False
            if not (fabs(v0) <= f["max_switch_speed"]):
                return False
        elif (e == EV_TO_TRANSFER or e == EV_STOP) and mode == ASSISTANCE:
            if not (force <= f["hold_capacity"]):
                return False
        elif e == EV_SET_FORCE:
            if not (value >= 0.0 and value <= f["hs_capacity"]):
                return False
        elif e == EV_SET_MASS:
            if not (value >= f["mass_min"] and value <= f["mass_max"]):
                return False
        elif e == EV_RESET:
            if self.safety.current:
                return False
        self.mode = to
        return True

    def event(self, e, m, v0, value):
        frm = self.mode
        if not self.guard(e, m[6], v0, value):
            return False
        if e == EV_UP:
            self.dir = 1
        elif e == EV_DOWN:
            self.dir = -1
        elif e == EV_STOP:
            self.dir = 0
        elif e == EV_SET_FORCE:
            self.force_target = value
        elif e == EV_SET_MASS:
            self.mass = value
            self.mass_valid = True
        elif e == EV_RESET:
            if not self.safety.current:
                self.safety.latched = 0
        if self.mode != frm:
            self.enter(frm, self.mode, m)
        return True

    def enter(self, frm, to, m):
        self.dir = 0
        self.engage_time = 0.0
        if to == TRANSFER:
            self.engaging = frm == ASSISTANCE
            self.em2_hold = self.last_em2
            self.weighing.reset()
            self.det.reset()
        elif to == ASSISTANCE:
            self.engaging = True
            f = m[6] if isfinite(m[6]) else 0.0
            self.fd = clamp(f, 0.0, self.hs_capacity)
            self.det.reset()
            self.force.reset()
        elif to == FALL_ARREST:
            self.engaging = False
            self.detection_speed = self.det.speed
            self.detection_height = self.det.height
            self.arrest.start(self.det.speed, self.mass if self.mass_valid else -1.0,
                              self.servo.angle)
        elif to == FALL_RECOVERY:
            self.engaging = False
            self.recovery_target = self.det.height
            self.recovery_time = 0.0
        else:
            self.engaging = False

    def transfer(self, force, v0, jog, h):
        w = self.weighing
        w.step(v0, force, self.fresh, h)
        if w.valid and isfinite(w.mass) and (not self.mass_valid or w.mass > self.mass):
            self.mass = w.mass
            self.mass_valid = True
        tb, ba = self.cal.max_torque(), self.cal.amax
        if self.engaging:
            closed = self.servo.angle >= self.cal.amax
            if closed:
                self.engage_time += h
            t_rel = self.engage_time - self.brake_settle_time
            k = 1.0
            if t_rel > 0.0:
                k = 1.0 - t_rel / self.em2_release_time
            if k <= 0.0:
                k = 0.0
                self.engaging = False
            return (0.0, 0.0, self.em2_hold * k, tb, ba)
        if not isfinite(jog):
            jog = 0.0
        elif jog > 1.0 or jog < -1.0:
            jog = clamp(jog, -1.0, 1.0)
        d = float(self.dir) if self.dir != 0 else jog
        return (d * self.transfer_speed * self.R1 / self.r, 0.0, 0.0, tb, ba)

    def assistance(self, m, v0, x0, value, h):
        if self.det.step(v0, x0, m[0], h):
            self.event(EV_FALL, m, v0, value)
            return self.fall_arrest(m, v0, value, h)
        target = clamp(self.force_target, 0.0, self.hs_capacity)
        df = self.unloading_rate * h
        fd = self.fd
        self.fd = fd + df if fd < target - df else (fd - df if fd > target + df else target)
        if self.engaging:
            t2 = self.fd * self.r / self.R2
            if self.servo.angle <= self.cal.contact:
                self.engaging = False
                self.force.reset()
            return (0.0, 0.0, t2, 0.0, self.cal.open)
        o = self.force.step(self.fd, m[6], m[0] - m[7], self.fresh, v0, m[3], m[4], h)
        return (o[1], 0.0, o[0], 0.0, self.cal.open)

    def fall_arrest(self, m, v0, value, h):
        o = self.arrest.step(v0, m[3], m[4], h)
        c = (o[0], 0.0, o[1], o[2], o[3])
        if o[7] and o[6] == PH_HANDOVER:
            self.event(EV_EM2_STOPPED, m, v0, value)
        if o[7] and o[6] == PH_STOPPED:
            self.event(EV_AT_REST, m, v0, value)
        return c

    def fall_recovery(self, m, v0, x0, value, h):
        e = self.recovery_target - x0
        v = self.recovery_gain * e
        if not isfinite(v):
            v = 0.0
        if v > self.recovery_speed or v < -self.recovery_speed:
            v = clamp(v, -self.recovery_speed, self.recovery_speed)
        em1 = v * self.R1 / self.r
        arrived = fabs(e) <= self.recovery_tolerance and fabs(v0) < 0.01
        self.recovery_time = self.recovery_time + h if arrived else 0.0
        if arrived and self.recovery_time >= self.recovery_settle:
            self.event(EV_RECOVERY_DONE, m, v0, value)
            em1 = 0.0
        return (em1, 0.0, 0.0, self.cal.max_torque(), self.cal.amax)

    def output_stage(self, c, m, v0, value):
        em1v, em1t, em2, btq, bang = c
        if not (isfinite(em1v) and isfinite(em1t) and isfinite(em2) and isfinite(btq) and
                isfinite(bang)):
            if not self.safety.latched:
                self.safety.latched = 11
            if self.mode != FAULT:
                self.event(EV_FAULT, m, v0, value)
            em1v, em1t, em2, btq, bang = self.safe()
        t2 = self.t2_peak
        if em2 > t2 or em2 < -t2:
            em2 = clamp(em2, -t2, t2)
        w1 = self.w1_noload
        if em1v > w1 or em1v < -w1:
            em1v = clamp(em1v, -w1, w1)
        t1 = self.t1_peak
        if em1t > t1 or em1t < -t1:
            em1t = clamp(em1t, -t1, t1)
        cal = self.cal
        if bang < cal.open or bang > cal.amax:
            bang = clamp(bang, cal.open, cal.amax)
        tb = cal.max_torque()
        if btq < 0.0 or btq > tb:
            btq = clamp(btq, 0.0, tb)
        return (em1v, em1t, em2, btq, bang)


_REQ_TO_EVENT = {REQ_UP: EV_UP, REQ_DOWN: EV_DOWN, REQ_STOP: EV_STOP,
                 REQ_TO_ASSIST: EV_TO_ASSIST, REQ_TO_TRANSFER: EV_TO_TRANSFER,
                 REQ_SET_FORCE: EV_SET_FORCE, REQ_SET_MASS: EV_SET_MASS, REQ_RESET: EV_RESET}
# kTransitions (fsm.hpp): (from, event) -> to.
_TABLE = {
    (TRANSFER, EV_UP): TRANSFER, (TRANSFER, EV_DOWN): TRANSFER, (TRANSFER, EV_STOP): TRANSFER,
    (TRANSFER, EV_TO_ASSIST): ASSISTANCE, (TRANSFER, EV_SET_FORCE): TRANSFER,
    (TRANSFER, EV_SET_MASS): TRANSFER, (TRANSFER, EV_FAULT): FAULT,
    (ASSISTANCE, EV_STOP): TRANSFER, (ASSISTANCE, EV_TO_TRANSFER): TRANSFER,
    (ASSISTANCE, EV_SET_FORCE): ASSISTANCE, (ASSISTANCE, EV_FALL): FALL_ARREST,
    (ASSISTANCE, EV_FAULT): FAULT,
    (FALL_ARREST, EV_EM2_STOPPED): FALL_ARREST, (FALL_ARREST, EV_AT_REST): FALL_RECOVERY,
    (FALL_ARREST, EV_FAULT): FAULT,
    (FALL_RECOVERY, EV_STOP): TRANSFER, (FALL_RECOVERY, EV_RECOVERY_DONE): TRANSFER,
    (FALL_RECOVERY, EV_FAULT): FAULT,
    (FAULT, EV_STOP): FAULT, (FAULT, EV_RESET): TRANSFER, (FAULT, EV_FAULT): FAULT,
}


# ---------------------------------------------------------------------------------------------
# Simulator (sim/*.hpp), double precision as in C++
# ---------------------------------------------------------------------------------------------
class LineFriction:
    """sim::LineFriction: LuGre, or the elasto-plastic variant when elastic_fraction > 0."""
    __slots__ = ("on", "Fc", "Fs", "ws", "delta", "s0", "s1", "b", "mu", "z", "frac",
                 "mu_static", "damp_e")

    def __init__(self, c):
        self.on = c["enabled"]
        g = c["lugre"]
        self.Fc, self.Fs, self.ws, self.delta = g["Fc"], g["Fs"], g["ws"], g["delta"]
        self.s0, self.s1, self.b, self.mu = g["sigma0"], g["sigma1"], g["b"], g["mu_load"]
        self.frac = c.get("elastic_fraction", 0.0)
        ms = c.get("mu_load_static", 0.0)
        self.mu_static = ms if ms != 0.0 else self.mu
        self.damp_e = c.get("elastic_damping", 0.0)
        self.z = 0.0

    def _stribeck(self, fc, fs, w):
        u = fabs(w) / self.ws
        e = u * u if self.delta == 2.0 else u ** self.delta
        return fc + (fs - fc) * exp(-e)

    def step(self, w, load, dt):
        if not self.on:
            return 0.0
        if self.frac > 0.0:
            return self._elastoplastic(w, load, dt)
        if not isfinite(w) or not isfinite(load) or not isfinite(dt) or not (dt > 0.0):
            return self.s0 * self.z
        aw = fabs(w)
        if aw == 0.0:
            return self.s0 * self.z
        extra = self.mu * fabs(load)
        g = self._stribeck(self.Fc + extra, self.Fs + extra, w)
        z_ss = sign(w) * g / self.s0
        x = self.s0 * aw * dt / g
        ome = -expm1(-x)
        mean_factor = ome / x if x > 1e-4 else 1.0 - x / 2.0
        z0 = self.z
        z1 = z_ss + (z0 - z_ss) * (1.0 - ome)
        z_mean = z_ss + (z0 - z_ss) * mean_factor
        self.z = z1
        return self.s0 * z_mean + self.s1 * (z1 - z0) / dt + self.b * w

    def _elastoplastic(self, w, load, dt):
        s0 = self.s0
        if not isfinite(w) or not isfinite(load) or not isfinite(dt) or not (dt > 0.0):
            return s0 * self.z
        aw = fabs(w)
        if aw == 0.0:
            return s0 * self.z
        s = 1.0 if w > 0.0 else -1.0
        f = fabs(load)
        fc = self.Fc + self.mu * f
        u_ss = self._stribeck(self.Fc + self.mu * f, self.Fs + self.mu_static * f, w) / s0
        u_ba = self.frac * fc / s0
        u0 = s * self.z
        u = u0
        h = dt
        integral = 0.0
        elastic_time = 0.0
        if u < u_ba:
            te = (u_ba - u) / aw
            t = te if te < h else h
            integral += (u + 0.5 * aw * t) * t
            u += aw * t
            h -= t
            elastic_time = t
        if h > 0.0:
            if u < u_ss:
                band = u_ss - u_ba
                alpha = (0.5 + 0.5 * math.sin(3.14159265358979323846 * (u - 0.5 * (u_ss + u_ba)) /
                                              band)) if band > 0.0 else 1.0
                v0 = aw * (1.0 - alpha * u / u_ss)
                k = aw * alpha / u_ss
                tc = h
                if alpha < 1.0:
                    gap = u_ss - u
                    x_star = k * gap / v0
                    tc = -math.log1p(-x_star) / k if k > 0.0 else gap / v0
                t = tc if tc < h else h
                x = k * t
                phi = -expm1(-x) / x if x > 1e-6 else 1.0 - 0.5 * x
                psi = (1.0 - phi) / x if x > 1e-4 else 0.5 - x / 6.0
                integral += (u + v0 * t * psi) * t
                u = u_ss if t < h else u + v0 * t * phi
                h -= t
                if h > 0.0:
                    integral += u_ss * h
                    u = u_ss
                    h = 0.0
            else:
                x = aw * h / u_ss
                ome = -expm1(-x)
                mean_factor = ome / x if x > 1e-4 else 1.0 - 0.5 * x
                integral += (u_ss + (u - u_ss) * mean_factor) * h
                u = u_ss + (u - u_ss) * (1.0 - ome)
        self.z = s * u
        du_e = aw * elastic_time
        return (s0 * s * integral / dt + (self.damp_e * s * du_e + self.s1 * s * (u - u0 - du_e)) /
                dt + self.b * w)


def _torque_limits(m, peak, w):
    lo, hi = -peak, peak
    R = m["resistance"]
    if R > 0.0:
        kt = m["torque_constant"]
        V = m["supply_voltage"]
        vhi = kt * (V - kt * w) / R
        vlo = kt * (-V - kt * w) / R
        if vhi < hi:
            hi = vhi
        if vlo > lo:
            lo = vlo
        if hi < lo:
            hi = lo = 0.5 * (hi + lo)
    return lo, hi


def _usable_peak(m):
    pk = m["peak_torque"]
    if m["gearbox_torque_limit"] > 0.0:
        g = m["gearbox_torque_limit"] / m["gearbox_ratio"]
        return g if g < pk else pk
    return pk


class TorqueLoop:
    __slots__ = ("bw", "gain", "m", "peak", "tau")

    def __init__(self, c, motor):
        self.bw, self.gain = c["bandwidth"], c["torque_gain"]
        self.m = motor
        self.peak = _usable_peak(motor)
        self.tau = 0.0

    def step(self, ref, w, dt):
        lo, hi = _torque_limits(self.m, self.peak, w)
        g = self.gain * ref
        r = lo if g < lo else (hi if g > hi else g)
        self.tau += (r - self.tau) * (1.0 - exp(-self.bw * dt))
        t = self.tau
        self.tau = lo if t < lo else (hi if t > hi else t)
        return self.tau


class Em1Driver:
    def __init__(self, c, motor):
        self.rate, self.kp, self.ki, self.max_speed = c["rate"], c["kp"], c["ki"], c["max_speed"]
        self.loop = TorqueLoop(c["torque_loop"], motor)
        self.integ = self.ref = self.timer = 0.0

    def step(self, vel_mode, w_set, tau_set, w, dt):
        if vel_mode:
            self.timer -= dt
            if self.timer <= 0.5 * dt:
                self.timer += 1.0 / self.rate
                ms = self.max_speed
                ws = -ms if w_set < -ms else (ms if w_set > ms else w_set)
                e = ws - w
                lo, hi = _torque_limits(self.loop.m, self.loop.peak, w)
                trial = self.integ + self.ki * e / self.rate
                u = self.kp * e + trial
                if (u < hi or e < 0.0) and (u > lo or e > 0.0):
                    self.integ = trial
                out = self.kp * e + self.integ
                self.ref = lo if out < lo else (hi if out > hi else out)
        else:
            self.integ = self.loop.tau
            self.timer = 0.0
            self.ref = tau_set
        return self.loop.step(self.ref, w, dt)


class BrakeServo:
    """The servo's delay line as a list of (t, angle) in time order (the C++ ring of 256)."""

    def __init__(self, c):
        self.c = c
        self.angle_min, self.angle_max = c["angle_min"], c["angle_max"]
        self.delay, self.rate = c["delay"], c["rate_limit"]
        self.contact, self.full = c["contact_angle"], c["full_angle"]
        self.pf, self.ps, self.kappa = c["preload_fraction"], c["preload_span"], c["progressive"]
        self.max_torque, self.static_ratio = c["max_torque"], c["static_ratio"]
        self.angle = self.clamp(c["initial_angle"])
        self.target = self.angle
        self.slots = []

    def clamp(self, a):
        return self.angle_min if a < self.angle_min else (self.angle_max if a > self.angle_max
                                                          else a)

    def command(self, t, a):
        if not isfinite(a):
            return
        self.slots.append((t, self.clamp(a)))
        if len(self.slots) > 256:
            del self.slots[0]

    def step(self, t, dt):
        due = t - self.delay + 0.5 * dt
        slots = self.slots
        for k in range(len(slots) - 1, -1, -1):
            s = slots[k]
            if s[0] <= due:
                self.target = s[1]
                if k > 0:
                    del slots[:k]  # older commands can never be the newest due one again
                break
        ms = self.rate * dt
        d = self.target - self.angle
        self.angle += ms if d > ms else (-ms if d < -ms else d)

    def kinetic(self):
        u = (self.angle - self.contact) / (self.full - self.contact)
        if not (u > 0.0):
            return 0.0
        if u > 1.0:
            u = 1.0
        pre = self.pf * (u / self.ps if u < self.ps else 1.0)
        spring = (1.0 - self.pf) * (u + self.kappa * u * u) / (1.0 + self.kappa)
        return self.max_torque * (pre + spring)


class Patient:
    def __init__(self, c, knots):
        self.mass, self.g = c["mass"], c["g"]
        self.fall_time = c["fall_time"]
        self.res_support, self.res_tc = c["residual_support"], c["residual_time_constant"]
        self.contact_on, self.ch = c["contact_enabled"], c["contact_height"]
        self.ck, self.cd = c["contact_stiffness"], c["contact_damping"]
        self.kt = [k[0] for k in knots]
        self.ky = [k[1] for k in knots]
        self.kv = [k[2] for k in knots]
        self.free = _enum(c["initial_mode"], _PATIENT_MODE) == 1
        self.fallen = False
        self.fall_instant = 0.0
        self.leg0 = 0.0
        if not self.free:
            self.y, self.yd, _ = self.evaluate(0.0)
        else:
            self.y, self.yd = c["initial_height"], 0.0

    def evaluate(self, t):
        kt, ky, kv = self.kt, self.ky, self.kv
        n = len(kt)
        if n == 0:
            return 0.0, 0.0, 0.0
        if t <= kt[0] or n == 1:
            return ky[0], 0.0, 0.0
        if t >= kt[n - 1]:
            return ky[n - 1], 0.0, 0.0
        lo, hi = 0, n - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if kt[mid] <= t:
                lo = mid
            else:
                hi = mid
        py, pv, qy, qv = ky[lo], kv[lo], ky[hi], kv[hi]
        h = kt[hi] - kt[lo]
        s = (t - kt[lo]) / h
        s2 = s * s
        s3 = s2 * s
        h00, h10 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s
        h01, h11 = -2 * s3 + 3 * s2, s3 - s2
        d00, d10 = 6 * s2 - 6 * s, 3 * s2 - 4 * s + 1
        d01, d11 = -6 * s2 + 6 * s, 3 * s2 - 2 * s
        e00, e10, e01, e11 = 12 * s - 6, 6 * s - 4, -12 * s + 6, 6 * s - 2
        y = h00 * py + h10 * h * pv + h01 * qy + h11 * h * qv
        v = (d00 * py + d10 * h * pv + d01 * qy + d11 * h * qv) / h
        a = (e00 * py + e10 * h * pv + e01 * qy + e11 * h * qv) / (h * h)
        return y, v, a

    def step(self, t, dt, strap):
        if not self.free and t >= self.fall_time:
            self.free = True
            self.fallen = True
            self.fall_instant = t
            self.leg0 = self.res_support * self.mass * self.g
        if not self.free:
            self.y, self.yd, _ = self.evaluate(t + dt)
            return
        y, yd = self.y, self.yd
        cf = 0.0
        if self.contact_on and not (y >= self.ch):
            f = self.ck * (self.ch - y) - self.cd * yd
            cf = f if f > 0.0 else 0.0
        leg = self.leg0 * exp(-(t - self.fall_instant) / self.res_tc) if self.fallen else 0.0
        acc = (strap + cf + leg) / self.mass - self.g
        self.yd = yd + dt * acc
        self.y = y + dt * self.yd


class Plant:
    def __init__(self, c, knots):
        a = c["actuator"]
        self.a = a
        self.dt = c["dt"]
        R1, R2, r = a["R1"], a["R2"], a["r"]
        self.R1, self.R2, self.r = R1, R2, r
        # Dynamics H, D (core/dynamics.hpp), then M = T^T H T, Dm = T^T D T, T = [[al, be], [1, 0]].
        m, I1, I2 = a["output_mass"], a["em1"]["inertia"], a["em2"]["inertia"]
        b0, b1, b2 = a["b0"], a["em1"]["damping"], a["em2"]["damping"]
        aa, cc = R2 / r, -R2 / R1
        H = ((m + I2 * aa * aa, I2 * aa * cc), (I2 * aa * cc, I1 + I2 * cc * cc))
        D = ((b0 + b2 * aa * aa, b2 * aa * cc), (b2 * aa * cc, b1 + b2 * cc * cc))
        al, be = r / R1, r / R2
        T = ((al, be), (1.0, 0.0))
        self.alpha, self.beta = al, be
        M = _tht(T, H)
        Dm = _tht(T, D)
        det = M[0][0] * M[1][1] - M[1][0] * M[0][1]
        inv = 1.0 / det
        self.Mi = ((M[1][1] * inv, -M[0][1] * inv), (-M[1][0] * inv, M[0][0] * inv))
        self.Dm = Dm
        self.patient = Patient(c["patient"], knots)
        self.f1 = LineFriction(c["friction1"])
        self.f2 = LineFriction(c["friction2"])
        self.servo = BrakeServo(c["brake"])
        self.em1 = Em1Driver(c["em1_driver"], a["em1"])
        self.em2 = TorqueLoop(c["em2_driver"], a["em2"])
        self.sk, self.sc = c["strap"]["stiffness"], c["strap"]["damping"]
        self.steps = 0
        self.th1 = self.th2 = self.w1 = self.w2 = 0.0
        self.cmd = (True, 0.0, 0.0, 0.0)
        p = c["patient"]
        t0 = c["initial_tension"] if c["initial_tension"] >= 0.0 else p["mass"] * p["g"]
        self.x0_ref = self.patient.y + t0 / self.sk
        self.stuck = True
        self.lam = 0.0

    def time(self):
        return self.steps * self.dt

    def x0(self):
        return self.r * (self.th1 / self.R1 + self.th2 / self.R2) + self.x0_ref

    def strap_tension(self):
        p = self.patient
        d = self.x0() - p.y
        if d <= 0.0:
            return 0.0
        f = self.sk * d + self.sc * ((self.alpha * self.w1 + self.beta * self.w2) - p.yd)
        return f if f > 0.0 else 0.0

    def set_command(self, vel_mode, w1, t1, t2, angle):
        self.cmd = (vel_mode, w1 if isfinite(w1) else 0.0, t1 if isfinite(t1) else 0.0,
                    t2 if isfinite(t2) else 0.0)
        if isfinite(angle):
            self.servo.command(self.time(), angle)

    def step(self):
        dt = self.dt
        t = self.steps * dt
        sv = self.servo
        sv.step(t, dt)
        cap_k = sv.kinetic()
        cap_s = sv.static_ratio * cap_k
        w1, w2 = self.w1, self.w2
        vm, w1s, t1s, t2s = self.cmd
        tau1 = self.em1.step(vm, w1s, t1s, w1, dt)
        tau2 = self.em2.step(t2s, w2, dt)
        ten = self.strap_tension()
        tf1 = self.f1.step(w1, ten, dt)
        tf2 = self.f2.step(w2, ten, dt)
        Dm, Mi = self.Dm, self.Mi
        q0 = (tau1 - tf1 - self.alpha * ten) - (Dm[0][0] * w1 + Dm[0][1] * w2)
        q1 = (tau2 - tf2 - self.beta * ten) - (Dm[1][0] * w1 + Dm[1][1] * w2)
        wf0 = w1 + dt * (Mi[0][0] * q0 + Mi[0][1] * q1)
        wf1 = w2 + dt * (Mi[1][0] * q0 + Mi[1][1] * q1)
        k = Mi[1][1]
        lam_stick = -wf1 / (dt * k)
        cap = cap_s if self.stuck else cap_k
        if fabs(lam_stick) <= cap:
            lam = lam_stick
            self.stuck = True
        else:
            lam = -cap_k if wf1 > 0.0 else cap_k
            self.stuck = False
        self.lam = lam
        dl = dt * lam
        w1 = wf0 + dl * Mi[0][1]
        w2 = wf1 + dl * Mi[1][1]
        if self.stuck:
            w2 = 0.0
        self.w1, self.w2 = w1, w2
        self.th1 += dt * w1
        self.th2 += dt * w2
        self.patient.step(t, dt, ten)
        self.steps += 1


def _tht(T, A):
    """T^T A T for 2x2 tuples, in Eigen's evaluation order ((T^T A) T)."""
    tt = ((T[0][0], T[1][0]), (T[0][1], T[1][1]))
    P = tuple(tuple(tt[i][0] * A[0][j] + tt[i][1] * A[1][j] for j in range(2)) for i in range(2))
    return tuple(tuple(P[i][0] * T[0][j] + P[i][1] * T[1][j] for j in range(2)) for i in range(2))


class NoiseRng:
    """xoshiro256** seeded by splitmix64, Box-Muller (sim/noise.hpp)."""
    M = (1 << 64) - 1

    def __init__(self, seed):
        M = self.M
        x = seed & M
        s = []
        for _ in range(4):
            x = (x + 0x9E3779B97F4A7C15) & M
            z = x
            z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M
            z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M
            s.append(z ^ (z >> 31))
        self.s = s
        self.spare = None

    def next(self):
        M = self.M
        s = self.s
        x = (s[1] * 5) & M
        result = ((((x << 7) | (x >> 57)) & M) * 9) & M
        t = (s[1] << 17) & M
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = ((s[3] << 45) | (s[3] >> 19)) & M
        return result

    def uniform(self):
        return (float(self.next() >> 11) + 1.0) * (1.0 / 9007199254740992.0)

    def normal(self):
        if self.spare is not None:
            v, self.spare = self.spare, None
            return v
        u1 = self.uniform()
        u2 = self.uniform()
        rad = math.sqrt(-2.0 * math.log(u1))
        ang = 6.283185307179586 * u2
        self.spare = rad * math.sin(ang)
        return rad * math.cos(ang)


def _round_half_away(x):
    """std::round."""
    ax = fabs(x)
    f = math.floor(ax)
    r = f + 1.0 if ax - f >= 0.5 else f
    return math.copysign(r, x)


class Encoder:
    TWO_PI = 6.283185307179586

    def __init__(self, c):
        self.cpr, self.rate, self.delay, self.cut = (c["counts_per_rev"], c["sample_rate"],
                                                     c["delay"], c["speed_cutoff"])
        self.k = 0
        self.have_prev = False
        self.prev_count = 0
        self.prev_stamp = 0.0
        self.speed = 0.0
        self.line = []  # (stamp, value, rate), newest last

    def update(self, t, dt, angle):
        due = self.k / self.rate
        if t + 0.5 * dt < due:
            return
        self.k += 1
        count = int(math.floor(angle * self.cpr / self.TWO_PI))
        q = self.TWO_PI / self.cpr
        if self.have_prev and t > self.prev_stamp:
            raw = float(count - self.prev_count) * q / (t - self.prev_stamp)
            if self.cut > 0.0:
                a = 1.0 - exp(-self.TWO_PI * self.cut * (t - self.prev_stamp))
                self.speed += a * (raw - self.speed)
            else:
                self.speed = raw
        self.have_prev = True
        self.prev_count = count
        self.prev_stamp = t
        line = self.line
        line.append((t, float(count) * q, self.speed))
        if len(line) > 64:
            del line[0]

    def read(self, t):
        tv = t - self.delay + 1e-12
        line = self.line
        for k in range(len(line) - 1, -1, -1):
            if line[k][0] <= tv:
                return line[k]
        return None


class LoadCell:
    def __init__(self, c, seed):
        self.rate, self.sd, self.res = c["sample_rate"], c["noise_sd"], c["resolution"]
        self.delay, self.offset, self.gain_err = c["delay"], c["offset"], c["gain_error"]
        self.range = c["range"]
        self.rng = NoiseRng(seed)
        self.k = 1
        self.sum = 0.0
        self.n = 0
        self.line = []

    def update(self, t, dt, force):
        self.sum += force
        self.n += 1
        due = self.k / self.rate
        if t + 0.5 * dt < due:
            return
        self.k += 1
        mean = self.sum / float(self.n) if self.n > 0 else force
        self.sum = 0.0
        self.n = 0
        noise = self.sd * self.rng.normal()
        x = mean * (1.0 + self.gain_err) + self.offset + noise
        if self.res > 0.0:
            x = _round_half_away(x / self.res) * self.res
        rg = self.range
        x = rg if x > rg else (-rg if x < -rg else x)
        line = self.line
        line.append((t, x, 0.0))
        if len(line) > 64:
            del line[0]

    def read(self, t):
        tv = t - self.delay + 1e-12
        line = self.line
        for k in range(len(line) - 1, -1, -1):
            if line[k][0] <= tv:
                return line[k]
        return None


class SimulatedActuator:
    """SimulatedActuator<double> without fault injection (power on, no injected faults)."""

    def __init__(self, c, knots):
        self.plant = Plant(c["plant"], knots)
        self.enc1 = Encoder(c["encoder1"])
        self.enc2 = Encoder(c["encoder2"])
        self.cell = LoadCell(c["load_cell"], c["seed"])
        self.dt = c["plant"]["dt"]
        p = self.plant
        self.enc1.update(0.0, self.dt, p.th1)
        self.enc2.update(0.0, self.dt, p.th2)
        self.last = (0.0, 0.0, 0.0, 0.0, c["plant"]["brake"]["initial_angle"])

    def measure(self):
        t = self.plant.steps * self.dt
        th1 = th2 = w1 = w2 = enc = 0.0
        s = self.enc1.read(t)
        if s is not None:
            enc, th1, w1 = s[0], s[1], s[2]
        s = self.enc2.read(t)
        if s is not None:
            th2, w2 = s[1], s[2]
            if s[0] < enc:
                enc = s[0]
        s = self.cell.read(t)
        if s is not None:
            force, fstamp = s[1], s[0]
        else:
            force, fstamp = 0.0, -1.0
        return (t, th1, th2, w1, w2, enc, force, fstamp, 0)

    def write(self, c):
        self.last = c
        self.plant.set_command(True, c[0], c[1], c[2], c[4])

    def advance(self, dt_control):
        ratio = dt_control / self.dt
        n = int(_round_half_away(ratio)) if isfinite(ratio) else 1
        if n < 1:
            n = 1
        p = self.plant
        e1, e2, cell = self.enc1, self.enc2, self.cell
        dt = self.dt
        for _ in range(n):
            p.step()
            t = p.steps * dt
            e1.update(t, dt, p.th1)
            e2.update(t, dt, p.th2)
            cell.update(t, dt, p.strap_tension())


# Scenario operator actions (sim/scenario.hpp OperatorAction).
ACT_ASSIST, ACT_TRANSFER, ACT_MOVE, ACT_STOP, ACT_SET_MASS, ACT_RESET = range(6)


class ScenarioRunner:
    """sim::ScenarioRunner<double>, with a minimal log instead of the Recorder (see run())."""

    def __init__(self, events, duration, control_rate, sim_cfg, knots, lift_cfg):
        self.events = events  # [(time, action, value)] in time order
        self.control_rate = control_rate
        self.sim = SimulatedActuator(sim_cfg, knots)
        self.ctrl = LiftController(lift_cfg)
        self.dt = 1.0 / control_rate
        self.total = int(_round_half_away(duration * control_rate))
        self.steps = 0
        self.warmup = 0
        self.next_event = 0
        self.queue = []
        self.jog = 0.0
        m = self.sim.measure()
        k = 0
        while k < 1000 and not (m[7] >= 0.0):
            self.sim.advance(self.dt)
            m = self.sim.measure()
            self.warmup += 1
            k += 1

    def schedule(self, t):
        half = 0.5 / self.control_rate
        ev = self.events
        while self.next_event < len(ev) and ev[self.next_event][0] <= t + half:
            _, action, value = ev[self.next_event]
            self.next_event += 1
            if action == ACT_ASSIST:
                self.queue.append((REQ_SET_FORCE, value))
                if self.ctrl.mode != ASSISTANCE:
                    self.queue.append((REQ_TO_ASSIST, 0.0))
            elif action == ACT_TRANSFER:
                self.queue.append((REQ_TO_TRANSFER, 0.0))
            elif action == ACT_MOVE:
                sp = self.ctrl.transfer_speed
                self.jog = value / sp if sp > 0.0 else 0.0
            elif action == ACT_STOP:
                self.jog = 0.0
                self.queue.append((REQ_STOP, 0.0))
            elif action == ACT_SET_MASS:
                self.queue.append((REQ_SET_MASS, value))
            elif action == ACT_RESET:
                self.queue.append((REQ_RESET, 0.0))

    def step(self):
        if self.steps + self.warmup >= self.total:
            return None
        sim = self.sim
        self.schedule(sim.plant.steps * sim.dt)
        req, value = self.queue.pop(0) if self.queue else (REQ_NONE, 0.0)
        m = sim.measure()
        c = self.ctrl.step(m, req, value, self.jog, self.dt)
        sim.write(c)
        sim.advance(self.dt)
        self.steps += 1
        return m, c

    def run(self):
        """Runs to the end; returns the columns the C++ Recorder calls time, mode, x0, w2 and
        tau2_cmd (after each period), as lists."""
        t_, mode_, x0_, w2_, em2_ = [], [], [], [], []
        p = self.sim.plant
        while True:
            r = self.step()
            if r is None:
                break
            t_.append(p.steps * p.dt)
            mode_.append(self.ctrl.mode)
            x0_.append(p.x0())
            w2_.append(p.w2)
            em2_.append(r[1][2])
        return t_, mode_, x0_, w2_, em2_
