// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Fall prevention (paper §IV.C, §V.B): fall detection on the output speed, the brake-force law
/// `tau_B = (r/R2) m (g + a_d)`, EM2's speed loop `tau2 = k (v_ref - v0)`, and the arrest
/// sequence (brake + EM2 + EM1 downward, then hand-over to EM1 in HF, then standstill).

#include <cstddef>
#include <cstdint>

#include "dualmotor/control/arrest_planner.hpp"
#include "dualmotor/control/brake.hpp"
#include "dualmotor/core/friction.hpp"
#include "dualmotor/core/kinematics.hpp"
#include "dualmotor/core/params.hpp"
#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/time.hpp"
#include "dualmotor/core/validation.hpp"

namespace dualmotor {

/// Configuration of FallDetector.
template <typename S = double>
struct FallDetectorConfig {
  S v_detect = S(0.90);        ///< downward output speed that signals a fall (magnitude) [m/s]
  S hysteresis = S(0.05);      ///< hold band below v_detect: samples in it neither count nor
                               ///< reset the debounce [m/s]
  int min_periods = 2;         ///< consecutive counting periods needed [-], >= 1
  S debounce_time = S(0.008);  ///< and at least this much time below -v_detect [s], >= 0

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "v_detect", v_detect, 0.0, 10.0, true, false);
    v.range(section, "hysteresis", hysteresis, 0.0, v_detect, false, true,
            "must be below v_detect");
    v.range(section, "min_periods", min_periods, 1.0, 1000.0);
    v.range(section, "debounce_time", debounce_time, 0.0, 1.0);
  }
  /// Every invalid field.
  Validation validate() const noexcept {
    Validation v;
    validate(v, "fall_detector");
    return v;
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("v_detect", &FallDetectorConfig::v_detect, "m/s",
      "downward output speed that signals a fall (magnitude)");
    v("hysteresis", &FallDetectorConfig::hysteresis, "m/s",
      "hold band below v_detect: samples in it neither count nor reset the debounce");
    v("min_periods", &FallDetectorConfig::min_periods, "-",
      "consecutive counting periods needed, >= 1");
    v("debounce_time", &FallDetectorConfig::debounce_time, "s",
      "and at least this much time below -v_detect, >= 0");
  }
};

/// What FallDetector recorded when it fired.
template <typename S = double>
struct FallDetection {
  bool detected = false;   ///< true once a fall was detected (latched until reset())
  Tick time = 0;           ///< time of detection (debounce complete) [us]
  Tick crossing_time = 0;  ///< time of the first sample below -v_detect of that run [us]
  S speed = S(0);          ///< output speed at detection, < 0 (downward) [m/s]
  S height = S(0);         ///< output position x0 at detection [m]

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("detected", &FallDetection::detected, "-",
      "true once a fall was detected (latched until reset())");
    v("time", &FallDetection::time, "us", "time of detection (debounce complete)");
    v("crossing_time", &FallDetection::crossing_time, "us",
      "time of the first sample below -v_detect of that run");
    v("speed", &FallDetection::speed, "m/s", "output speed at detection, < 0 (downward)");
    v("height", &FallDetection::height, "m", "output position x0 at detection");
  }
};

/// Detects a fall: the output moves down faster than `v_detect`, debounced.
///
/// A sample with `v0 <= -v_detect` counts (period count and time); a sample in the hold band
/// `(-v_detect, -(v_detect - hysteresis)]` holds the count; any other sample (or a non-finite
/// one) resets it. Detection when the count reaches `min_periods` AND the time counted reaches
/// `debounce_time`; it is latched until reset(). Worst-case delay after the speed stays beyond
/// the threshold: max(min_periods, ceil(debounce_time/dt)) periods.
/// @see paper §V.B (detection at 0.90 m/s)
template <typename S = double>
class FallDetector {
 public:
  /// Uses the default configuration.
  FallDetector() noexcept = default;
  /// Uses `cfg` (should validate).
  explicit FallDetector(const FallDetectorConfig<S>& cfg) noexcept : cfg_(cfg) {}
  /// Forgets the detection and the debounce count.
  void reset() noexcept {
    det_ = FallDetection<S>{};
    count_ = 0;
    counted_time_ = S(0);
    first_ = 0;
  }
  /// Processes one period: output speed `v0` [m/s], position `x0` [m], clock `time` [us],
  /// period `dt` [s]. @return true when a fall is detected (this period or before). @rt_safe
  bool step(S v0, S x0, Tick time, S dt) noexcept {
    if (det_.detected) return true;
    const S release = -(cfg_.v_detect - cfg_.hysteresis);
    if (is_finite(v0) && v0 <= -cfg_.v_detect) {
      if (count_ == 0) first_ = time;
      ++count_;
      if (is_finite(dt) && dt > S(0)) counted_time_ += dt;
      if (count_ >= cfg_.min_periods && counted_time_ >= cfg_.debounce_time) {
        det_.detected = true;
        det_.time = time;
        det_.crossing_time = first_;
        det_.speed = v0;
        det_.height = x0;
      }
    } else if (!(is_finite(v0) && v0 <= release)) {
      count_ = 0;
      counted_time_ = S(0);
    }
    return det_.detected;
  }
  /// True once a fall was detected.
  bool detected() const noexcept { return det_.detected; }
  /// The detection record (valid when detected).
  const FallDetection<S>& detection() const noexcept { return det_; }
  /// Periods counted in the current run [-].
  int count() const noexcept { return count_; }
  /// The configuration.
  const FallDetectorConfig<S>& config() const noexcept { return cfg_; }

 private:
  FallDetectorConfig<S> cfg_{};
  FallDetection<S> det_{};
  int count_ = 0;
  S counted_time_ = S(0);
  Tick first_ = 0;
};

/// Configuration of BrakeLaw.
template <typename S = double>
struct BrakeLawConfig {
  S a_d = S(1);            ///< desired deceleration of the patient [m/s^2]
  bool max_force = false;  ///< true: ignore a_d and the mass, apply brake.max_torque

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "a_d", a_d, 0.0, 20.0, true, false);
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("a_d", &BrakeLawConfig::a_d, "m/s^2", "desired deceleration of the patient");
    v("max_force", &BrakeLawConfig::max_force, "-",
      "true: ignore a_d and the mass, apply brake.max_torque");
  }
};

