// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Assistance force controllers (paper Fig. "controller" a-e), one composable block:
/// feedforward `tau2 = F_d r / R2`, optional friction compensation, optional EM1 nullspace
/// speed offset, optional load-cell feedback (PID or disturbance observer). The five
/// algorithms of the paper and their combination are presets of these switches
/// (docs/control_blocks.md).

#include <cstdint>

#include "dualmotor/control/filters.hpp"
#include "dualmotor/control/pid.hpp"
#include "dualmotor/core/friction.hpp"
#include "dualmotor/core/kinematics.hpp"
#include "dualmotor/core/params.hpp"
#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/validation.hpp"

namespace dualmotor {

/// The paper's five assistance controllers and the recommended combination.
enum class ForceAlgorithm : std::uint8_t {
  kOpenLoop = 0,            ///< a) `tau2 = F_d r / R2`
  kFrictionComp = 1,        ///< b) a + friction compensation (paper tanh model)
  kFrictionCompOffset = 2,  ///< c) b + EM1 nullspace speed offset
  kPid = 3,                 ///< d) feedforward + PID on the load-cell force
  kDob = 4,                 ///< e) disturbance observer with a Q-filter
  kFrictionOffsetDob = 5,   ///< b + c + e combined
};

/// Inputs of a force controller for one control period.
template <typename S = double>
struct ForceControlInput {
  S force_desired = S(0);   ///< desired strap force F_d (the unloading force) [N]
  S force_measured = S(0);  ///< newest load-cell value [N]
  S force_age = S(0);       ///< age of that value, `time - force_stamp` (>= 0) [s]
  bool force_new = false;   ///< true on the first period in which this value is seen
  S v0 = S(0);              ///< output (strap) speed [m/s]
  S w1 = S(0);              ///< EM1 speed [rad/s]
  S w2 = S(0);              ///< EM2 speed [rad/s]

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("force_desired", &ForceControlInput::force_desired, "N",
      "desired strap force F_d (the unloading force)");
    v("force_measured", &ForceControlInput::force_measured, "N", "newest load-cell value");
    v("force_age", &ForceControlInput::force_age, "s",
      "age of that value, `time - force_stamp` (>= 0)");
    v("force_new", &ForceControlInput::force_new, "-",
      "true on the first period in which this value is seen");
    v("v0", &ForceControlInput::v0, "m/s", "output (strap) speed");
    v("w1", &ForceControlInput::w1, "rad/s", "EM1 speed");
    v("w2", &ForceControlInput::w2, "rad/s", "EM2 speed");
  }
};

/// Outputs of a force controller for one control period.
template <typename S = double>
struct ForceControlOutput {
  S em2_torque = S(0);            ///< EM2 torque command, within the configured limit [N m]
  S em1_velocity = S(0);          ///< EM1 speed set-point [rad/s] (0 unless the offset is used)
  S friction_torque = S(0);       ///< friction compensation included in em2_torque [N m]
  S feedback_force = S(0);        ///< PID correction or DOB estimate d_hat, at the strap [N]
  bool saturated = false;         ///< true when em2_torque was limited this period
  bool invalid_input = false;     ///< a non-finite input or dt, or an invalid configuration:
                                  ///< safe output (no correction, no friction term), state held
  bool force_stale = false;       ///< a new load-cell sample was older than max_force_age
                                  ///< (ignored; the last correction is held)
  bool feedback_updated = false;  ///< the PID/DOB consumed a load-cell sample this period

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("em2_torque", &ForceControlOutput::em2_torque, "N m",
      "EM2 torque command, within the configured limit");
    v("em1_velocity", &ForceControlOutput::em1_velocity, "rad/s",
      "EM1 speed set-point (0 unless the offset is used)");
    v("friction_torque", &ForceControlOutput::friction_torque, "N m",
      "friction compensation included in em2_torque");
    v("feedback_force", &ForceControlOutput::feedback_force, "N",
      "PID correction or DOB estimate d_hat, at the strap");
    v("saturated", &ForceControlOutput::saturated, "-",
      "true when em2_torque was limited this period");
    v("invalid_input", &ForceControlOutput::invalid_input, "-",
      "a non-finite input or dt, or an invalid configuration: safe output (no correction, no "
      "friction term), state held");
    v("force_stale", &ForceControlOutput::force_stale, "-",
      "a new load-cell sample was older than max_force_age (ignored; the last correction is held)");
    v("feedback_updated", &ForceControlOutput::feedback_updated, "-",
      "the PID/DOB consumed a load-cell sample this period");
  }
};