/// Output of BrakeLaw.
template <typename S = double>
struct BrakeLawOutput {
  S torque = S(0);         ///< brake torque to apply, within [0, brake.max_torque] [N m]
  S force = S(0);          ///< strap force that torque holds, `R2 torque / r` [N]
  S force_desired = S(0);  ///< `m (g + a_d)` before limiting [N]
  S torque_wanted = S(0);  ///< `(r/R2) m (g + a_d)` before limiting [N m]
  bool saturated = false;  ///< true when the law asked for more than brake.max_torque
  bool invalid = false;    ///< true when the mass was not finite or <= 0 (max torque applied)

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("torque", &BrakeLawOutput::torque, "N m",
      "brake torque to apply, within [0, brake.max_torque]");
    v("force", &BrakeLawOutput::force, "N", "strap force that torque holds, `R2 torque / r`");
    v("force_desired", &BrakeLawOutput::force_desired, "N", "`m (g + a_d)` before limiting");
    v("torque_wanted", &BrakeLawOutput::torque_wanted, "N m",
      "`(r/R2) m (g + a_d)` before limiting");
    v("saturated", &BrakeLawOutput::saturated, "-",
      "true when the law asked for more than brake.max_torque");
    v("invalid", &BrakeLawOutput::invalid, "-",
      "true when the mass was not finite or <= 0 (max torque applied)");
  }
};

/// Brake-force law `tau_B = (r/R2) m (g + a_d)`: the torque that decelerates a patient of mass
/// m at a_d once EM2's line carries the whole load. @see paper eq. (brake)
template <typename S = double>
class BrakeLaw {
 public:
  /// Takes r, R2, g and brake.max_torque from `p`.
  BrakeLaw(const BrakeLawConfig<S>& cfg, const ActuatorParams<S>& p) noexcept
      : cfg_(cfg), r_(p.r), R2_(p.R2), g_(p.g), max_(p.brake.max_torque) {}
  /// Torque for patient mass `mass` [kg]. A non-finite or non-positive mass fails closed
  /// (max torque, `invalid`). @rt_safe
  BrakeLawOutput<S> torque(S mass) const noexcept {
    BrakeLawOutput<S> o;
    if (cfg_.max_force) {
      o.torque = max_;
      o.torque_wanted = max_;
      o.force_desired = R2_ * max_ / r_;
    } else if (!(is_finite(mass) && mass > S(0))) {
      o.torque = max_;
      o.invalid = true;
      o.torque_wanted = max_;
      o.force_desired = R2_ * max_ / r_;
    } else {
      o.force_desired = mass * (g_ + cfg_.a_d);
      const S t = (r_ / R2_) * o.force_desired;
      o.torque_wanted = t;
      o.saturated = t > max_;
      o.torque = o.saturated ? max_ : t;
    }
    o.force = R2_ * o.torque / r_;
    return o;
  }
  /// The configuration.
  const BrakeLawConfig<S>& config() const noexcept { return cfg_; }

 private:
  BrakeLawConfig<S> cfg_;
  S r_, R2_, g_, max_;
};

/// Theoretical average arrest force `F = m (g + a)` [N] (paper Table "fall").
template <typename S>
constexpr S fall_arrest_force(S mass, S g, S a) noexcept {
  return mass * (g + a);
}
/// Theoretical stopping distance `x = v^2 / (2 a)` from speed v at constant deceleration a [m].
template <typename S>
constexpr S fall_stopping_distance(S v, S a) noexcept {
  return v * v / (S(2) * a);
}

/// Phases of the fall arrest sequence.
enum class FallPhase : std::uint8_t {
  kIdle = 0,      ///< not arresting (start() not called since reset)
  kBraking = 1,   ///< brake slipping at the law's torque, EM2 speed loop, EM1 driven downward
  kHandOver = 2,  ///< EM2 stopped: brake fully closed (HF), EM1 decelerates the output at a_d
  kStopped = 3,   ///< output at rest, held by EM1 (velocity 0) and the closed brake
};

/// Name of a FallPhase ("Braking", ...).
inline const char* to_string(FallPhase p) noexcept {
  switch (p) {
    case FallPhase::kIdle:
      return "Idle";
    case FallPhase::kBraking:
      return "Braking";
    case FallPhase::kHandOver:
      return "HandOver";
    case FallPhase::kStopped:
      return "Stopped";
  }
  return "?";
}

/// Which law decides the brake torque and the deceleration during an arrest.
enum class ArrestLaw : std::uint8_t {
  kPaper = 0,    ///< the paper's law: `tau_B = (r/R2) m (g + a_d)` with a fixed a_d
  kPlanner = 1,  ///< ArrestPlanner: the lowest deceleration that keeps the height budget,
                 ///< re-planned every period from the measured state and the brake's lag
};

/// Name of an ArrestLaw ("paper", "planner").
constexpr const char* to_string(ArrestLaw l) noexcept {
  return l == ArrestLaw::kPlanner ? "planner" : (l == ArrestLaw::kPaper ? "paper" : "?");
}