/// Load-cell feedback of a ForceController.
/// @ingroup control
enum class ForceFeedback : std::uint8_t {
  kNone = 0,  ///< open loop (a, b, c)
  kPid = 1,   ///< d) PID on the force error `F_d - F_meas`, F_d as feedforward
  kDob = 2,   ///< e) disturbance observer with a first-order Q-filter
};

/// Parameters of ForceController. Start from `preset(algorithm, actuator_params)`.
/// @ingroup control
template <typename S = double>
struct ForceControlConfig {
  using Feedback = ForceFeedback;  ///< load-cell feedback kind

  bool friction_compensation = false;   ///< b: add tau_f(w2, F_d) from `friction`
  TanhFriction<S> friction{};           ///< the paper's model at EM2's shaft (identify it)
  bool nullspace_offset = false;        ///< c: EM1 runs at em1_offset_speed (ramped)
  S em1_offset_speed = S(-600);         ///< EM1 speed set-point with the offset on [rad/s];
                                        ///< EM2 then turns `-R2/R1 *` this faster (+18 rad/s)
  S em1_offset_ramp = S(600);           ///< rate limit of the EM1 set-point [rad/s^2], > 0
  S em1_speed_limit = S(794.7);         ///< |EM1 set-point| limit [rad/s] (EM1 no-load speed)
  Feedback feedback = Feedback::kNone;  ///< d / e: load-cell feedback
  PidConfig<S> pid = default_pid();     ///< d: gains in strap-force units [N/N, N/(N s)]
  S dob_cutoff = S(2);                  ///< e: first-order Q-filter cut-off [Hz], > 0
  S em2_torque_limit = S(2.18);         ///< |tau2| limit [N m] (ActuatorParams em2 peak)
  S max_feedback_force = S(981);        ///< |PID correction| and |d_hat| limit at the strap [N]
  S max_force_age = S(0.15);            ///< load-cell samples older than this are ignored [s]

  /// The paper's controller `a` with the actuator's limits: EM2 torque limit = usable peak
  /// torque, EM1 speed limit = no-load speed, offset -min(600, 0.9 limit) rad/s ramped in 1 s,
  /// feedback limit = the strap force of EM2's peak torque, PID kp 0.3, ki 3 /s (stable with a
  /// one-sample load-cell delay at 10-80 samples/s), Q-filter 2 Hz, samples valid 0.15 s.
  static ForceControlConfig preset(ForceAlgorithm a, const ActuatorParams<S>& p) noexcept {
    ForceControlConfig c;
    c.em2_torque_limit = p.em2.usable_peak_torque();
    c.em1_speed_limit = p.em1.no_load_speed();
    const S w_off = S(0.9) * c.em1_speed_limit;
    c.em1_offset_speed = -(w_off < S(600) ? w_off : S(600));
    c.em1_offset_ramp = -c.em1_offset_speed;  // 1 s to reach the offset
    c.max_feedback_force = c.em2_torque_limit * p.R2 / p.r;
    c.pid = default_pid();
    c.pid.output_min = -c.max_feedback_force;
    c.pid.output_max = c.max_feedback_force;
    switch (a) {
      case ForceAlgorithm::kFrictionComp:
        c.friction_compensation = true;
        break;
      case ForceAlgorithm::kFrictionCompOffset:
        c.friction_compensation = true;
        c.nullspace_offset = true;
        break;
      case ForceAlgorithm::kPid:
        c.feedback = Feedback::kPid;
        break;
      case ForceAlgorithm::kDob:
        c.feedback = Feedback::kDob;
        break;
      case ForceAlgorithm::kFrictionOffsetDob:
        c.friction_compensation = true;
        c.nullspace_offset = true;
        c.feedback = Feedback::kDob;
        break;
      case ForceAlgorithm::kOpenLoop:
      default:
        break;
    }
    return c;
  }