/// Configuration of FallArrest (what a person tunes; EM1's speed and acceleration follow from
/// the actuator).
template <typename S = double>
struct FallArrestConfig {
  ArrestLaw method = ArrestLaw::kPaper;  ///< the paper's law or the budget-keeping planner
  BrakeLawConfig<S> law{};               ///< paper law: desired deceleration / max-force mode
  S k = S(5);                            ///< EM2 speed-loop gain, `tau2 = k (v_ref - v0)` [N m s/m]
  S em1_speed_fraction = S(0.95);        ///< EM1 downward speed while braking, of its no-load speed
  S em1_accel_fraction = S(0.5);  ///< share of EM1's peak torque for its own acceleration [-]
  S w2_stop = S(2);               ///< |w2| below which EM2 counts as stopped [rad/s]
  S stop_time = S(0.02);          ///< ... for this long (the brake sticks) [s]
  S v_rest = S(0.005);            ///< |v0| below which the output counts as at rest [m/s]
  S rest_time = S(0.1);           ///< ... for this long, after EM1's ramp reached 0 [s]
  S max_braking_time = S(1.5);    ///< after this long in Braking the brake closes fully [s]
  bool em2_feedforward = true;    ///< add `(r/R2) m (g + a_d) - tau_B,est` to EM2 while braking
  /// Brake check: escalate when the brake's force is missing (a stuck servo, a worn or wet
  /// pad). From the predicted engagement (the servo estimate at 90 % of the law's torque) plus
  /// the servo's transport delay, every window of brake_check_delay in which the patient
  /// falls (at least half the detection speed downward) compares the brake force the
  /// measured deceleration shows (EM2's force and the line's friction counted out; the strap
  /// force where load-cell samples arrived) with brake_check_fraction of the force the servo
  /// estimate promises. On by default: over the fall campaign's sample space a working brake
  /// (down to the declared 30 % weak) never escalates, its worst window showing 1.34 times the
  /// force required (docs/reliability.md, case 17). After an escalation the arrest ends within
  /// brake_proof_timeout: the brake proved to hold, or the fault brake_ineffective.
  bool brake_check = true;
  S brake_check_delay = S(0.1);  ///< length of one window of the check [s]
  /// Share of the brake force the servo estimate promises that a window must show [-].
  S brake_check_fraction = S(0.3);
  /// After an escalation, once at rest: EM2's torque ramps to 0 over this long to prove the
  /// brake [s]; the output moving by brake_proof_distance fails the proof.
  S brake_proof_time = S(0.5);
  S brake_proof_distance = S(0.005);  ///< movement that fails the brake proof [m]
  /// After an escalation the brake proof must pass within this long [s], else it counts as
  /// failed. A failed proof lowers the patient with EM2 (lower_speed, at most lower_time),
  /// then ends the arrest in the fault brake_ineffective (the safe command: brake applied, EM1
  /// at zero speed, EM2 torque 0): the arrest ends within brake_proof_timeout + lower_time.
  S brake_proof_timeout = S(3);
  S lower_speed = S(0.1);  ///< after a failed brake proof EM2 lowers the patient this fast [m/s]
  /// ... until supported (strap force below a quarter of the weight, or the output stalled 5 cm
  /// above its reference), at most this long [s].
  S lower_time = S(10);

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "method", static_cast<int>(method), 0.0, 1.0, false, false,
            "0 = paper, 1 = planner");
    law.validate(v, section);
    v.range(section, "k", k, 0.0, 1e4, true, false);
    v.range(section, "em1_speed_fraction", em1_speed_fraction, 0.0, 1.0);
    v.range(section, "em1_accel_fraction", em1_accel_fraction, 0.0, 1.0, true, false);
    v.positive(section, "w2_stop", w2_stop);
    v.non_negative(section, "stop_time", stop_time);
    v.positive(section, "v_rest", v_rest);
    v.non_negative(section, "rest_time", rest_time);
    v.positive(section, "max_braking_time", max_braking_time);
    v.range(section, "brake_check_delay", brake_check_delay, 0.02, 1.0, false, false,
            "length of one window of the brake check, in [0.02, 1] s");
    v.range(section, "brake_check_fraction", brake_check_fraction, 0.0, 1.0, true, false,
            "share of the promised brake force a window must show, in (0, 1]");
    v.range(section, "brake_proof_time", brake_proof_time, 0.05, 5.0, false, false,
            "EM2's ramp to 0 proving the brake after an escalation, in [0.05, 5] s");
    v.range(section, "brake_proof_distance", brake_proof_distance, 0.0, 0.05, true, false,
            "movement that fails the brake proof, in (0, 0.05] m");
    v.range(section, "brake_proof_timeout", brake_proof_timeout, 0.5, 60.0, false, false,
            "time after an escalation for the brake proof to pass, in [0.5, 60] s");
    v.range(section, "lower_speed", lower_speed, 0.0, 0.5, true, false,
            "lowering speed after a failed brake proof, in (0, 0.5] m/s");
    v.range(section, "lower_time", lower_time, 0.0, 120.0, false, false,
            "longest lowering after a failed brake proof, in [0, 120] s");
  }
  /// Every invalid field.
  Validation validate() const noexcept {
    Validation v;
    validate(v, "fall_arrest");
    return v;
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("method", &FallArrestConfig::method, "-", "the paper's law or the budget-keeping planner");
    v("law", &FallArrestConfig::law, "-", "paper law: desired deceleration / max-force mode");
    v("k", &FallArrestConfig::k, "N m s/m", "EM2 speed-loop gain, `tau2 = k (v_ref - v0)`");
    v("em1_speed_fraction", &FallArrestConfig::em1_speed_fraction, "-",
      "EM1 downward speed while braking, of its no-load speed");
    v("em1_accel_fraction", &FallArrestConfig::em1_accel_fraction, "-",
      "share of EM1's peak torque for its own acceleration");
    v("w2_stop", &FallArrestConfig::w2_stop, "rad/s", "|w2| below which EM2 counts as stopped");
    v("stop_time", &FallArrestConfig::stop_time, "s", "... for this long (the brake sticks)");
    v("v_rest", &FallArrestConfig::v_rest, "m/s", "|v0| below which the output counts as at rest");
    v("rest_time", &FallArrestConfig::rest_time, "s",
      "... for this long, after EM1's ramp reached 0");
    v("max_braking_time", &FallArrestConfig::max_braking_time, "s",
      "after this long in Braking the brake closes fully");
    v("em2_feedforward", &FallArrestConfig::em2_feedforward, "-",
      "add `(r/R2) m (g + a_d) - tau_B,est` to EM2 while braking");
    v("brake_check", &FallArrestConfig::brake_check, "-",
      "escalate (EM2 full torque against the motion, EM1 to rest at its limit, alarm) when the "
      "brake's force is missing");
    v("brake_check_delay", &FallArrestConfig::brake_check_delay, "s",
      "length of one window of the brake check (from the predicted engagement plus the servo "
      "delay)");
    v("brake_check_fraction", &FallArrestConfig::brake_check_fraction, "-",
      "share of the brake force the servo estimate promises that a window must show");
    v("brake_proof_time", &FallArrestConfig::brake_proof_time, "s",
      "after an escalation, at rest: EM2's torque ramps to 0 over this long to prove the brake");
    v("brake_proof_distance", &FallArrestConfig::brake_proof_distance, "m",
      "movement during the brake proof that fails it (EM2 holds again and lowers)");
    v("brake_proof_timeout", &FallArrestConfig::brake_proof_timeout, "s",
      "after an escalation the brake proof must pass within this long, else it counts as "
      "failed");
    v("lower_speed", &FallArrestConfig::lower_speed, "m/s",
      "after a failed brake proof EM2 lowers the patient this fast");
    v("lower_time", &FallArrestConfig::lower_time, "s",
      "... until supported (strap force below a quarter of the weight, or the output stalled), "
      "at most this long; then the fault brake_ineffective");
  }
};