  /// Every invalid field (section "force_control", sub-sections for friction and pid).
  Validation validate() const noexcept {
    Validation v;
    const char* sec = "force_control";
    friction.validate(v, "force_control.friction");
    v.positive(sec, "em1_speed_limit", em1_speed_limit);
    const S lim = em1_speed_limit;
    v.range(sec, "em1_offset_speed", em1_offset_speed, -lim, lim, false, false,
            "within EM1's speed limit em1_speed_limit");
    v.positive(sec, "em1_offset_ramp", em1_offset_ramp);
    v.range(sec, "feedback", static_cast<int>(feedback), 0.0, 2.0, false, false,
            "0 = none, 1 = PID, 2 = DOB");
    pid.validate(v, "force_control.pid");
    v.positive(sec, "dob_cutoff", dob_cutoff);
    v.positive(sec, "em2_torque_limit", em2_torque_limit);
    v.positive(sec, "max_feedback_force", max_feedback_force);
    v.positive(sec, "max_force_age", max_force_age);
    return v;
  }

  /// PID defaults for the force loop (limits set by preset()).
  static PidConfig<S> default_pid() noexcept {
    PidConfig<S> c;
    c.kp = S(0.3);
    c.ki = S(3);
    c.kd = S(0);
    c.derivative_time_constant = S(0.02);
    c.output_min = S(-981);
    c.output_max = S(981);
    c.anti_windup = AntiWindup::kBackCalculation;
    c.kb = S(10);
    return c;
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("friction_compensation", &ForceControlConfig::friction_compensation, "-",
      "b: add tau_f(w2, F_d) from `friction`");
    v("friction", &ForceControlConfig::friction, "-",
      "the paper's model at EM2's shaft (identify it)");
    v("nullspace_offset", &ForceControlConfig::nullspace_offset, "-",
      "c: EM1 runs at em1_offset_speed (ramped)");
    v("em1_offset_speed", &ForceControlConfig::em1_offset_speed, "rad/s",
      "EM1 speed set-point with the offset on; EM2 then turns `-R2/R1 *` this faster (+18 rad/s)");
    v("em1_offset_ramp", &ForceControlConfig::em1_offset_ramp, "rad/s^2",
      "rate limit of the EM1 set-point, > 0");
    v("em1_speed_limit", &ForceControlConfig::em1_speed_limit, "rad/s",
      "|EM1 set-point| limit (EM1 no-load speed)");
    v("feedback", &ForceControlConfig::feedback, "-", "d / e: load-cell feedback");
    v("pid", &ForceControlConfig::pid, "N/N, N/(N s)", "d: gains in strap-force units");
    v("dob_cutoff", &ForceControlConfig::dob_cutoff, "Hz", "e: first-order Q-filter cut-off, > 0");
    v("em2_torque_limit", &ForceControlConfig::em2_torque_limit, "N m",
      "|tau2| limit (ActuatorParams em2 peak)");
    v("max_feedback_force", &ForceControlConfig::max_feedback_force, "N",
      "|PID correction| and |d_hat| limit at the strap");
    v("max_force_age", &ForceControlConfig::max_force_age, "s",
      "load-cell samples older than this are ignored");
  }
};