/// Measurements FallArrest needs each period.
template <typename S = double>
struct FallArrestInput {
  S v0 = S(0);             ///< output speed [m/s]
  S w1 = S(0);             ///< EM1 speed [rad/s]
  S w2 = S(0);             ///< EM2 speed [rad/s]
  S x0 = S(0);             ///< output position [m] (planner: height lost since detection)
  S force = S(0);          ///< strap force from the load cell [N] (used when force_new)
  bool force_new = false;  ///< a new load-cell sample arrived this period
  /// The controller's one servo estimate (before this period's command). nullptr (the block
  /// used on its own): FallArrest keeps its own estimate, starting open at start().
  const ServoTracker<S>* servo = nullptr;

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("v0", &FallArrestInput::v0, "m/s", "output speed");
    v("w1", &FallArrestInput::w1, "rad/s", "EM1 speed");
    v("w2", &FallArrestInput::w2, "rad/s", "EM2 speed");
    v("x0", &FallArrestInput::x0, "m", "output position (planner: height lost since detection)");
    v("force", &FallArrestInput::force, "N",
      "strap force from the load cell (used when force_new)");
    v("force_new", &FallArrestInput::force_new, "-", "a new load-cell sample arrived this period");
  }
};

/// Commands and internal signals of FallArrest for one period.
template <typename S = double>
struct FallArrestOutput {
  S em1_velocity = S(0);               ///< EM1 speed set-point [rad/s]
  S em2_torque = S(0);                 ///< EM2 torque, within +-em2.peak_torque [N m]
  S em2_torque_request = S(0);         ///< feedforward + `k (v_ref - v0)` before the limit [N m]
  S em2_feedforward = S(0);            ///< the feedforward part of the request [N m]
  S brake_torque_estimate = S(0);      ///< brake torque at the servo's estimated angle [N m]
  S brake_torque = S(0);               ///< brake torque wanted [N m]
  S brake_angle = S(0);                ///< servo angle for it [rad]
  S v_ref = S(0);                      ///< EM2 loop's speed reference (HandOver: EM1 ramp's) [m/s]
  FallPhase phase = FallPhase::kIdle;  ///< phase after this period
  bool phase_changed = false;          ///< true in the period a new phase was entered
  bool em2_saturated = false;          ///< EM2 torque limited this period
  bool brake_saturated = false;        ///< the law asked for more than the brake can give
  ArrestPlan<S> plan{};                ///< planner law: this period's plan (status kInvalidInput
                                       ///< and zeros with the paper law)
  bool brake_ineffective = false;      ///< escalated: the brake's force was missing
  /// The arrest gave up (latched): after an escalation the brake proof failed (or did not pass
  /// within brake_proof_timeout) and the lowering ended. The commands are the safe command's (brake
  /// applied, EM1 at zero speed, EM2 torque 0); the controller latches the fault brake_ineffective.
  bool brake_fault = false;

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("em1_velocity", &FallArrestOutput::em1_velocity, "rad/s", "EM1 speed set-point");
    v("em2_torque", &FallArrestOutput::em2_torque, "N m", "EM2 torque, within +-em2.peak_torque");
    v("em2_torque_request", &FallArrestOutput::em2_torque_request, "N m",
      "feedforward + `k (v_ref - v0)` before the limit");
    v("em2_feedforward", &FallArrestOutput::em2_feedforward, "N m",
      "the feedforward part of the request");
    v("brake_torque_estimate", &FallArrestOutput::brake_torque_estimate, "N m",
      "brake torque at the servo's estimated angle");
    v("brake_torque", &FallArrestOutput::brake_torque, "N m", "brake torque wanted");
    v("brake_angle", &FallArrestOutput::brake_angle, "rad", "servo angle for it");
    v("v_ref", &FallArrestOutput::v_ref, "m/s",
      "EM2 loop's speed reference (HandOver: EM1 ramp's)");
    v("phase", &FallArrestOutput::phase, "-", "phase after this period");
    v("phase_changed", &FallArrestOutput::phase_changed, "-",
      "true in the period a new phase was entered");
    v("em2_saturated", &FallArrestOutput::em2_saturated, "-", "EM2 torque limited this period");
    v("brake_saturated", &FallArrestOutput::brake_saturated, "-",
      "the law asked for more than the brake can give");
    v("plan", &FallArrestOutput::plan, "-",
      "planner law: this period's plan (status kInvalidInput and zeros with the paper law)");
    v("brake_ineffective", &FallArrestOutput::brake_ineffective, "-",
      "escalated: the brake's force was missing");
    v("brake_fault", &FallArrestOutput::brake_fault, "-",
      "the arrest gave up after an escalation (proof failed, lowering over): safe command");
  }
};

/// The arrest sequence (paper §IV.C), one block: Braking (brake at the law's torque, EM2 speed
/// loop along `v_ref`, EM1 downward), HandOver (brake fully closed once EM2 stopped; EM1 ramps
/// the output to rest), Stopped. With ArrestLaw::kPlanner the brake torque, the deceleration
/// and EM2's feedforward come from ArrestPlanner, re-planned every period from the measured
/// speed, the height lost since the fall's onset and the servo estimate.
/// @see paper eqs. (brake), (fallEM2)
template <typename S = double>
class FallArrest {
 public:
  /// The block for actuator `p` with brake calibration `cal`; `planner` is the planner law's
  /// configuration (derived by LiftModel; unused with the paper law); `em2_friction` the EM2
  /// line's friction model (the brake check counts its torque out of the braking seen).
  FallArrest(const FallArrestConfig<S>& cfg, const ActuatorParams<S>& p,
             const BrakeCalibration<S>& cal,
             const ArrestPlannerConfig<S>& planner = ArrestPlannerConfig<S>{},
             const TanhFriction<S>& em2_friction = TanhFriction<S>{}) noexcept
      : cfg_(cfg),
        friction_(em2_friction),
        law_(cfg.law, p),
        kin_(p),
        cal_(cal),
        planner_(planner),
        tau2_max_(p.em2.peak_torque),
        em1_speed_(cfg.em1_speed_fraction * p.em1.no_load_speed()),
        em1_max_accel_(cfg.em1_accel_fraction * p.em1.usable_peak_torque() / p.em1.inertia),
        em1_limit_accel_(p.em1.usable_peak_torque() / p.em1.inertia),
        line_mass_(p.em2.inertia * (p.R2 / p.r) * (p.R2 / p.r)),
        i2_(p.em2.inertia),
        g_(p.g),
        own_servo_(cal.angle_open, cal.servo.max_speed) {}
  /// Back to Idle.
  void reset() noexcept {
    phase_ = FallPhase::kIdle;
    t_ = S(0);
    phase_time_ = S(0);
    v_det_ = S(0);
    mass_ = S(0);
    w1_ref_ = S(0);
    v_ref_ = S(0);
    a_plan_ = S(0);
    x_det_ = S(0);
    lost_det_ = S(0);
    check_ = BrakeCheck{};
    check_ramp_ = false;
    w1_esc_ = S(0);
    proof_ = Proof::kNone;
    proof_t_ = S(0);
    proof_x_ = S(0);
    esc_t_ = S(0);
    failed_ = false;
    supported_ = false;
    support_t_ = S(0);
    lower_x_ = S(0);
    x_last_ = S(0);
  }
  /// Starts an arrest: speed at detection `v_detect` (< 0) [m/s], patient mass `mass` [kg]
  /// (<= 0 or NaN: unknown, the brake closes fully), the output position at detection `x_det`
  /// [m] and the height already lost between the fall's onset and the detection `lost` [m].
  void start(S v_detect, S mass, S x_det = S(0), S lost = S(0)) noexcept {
    reset();
    v_det_ = (is_finite(v_detect) && v_detect < S(0)) ? v_detect : S(-0.9);
    mass_ = mass;
    x_det_ = is_finite(x_det) ? x_det : S(0);
    lost_det_ = (is_finite(lost) && lost > S(0)) ? lost : S(0);
    v_ref_ = v_det_;
    planner_.reset(S(0));
    own_servo_.reset(cal_.angle_open);
    phase_ = FallPhase::kBraking;
  }
  /// One period. @rt_safe
  FallArrestOutput<S> step(const FallArrestInput<S>& in, S dt) noexcept {
    FallArrestOutput<S> o;
    step_into(in, dt, o);
    return o;
  }
  /// One period, written into `o` (no output built and copied per period; step(in, dt) is
  /// this into a fresh output). Every member is written except the plan under the paper law,
  /// which the law never writes: `o` must then hold a default plan (a fresh output, or any
  /// earlier output of this law). @rt_safe
  void step_into(const FallArrestInput<S>& in, S dt, FallArrestOutput<S>& o) noexcept {
    clear_output(o);
    if (is_finite(in.x0)) x_last_ = in.x0;
    const S h = (is_finite(dt) && dt > S(0)) ? dt : S(0);
    const FallPhase before = phase_;
    switch (phase_) {
      case FallPhase::kIdle:
        o.em1_velocity = S(0);
        o.brake_torque = cal_.max_torque();
        o.brake_angle = cal_.angle_max;
        break;
      case FallPhase::kBraking: {
        t_ += h;
        const bool timeout = t_ >= cfg_.max_braking_time;
        const bool planned = cfg_.method == ArrestLaw::kPlanner;
        S wanted = S(0);  // brake-law torque before limiting [N m]
        bool invalid = false;
        if (planned) {
          ArrestPlannerInput<S> pin;
          pin.v0 = in.v0;
          pin.height_lost = lost_det_ + (x_det_ - in.x0);
          pin.mass = mass_;
          pin.brake_torque =
              cal_.torque_at(in.servo != nullptr ? in.servo->angle() : own_servo_.angle());
          pin.time_since_detection = t_;
          o.plan = planner_.step(pin, h);
          invalid = o.plan.status == ArrestStatus::kInvalidInput;
          o.brake_torque = invalid ? cal_.max_torque() : o.plan.brake_torque;
          wanted = o.plan.force_target * kin_.r / kin_.R2;
          o.brake_saturated = o.plan.status == ArrestStatus::kCannotKeepBudget;
          a_plan_ = o.plan.a_d > S(0) ? o.plan.a_d : a_plan_;
        } else {
          const BrakeLawOutput<S> b = law_.torque(mass_);
          o.brake_saturated = b.saturated;
          o.brake_torque = b.torque;
          wanted = b.torque_wanted;
          invalid = b.invalid;
        }
        if (timeout) {
          o.brake_torque = cal_.max_torque();
          o.brake_angle = cal_.angle_max;
        } else {
          const BrakeAngle<S> a = cal_.angle_for(o.brake_torque);
          o.brake_angle = a.angle;
          o.brake_saturated = o.brake_saturated || a.saturated;
        }
        S vr = S(0);
        if (planned) {
          // The reference follows the planned deceleration from the detection speed.
          v_ref_ += (a_plan_ > S(0) ? a_plan_ : S(0)) * h;
          vr = v_ref_;
        } else {
          vr = cfg_.law.max_force ? S(0) : v_det_ + cfg_.law.a_d * t_;
        }
        o.v_ref = vr < S(0) ? vr : S(0);
        o.em1_velocity = -em1_speed_;
        o.brake_torque_estimate = cal_.torque_at(predict(in, o.brake_angle, h));
        if (cfg_.em2_feedforward && (planned || !cfg_.law.max_force) && !invalid) {
          // Planner: EM2 fills the gap to what the brake surely gives (its declared tolerance,
          // as the plan assumes); the speed loop takes out the surplus of a stronger brake.
          const S sure = planned ? planner_.config().brake_factor() : S(1);
          const S ff = wanted - sure * o.brake_torque_estimate;
          o.em2_feedforward = ff > S(0) ? ff : S(0);
        }
        if (!check_.escalated) em2_loop(in.v0, o);
        check_brake(in, o, h);
        if (check_.escalated) escalate(in, o, h);
        const bool still = is_finite(in.w2) && std::abs(in.w2) < cfg_.w2_stop;
        phase_time_ = still ? phase_time_ + h : S(0);
        if ((still && phase_time_ >= cfg_.stop_time) || timeout) {
          phase_ = FallPhase::kHandOver;
          phase_time_ = S(0);
          w1_ref_ = is_finite(in.w1) ? in.w1 : -em1_speed_;
          if (check_.escalated && check_ramp_) w1_ref_ = w1_esc_;
        }
        break;
      }
      case FallPhase::kHandOver: {
        t_ += h;
        S rate = em1_max_accel_;                        // max-force mode: as fast as EM1 can
        if (check_.escalated) rate = em1_limit_accel_;  // no brake: EM1 to rest at its limit
        const S a_d = cfg_.method == ArrestLaw::kPlanner ? a_plan_ : cfg_.law.a_d;
        if (!check_.escalated && (cfg_.method == ArrestLaw::kPlanner || !cfg_.law.max_force)) {
          const S w_rate = kin_.R1 * a_d / kin_.r;
          if (w_rate > S(0) && w_rate < rate) rate = w_rate;
        }
        const S dw = rate * h;
        w1_ref_ = w1_ref_ < -dw ? w1_ref_ + dw : (w1_ref_ > dw ? w1_ref_ - dw : S(0));
        o.em1_velocity = w1_ref_;
        o.v_ref = kin_.em1_contribution(w1_ref_);
        o.brake_torque = cal_.max_torque();
        o.brake_angle = cal_.angle_max;
        o.brake_torque_estimate = cal_.torque_at(predict(in, o.brake_angle, h));
        if (check_.escalated) {
          // EM2 keeps the patient; the arrest hands over to an HF mode (whose safe command
          // relies on the brake) only once the brake proved to hold.
          const S target = proof_ == Proof::kFailed ? lower_target(in.x0) : S(0);
          escalate(in, o, h, target);
          o.v_ref = target;
          prove_brake(in, o, h);
        } else {
          em2_loop(in.v0, o);
        }
        const bool rest = w1_ref_ == S(0) && is_finite(in.v0) && std::abs(in.v0) < cfg_.v_rest &&
                          (!check_.escalated || proof_ == Proof::kPassed);
        phase_time_ = rest ? phase_time_ + h : S(0);
        if (rest && phase_time_ >= cfg_.rest_time) {
          phase_ = FallPhase::kStopped;
          phase_time_ = S(0);
        }
        break;
      }
      case FallPhase::kStopped:
        t_ += h;
        o.em1_velocity = S(0);
        o.brake_torque = cal_.max_torque();
        o.brake_angle = cal_.angle_max;
        break;
    }
    if (check_.escalated && phase_ != FallPhase::kStopped) give_up(o, h);
    o.phase = phase_;
    o.phase_changed = phase_ != before;
    o.brake_ineffective = check_.escalated;
  }
  /// Current phase.
  FallPhase phase() const noexcept { return phase_; }
  /// Time since start() [s].
  S elapsed() const noexcept { return t_; }
  /// Speed at detection [m/s].
  S detected_speed() const noexcept { return v_det_; }
  /// EM1's downward speed while braking [rad/s] (derived from the actuator).
  S em1_speed() const noexcept { return em1_speed_; }
  /// EM1's acceleration limit in HandOver [rad/s^2] (derived from the actuator).
  S em1_max_accel() const noexcept { return em1_max_accel_; }
  /// The configuration.
  const FallArrestConfig<S>& config() const noexcept { return cfg_; }
  /// True once the brake check escalated in this arrest (kept until start()/reset()).
  bool brake_ineffective() const noexcept { return check_.escalated; }
  /// The brake check's figures: the brake force the measured deceleration showed [N]
  /// (`value`) and the force required [N] (`limit`) at the check; both 0 until the check ran.
  S brake_check_value() const noexcept { return check_.seen; }
  /// @copydoc brake_check_value()
  S brake_check_limit() const noexcept { return check_.required; }
  /// The brake proof after an escalation: 0 not run, 1 running, 2 failed (EM2 lowers the
  /// patient, then brake_fault()), 3 passed (the brake holds; the arrest goes on to Stopped).
  int brake_proof() const noexcept { return static_cast<int>(proof_); }
  /// True once the arrest gave up after an escalation (FallArrestOutput::brake_fault).
  bool brake_fault() const noexcept { return failed_; }