/// The assistance force controller (paper Fig. "controller"), for one EM2 line in HS mode:
///
///     tau2 = clamp( (F_d + c) r / R2 + tau_f(w2, F_d),  +-em2_torque_limit )
///     em1_velocity = ramp(nullspace_offset ? em1_offset_speed : 0)
///
/// - `tau_f` (b) is the TanhFriction model at the *measured* w2. With the nullspace offset
///   (c) EM1 turning at w1 changes w2 by `-R2 w1 / R1` at the same output speed
///   (`v0/r = w1/R1 + w2/R2`), so EM2 is kept away from zero speed, where the tanh model is
///   poor; the friction that acts is the one at the actual w2, which is what is measured. The
///   output is force controlled, so EM1's motion does not move it; the only transient is EM1's
///   acceleration reacting through H's coupling, `|dF| = I2 R2^2 |dw1/dt| / (r R1)` (0.20 N for
///   the prototype at 600 rad/s^2).
/// - `c` (d) is the PID correction `PID(F_d - F_meas)` (F_d is the feedforward).
/// - `c` (e) is the DOB estimate `d_hat = Q(s)[(R2/r)(tau2_prev - tau_f_prev) - F_meas]`,
///   `Q = 1/(tau_q s + 1)`: with a plant `F = (R2/r) tau2 - D` (D: friction and any other
///   force deficit, at the strap) the raw estimate equals D and d_hat -> D with Q's time
///   constant, so F -> F_d. The friction term is excluded from the raw estimate so that b + e
///   estimates only the residual (no double compensation). tau2_prev is the *applied*
///   (limited) torque, so saturation does not wind the observer up.
/// - Slow load cell: PID and DOB update only on `force_new` samples, with the time elapsed
///   between sample stamps (stamp = now - force_age), and ignore samples older than max_force_age;
///   between samples the last correction is held. The first sample after reset() uses the time
///   since reset().
/// - Any non-finite input or dt (or an invalid configuration) gives the safe output
///   `tau2 = clamp(F_d r/R2)` (0 if F_d is not finite), no correction, no friction term, EM1
///   set-point held, `invalid_input` set, state unchanged. Every output is finite and within
///   its limit for any input.
/// @ingroup control
template <typename S = double>
class ForceController {
 public:
  using Config = ForceControlConfig<S>;  ///< parameter struct

  /// Open-loop controller (`preset(kOpenLoop, prototype_params())`), prototype kinematics.
  ForceController() noexcept
      : ForceController(Config::preset(ForceAlgorithm::kOpenLoop, prototype_params<S>()),
                        Kinematics<S>{}) {}
  /// Controller with parameters `cfg` for the differential `kin`. If `cfg.validate()` fails
  /// (or the kinematics are not positive and finite), every step returns the safe output
  /// with `invalid_input` set.
  ForceController(const Config& cfg, const Kinematics<S>& kin) noexcept
      : cfg_(cfg), kin_(kin), pid_(cfg.pid), dob_(q_config(cfg)) {
    valid_ = cfg_.validate().ok() && kin_.R1 > S(0) && kin_.R2 > S(0) && kin_.r > S(0) &&
             is_finite(kin_.R1) && is_finite(kin_.R2) && is_finite(kin_.r);
    reset();
  }

  /// Clears the PID integrator, the Q-filter, the held correction, the EM1 ramp (back to 0)
  /// and the sample clock; re-arms the offset. @rt_safe
  void reset() noexcept {
    pid_.reset();
    dob_.reset(S(0));
    correction_ = S(0);
    em1_cmd_ = S(0);
    offset_active_ = true;
    since_stamp_ = S(0);
    have_sample_ = false;
    have_command_ = false;
    prev_net_force_ = S(0);
  }

  /// Switches the nullspace offset on or off at run time (the EM1 set-point ramps to the
  /// offset or back to 0); no effect unless `config().nullspace_offset`. @rt_safe
  void set_offset_active(bool active) noexcept { offset_active_ = active; }
  /// True when the offset is armed.
  bool offset_active() const noexcept { return offset_active_; }