 private:
  // step_into(): every member of `o` to its default, the plan only where this period does not
  // write it (the planner writes it in Braking; the paper law never does).
  void clear_output(FallArrestOutput<S>& o) const noexcept {
    o.em1_velocity = S(0);
    o.em2_torque = S(0);
    o.em2_torque_request = S(0);
    o.em2_feedforward = S(0);
    o.brake_torque_estimate = S(0);
    o.brake_torque = S(0);
    o.brake_angle = S(0);
    o.v_ref = S(0);
    o.phase = FallPhase::kIdle;
    o.phase_changed = false;
    o.em2_saturated = false;
    o.brake_saturated = false;
    if (cfg_.method == ArrestLaw::kPlanner && phase_ != FallPhase::kBraking) o.plan = {};
    o.brake_ineffective = false;
    o.brake_fault = false;
    // The members written above must be all of them (a member added must be cleared here).
    struct Members {
      S a, b, c, d, e, f, g, h;
      FallPhase phase;
      bool changed, em2, brake;
      ArrestPlan<S> plan;
      bool ineffective;
      bool fault;
    };
    static_assert(
        sizeof(FallArrestOutput<S>) == sizeof(Members) &&
            offsetof(FallArrestOutput<S>, v_ref) == offsetof(Members, h) &&
            offsetof(FallArrestOutput<S>, plan) == offsetof(Members, plan) &&
            offsetof(FallArrestOutput<S>, brake_ineffective) == offsetof(Members, ineffective) &&
            offsetof(FallArrestOutput<S>, brake_fault) == offsetof(Members, fault),
        "FallArrestOutput's members changed: update FallArrest::clear_output()");
  }

  // The brake check's state (one arrest).
  struct BrakeCheck {
    bool engaged = false;    // the estimate reached the law's torque
    bool started = false;    // a window runs
    bool escalated = false;  // it found the brake force missing
    S t_engaged = S(0);      // time since detection when the window may start [s]
    S t_start = S(0);        // time since detection when it started [s]
    S v_start = S(0);        // the speed then [m/s]
    S em2_sum = S(0);        // EM2's torque command integrated over the window [N m s]
    S brake_sum = S(0);      // the brake estimate integrated over the window [N m s]
    S w2_sum = S(0);         // EM2's speed integrated over the window [rad]
    S force_sum = S(0);      // load-cell samples in the window, summed [N]
    int force_n = 0;         // ... and counted
    S seen = S(0);           // brake force the deceleration showed [N]
    S required = S(0);       // brake force required [N]
  };

  // The brake check, over one window of brake_check_delay that starts at the predicted
  // engagement (the servo estimate at 90 % of the law's torque) plus the servo's transport
  // delay (the estimate does not model it). The brake force seen is the larger of two
  // estimates: from the output's deceleration, `(m + M2) dv0/dt + m g - F2` (the patient's
  // weight and the EM2 line's inertia less EM2's own force `F2 = R2 tau2 / r`; it counts the
  // strap's stretch and a floor contact as braking), and, with load-cell samples in the
  // window, from the EM2 line alone, `F + M2 dv0/dt - F2` (F the strap force); F2 also counts
  // the line's modelled friction (`friction_`, which brakes as the brake does). It is compared
  // with the force the servo estimate promises, `R2 tau_B,est / r`, both averaged over the
  // window: below brake_check_fraction of it escalates. A brake at its declared weakest (the
  // planner's brake_factor(), 0.7) shows about 0.7 of it, a brake that stays open about 0. No
  // check with an unknown mass.
  void check_brake(const FallArrestInput<S>& in, const FallArrestOutput<S>& o, S h) noexcept {
    BrakeCheck& c = check_;
    if (!cfg_.brake_check || c.escalated || !(mass_ > S(0))) return;
    if (!c.engaged) {
      if (o.brake_torque > S(0) && o.brake_torque_estimate >= S(0.9) * o.brake_torque) {
        c.engaged = true;
        c.t_engaged = t_ + cal_.servo.delay;
      }
      return;
    }
    if (t_ < c.t_engaged) return;
    // A window runs while the patient falls: from a sample at least half the detection speed
    // downward (a stumble that the legs stop for a while restarts it when the fall resumes).
    const S falling = S(0.5) * v_det_;
    if (!c.started) {
      if (!(is_finite(in.v0) && in.v0 <= falling)) return;
      start_window(in.v0);
    }
    // This period's commands act until the next sample: the window's speed change is the
    // work of the commands from its first period to the one before its last.
    const S span = t_ - c.t_start;
    if (span >= cfg_.brake_check_delay) {
      // Evaluated when the patient still falls at its end (else something decelerated it).
      if (!(is_finite(in.v0) && in.v0 > falling)) evaluate(in.v0, span);
      if (c.escalated) return;
      c.started = false;
      if (!(is_finite(in.v0) && in.v0 <= falling)) return;
      start_window(in.v0);
    }
    c.em2_sum += o.em2_torque * h;
    c.brake_sum += o.brake_torque_estimate * h;
    c.w2_sum += (is_finite(in.w2) ? in.w2 : S(0)) * h;
    if (t_ > c.t_start && in.force_new && is_finite(in.force)) {
      c.force_sum += in.force;
      ++c.force_n;
    }
  }
  void start_window(S v0) noexcept {
    BrakeCheck& c = check_;
    c.started = true;
    c.t_start = t_;
    c.v_start = v0;
    c.em2_sum = c.brake_sum = c.w2_sum = c.force_sum = S(0);
    c.force_n = 0;
  }
  // One window's verdict; keeps the figures of the window with the lowest seen/required.
  void evaluate(S v0, S span) noexcept {
    BrakeCheck& c = check_;
    const S f_line = kin_.R2 / kin_.r;
    const S expected = f_line * c.brake_sum / span;
    if (!(expected > S(0))) return;
    const S required = cfg_.brake_check_fraction * expected;
    const S accel = is_finite(v0) ? (v0 - c.v_start) / span : -g_;  // no speed: falling
    // EM2's force and the line's friction (which brakes a downward motion as the brake does),
    // under the strap force the load cell saw or else the patient's weight.
    const S load = c.force_n > 0 ? c.force_sum / static_cast<S>(c.force_n) : mass_ * g_;
    const S f2 = f_line * (c.em2_sum / span - friction_.torque(c.w2_sum / span, load));
    S seen = (mass_ + line_mass_) * accel + mass_ * g_ - f2;
    if (c.force_n > 0) {
      const S line = load + line_mass_ * accel - f2;
      if (line > seen) seen = line;
    }
    // (c.required is 0 until the first window: every evaluated window requires a force > 0.)
    if (c.required == S(0) || seen * c.required < c.seen * required) {
      c.seen = seen;
      c.required = required;
    }
    c.escalated = !(seen >= required);
  }