  /// One control period of `dt` [s]. @rt_safe
  ForceControlOutput<S> step(const ForceControlInput<S>& in, S dt) noexcept {
    ForceControlOutput<S> out;
    const bool inputs_finite = is_finite(in.force_desired) && is_finite(in.force_measured) &&
                               is_finite(in.force_age) && is_finite(in.v0) && is_finite(in.w1) &&
                               is_finite(in.w2) && is_finite(dt) && dt > S(0);
    if (!valid_ || !inputs_finite) return safe_output(in.force_desired);
    // Time since the stamp of the last accepted sample (since reset() before the first one);
    // relative, so float keeps its resolution however long the controller runs.
    if (since_stamp_ < S(1e6)) since_stamp_ += dt;
    const S limit = cfg_.em2_torque_limit;

    // c) EM1 nullspace offset, rate limited.
    const S target = (cfg_.nullspace_offset && offset_active_) ? cfg_.em1_offset_speed : S(0);
    const S max_step = cfg_.em1_offset_ramp * dt;
    em1_cmd_ += clamp(target - em1_cmd_, -max_step, max_step);
    out.em1_velocity = clamp(em1_cmd_, -cfg_.em1_speed_limit, cfg_.em1_speed_limit);

    // b) friction compensation at the measured EM2 speed.
    const S tau_f = cfg_.friction_compensation
                        ? clamp(cfg_.friction.torque(in.w2, in.force_desired), -limit, limit)
                        : S(0);

    // d / e) load-cell feedback, only on fresh samples.
    if (cfg_.feedback != ForceFeedback::kNone && in.force_new) {
      if (in.force_age < S(0) || in.force_age > cfg_.max_force_age) {
        out.force_stale = true;
      } else {
        S elapsed = since_stamp_ - in.force_age;
        if (!have_sample_ && !(elapsed > S(0))) elapsed = dt;
        if (elapsed > S(0)) {
          const S fmax = cfg_.max_feedback_force;
          if (cfg_.feedback == ForceFeedback::kPid) {
            const auto r = pid_.step(in.force_desired, in.force_measured, S(0), elapsed);
            correction_ = clamp(r.output, -fmax, fmax);
            out.feedback_updated = !r.input_rejected;
          } else if (have_command_) {
            const S raw = clamp(prev_net_force_ - in.force_measured, S(-2) * fmax, S(2) * fmax);
            correction_ = clamp(dob_.step(raw, elapsed), -fmax, fmax);
            out.feedback_updated = true;
          }
          if (out.feedback_updated) {
            have_sample_ = true;
            since_stamp_ = in.force_age;
          }
        }
      }
    }

    // a) feedforward; the force part and the friction part are each limited before the sum.
    const S f_cmd = in.force_desired + correction_;
    const S tau_force = clamp(f_cmd * kin_.r / kin_.R2, S(-2) * limit, S(2) * limit);
    const S tau2 = tau_force + tau_f;
    out.em2_torque = clamp(tau2, -limit, limit);
    out.saturated = out.em2_torque != tau2;
    out.friction_torque = tau_f;
    out.feedback_force = correction_;
    // The force-producing part of the torque actually commanded (for the DOB's next sample).
    prev_net_force_ = (out.em2_torque - tau_f) * kin_.R2 / kin_.r;
    have_command_ = true;
    return out;
  }

  /// Parameters.
  const Config& config() const noexcept { return cfg_; }
  /// Ratios and drum radius.
  const Kinematics<S>& kinematics() const noexcept { return kin_; }
  /// False when the configuration failed validation (every step then returns the safe output).
  bool valid() const noexcept { return valid_; }
  /// The held feedback correction (PID output or d_hat) [N].
  S correction() const noexcept { return correction_; }

 private:
  static FirstOrderConfig<S> q_config(const Config& c) noexcept {
    FirstOrderConfig<S> q;
    q.cutoff = c.dob_cutoff;
    return q;
  }
  ForceControlOutput<S> safe_output(S force_desired) const noexcept {
    ForceControlOutput<S> out;
    const S limit = valid_ ? cfg_.em2_torque_limit : S(0);
    const S tau = (valid_ && is_finite(force_desired)) ? force_desired * kin_.r / kin_.R2 : S(0);
    out.em2_torque = clamp(tau, -limit, limit);
    out.saturated = out.em2_torque != tau;
    const S w_lim = valid_ ? cfg_.em1_speed_limit : S(0);
    out.em1_velocity = clamp(em1_cmd_, -w_lim, w_lim);
    out.invalid_input = true;
    return out;
  }

  Config cfg_;
  Kinematics<S> kin_;
  Pid<S> pid_;
  LowPass1<S> dob_;
  bool valid_ = false;
  S correction_ = S(0);
  S em1_cmd_ = S(0);
  bool offset_active_ = true;
  S since_stamp_ = S(0);
  bool have_sample_ = false;
  bool have_command_ = false;
  S prev_net_force_ = S(0);
};

}  // namespace dualmotor