  // After an escalation the arrest ends within brake_proof_timeout + lower_time: a proof not
  // passed by brake_proof_timeout counts as failed (the lowering starts, in HandOver), and the
  // lowering ends once the patient is supported or after lower_time. Then the fault, latched:
  // the safe command from then on (brake applied, EM1 at zero speed, EM2 torque 0).
  void give_up(FallArrestOutput<S>& o, S h) noexcept {
    esc_t_ += h;
    if (proof_ != Proof::kFailed && proof_ != Proof::kPassed &&
        esc_t_ >= cfg_.brake_proof_timeout) {
      if (phase_ == FallPhase::kBraking) {
        // Still braking (EM2 never stopped): the hand-over, where the lowering runs.
        phase_ = FallPhase::kHandOver;
        phase_time_ = S(0);
        w1_ref_ = check_ramp_ ? w1_esc_ : S(0);
      }
      fail_proof();
    }
    const bool lowered =
        proof_ == Proof::kFailed && (support_t_ >= cfg_.rest_time || proof_t_ >= cfg_.lower_time);
    failed_ = failed_ || lowered;
    if (!failed_) return;
    o.brake_fault = true;
    o.em1_velocity = S(0);
    o.em2_torque = S(0);
    o.em2_torque_request = S(0);
    o.em2_feedforward = S(0);
    o.em2_saturated = false;
    o.v_ref = S(0);
    o.brake_torque = cal_.max_torque();
    o.brake_angle = cal_.angle_max;
  }
  // Escalation: EM2 at full torque against the downward motion (a hold with the known weight
  // and a stiff speed loop near rest), EM1 to rest as fast as its peak torque allows.
  // (HandOver ramps EM1 itself, at the same limit.)
  void escalate(const FallArrestInput<S>& in, FallArrestOutput<S>& o, S h,
                S v_target = S(0)) noexcept {
    if (phase_ == FallPhase::kBraking) o.em1_velocity = escalated_w1(in.w1, em1_limit_accel_ * h);
    const S hold = mass_ > S(0) ? mass_ * g_ * kin_.r / kin_.R2 : S(0);
    // Full torque at 5 cm/s downward beyond the hold, but no stiffer than the EM2 line alone
    // (the strap slack, the patient on the floor) keeps stable at this period: `k r h / (R2
    // I2) <= 0.5` (one period of delay); stiffer, EM2 chatters between its limits.
    S k_stop = tau2_max_ / S(0.05);
    const S k_line = h > S(0) ? S(0.5) * kin_.R2 * i2_ / (kin_.r * h) : k_stop;
    if (k_line < k_stop) k_stop = k_line;
    const S req = hold - k_stop * (in.v0 - v_target);
    o.em2_feedforward = hold;
    o.em2_torque_request = req;
    if (!is_finite(req)) {
      o.em2_torque = tau2_max_;  // no speed: the full torque upward, against a fall
      o.em2_saturated = true;
      return;
    }
    o.em2_torque = clamp(req, -tau2_max_, tau2_max_);
    o.em2_saturated = o.em2_torque != req;
  }
  // The brake proof (HandOver, escalated): at rest (EM1's ramp at 0, |v0| < v_rest) for
  // rest_time, EM2's torque ramps to 0 over brake_proof_time; the end of the ramp passes it
  // (EM2 at 0, the brake holds). Moving brake_proof_distance from where it started fails it
  // for good: EM2 holds again at once and lowers the patient at lower_speed (the caller's
  // target) until the patient is supported (lowering()); give_up() then ends the arrest in the
  // fault.
  void prove_brake(const FallArrestInput<S>& in, FallArrestOutput<S>& o, S h) noexcept {
    switch (proof_) {
      case Proof::kNone: {
        const bool rest = w1_ref_ == S(0) && is_finite(in.v0) && std::abs(in.v0) < cfg_.v_rest;
        proof_t_ = rest ? proof_t_ + h : S(0);
        if (rest && proof_t_ >= cfg_.rest_time && is_finite(in.x0)) {
          proof_ = Proof::kRunning;
          proof_t_ = S(0);
          proof_x_ = in.x0;
        }
        break;
      }
      case Proof::kRunning: {
        proof_t_ += h;
        if (!(std::abs(in.x0 - proof_x_) <= cfg_.brake_proof_distance)) {
          fail_proof();
          break;
        }
        const S k = S(1) - proof_t_ / cfg_.brake_proof_time;
        if (k <= S(0)) {
          proof_ = Proof::kPassed;
          o.em2_torque = S(0);
        } else {
          o.em2_torque *= k;
        }
        break;
      }
      case Proof::kPassed:
        o.em2_torque = S(0);
        break;
      case Proof::kFailed:
        lowering(in, h);
        break;
    }
  }
  void fail_proof() noexcept {
    proof_ = Proof::kFailed;
    proof_t_ = S(0);
    lower_x_ = x_last_;
  }
  // Lowering: the speed that follows a position reference descending at lower_speed from where
  // the proof failed (the line's dry friction would hold a speed loop alone), within
  // [-5 lower_speed, 0].
  S lower_target(S x0) noexcept {
    if (!is_finite(x0)) return -cfg_.lower_speed;
    const S v = -cfg_.lower_speed + (lower_x_ - x0) / S(0.2);
    const S lo = S(-5) * cfg_.lower_speed;
    return v < lo ? lo : (v > S(0) ? S(0) : v);
  }
  // Lowering after a failed proof: the patient counts as supported once, for rest_time, the
  // strap force stays below a quarter of the weight, or the output stalls 5 cm above its
  // reference (something below carries the patient and the line's friction holds the rest).
  void lowering(const FallArrestInput<S>& in, S h) noexcept {
    proof_t_ += h;
    lower_x_ -= cfg_.lower_speed * h;
    if (in.force_new && is_finite(in.force)) supported_ = in.force < S(0.25) * mass_ * g_;
    const bool stalled = is_finite(in.x0) && in.x0 - lower_x_ > S(0.05) && is_finite(in.v0) &&
                         std::abs(in.v0) < cfg_.v_rest;
    support_t_ = (supported_ || stalled) ? support_t_ + h : S(0);
  }
  // In Braking EM1's reference is its downward speed: on escalation it starts from the
  // measured speed (or that reference) and ramps to rest.
  S escalated_w1(S w1, S dw) noexcept {
    if (!check_ramp_) {
      check_ramp_ = true;
      w1_esc_ = is_finite(w1) ? w1 : -em1_speed_;
    }
    w1_esc_ = w1_esc_ < -dw ? w1_esc_ + dw : (w1_esc_ > dw ? w1_esc_ - dw : S(0));
    return w1_esc_;
  }

  // The servo estimate after this period's command: the controller's tracker moved towards
  // `angle` over `h` (without changing it: the controller steps it once, after the output), or
  // the block's own estimate when it runs on its own.
  S predict(const FallArrestInput<S>& in, S angle, S h) noexcept {
    if (in.servo == nullptr) return own_servo_.step(angle, h);
    ServoTracker<S> t = *in.servo;
    return t.step(angle, h);
  }
  void em2_loop(S v0, FallArrestOutput<S>& o) const noexcept {
    // A non-finite speed gives a NaN request; clamp() maps NaN to the lower limit, which would
    // push downward: use 0 instead (the brake does the arresting).
    const S req = o.em2_feedforward + cfg_.k * (o.v_ref - v0);
    o.em2_torque_request = req;
    if (!is_finite(req)) {
      o.em2_torque = S(0);
      o.em2_saturated = true;
      return;
    }
    o.em2_torque = clamp(req, -tau2_max_, tau2_max_);
    o.em2_saturated = o.em2_torque != req;
  }

  FallArrestConfig<S> cfg_;
  TanhFriction<S> friction_;  // the EM2 line's friction (brake check)
  BrakeLaw<S> law_;
  Kinematics<S> kin_;
  BrakeCalibration<S> cal_;
  ArrestPlanner<S> planner_;
  S tau2_max_;
  S em1_speed_;
  S em1_max_accel_;
  S em1_limit_accel_;  // EM1's peak torque over its inertia [rad/s^2]
  S line_mass_;        // EM2 line's inertia reflected to the strap, `I2 (R2/r)^2` [kg]
  S i2_;               // EM2 line's inertia [kg m^2]
  S g_;
  BrakeCheck check_{};
  bool check_ramp_ = false;  // escalation: EM1's ramp started
  enum class Proof : std::uint8_t { kNone = 0, kRunning = 1, kFailed = 2, kPassed = 3 };
  Proof proof_ = Proof::kNone;  // the brake proof after an escalation
  S proof_t_ = S(0);            // its timer [s]
  S proof_x_ = S(0);            // the output position where it started [m]
  S w1_esc_ = S(0);             // escalation: EM1's ramp [rad/s]
  S esc_t_ = S(0);              // time since the escalation [s]
  bool supported_ = false;      // lowering: the last load-cell sample shows the patient supported
  S support_t_ = S(0);          // ... for this long [s]
  S lower_x_ = S(0);            // lowering: the position reference [m]
  S x_last_ = S(0);             // the last finite output position [m]
  bool failed_ = false;         // the arrest gave up (brake_fault)
  FallPhase phase_ = FallPhase::kIdle;
  S t_ = S(0);
  S phase_time_ = S(0);
  S v_det_ = S(0);
  S mass_ = S(0);
  S w1_ref_ = S(0);
  S v_ref_ = S(0);
  S a_plan_ = S(0);
  S x_det_ = S(0);
  S lost_det_ = S(0);
  ServoTracker<S> own_servo_;
};

}  // namespace dualmotor
