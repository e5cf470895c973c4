// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Safety monitor (SPEC §9): checks every period's measurements, latches the first fault cause
/// until an operator reset that is accepted only once the cause is gone, and defines the safe
/// command (brake closed, EM1 holding at zero speed, EM2 torque zero; never "all off").

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>

#include "dualmotor/actuator.hpp"
#include "dualmotor/control/brake.hpp"
#include "dualmotor/core/capabilities.hpp"
#include "dualmotor/core/params.hpp"
#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/validation.hpp"

namespace dualmotor {

/// Why the safety monitor faulted.
enum class FaultCause : std::uint8_t {
  kNone = 0,              ///< no fault
  kNonFinite = 1,         ///< a measurement (field) is NaN or infinite
  kEm1Overspeed = 2,      ///< |w1| beyond speed_factor x EM1's no-load speed
  kEm2Overspeed = 3,      ///< |w2| beyond speed_factor x EM2's no-load speed
  kForceLow = 4,          ///< load cell below -force_margin (sensor or wiring fault)
  kForceHigh = 5,         ///< load cell above force_max
  kDtOutOfRange = 6,      ///< control period outside [dt_min, dt_max]
  kEncoderStale = 7,      ///< encoder_stamp has not advanced for encoder_stale_periods periods
  kLoadCellStale = 8,     ///< load-cell sample older than load_cell_max_age
  kClock = 9,             ///< time went backwards, or a sample stamp lies in the future
  kDeviceFault = 10,      ///< Measurements::faults != 0 (driver, comm, power, ... bits in `faults`)
  kInternal = 11,         ///< the controller produced a non-finite command (replaced by safe state)
  kInvalidConfig = 12,    ///< the configuration did not validate: unconfigured (value = issues)
  kEncoderMismatch = 13,  ///< an encoder's position and its driver's speed disagree (value =
                          ///< |difference| [rad/s], limit = tolerance) for mismatch_periods
  kEm1Tracking = 14,      ///< EM1 does not follow its velocity command (driver silently off,
                          ///< lost torque): |w1 - command| [rad/s] beyond the tolerance
  kStrapSlack = 15,       ///< Assistance: the strap went slack (value = force [N], limit N)
  kBrakeIneffective = 16,  ///< FallArrest: after an escalation the brake did not prove to hold
                           ///< (value = brake force seen [N], limit = force required [N])
};

/// Name of a fault cause.
constexpr const char* to_string(FaultCause c) noexcept {
  switch (c) {
    case FaultCause::kNone:
      return "none";
    case FaultCause::kNonFinite:
      return "non_finite";
    case FaultCause::kEm1Overspeed:
      return "em1_overspeed";
    case FaultCause::kEm2Overspeed:
      return "em2_overspeed";
    case FaultCause::kForceLow:
      return "force_low";
    case FaultCause::kForceHigh:
      return "force_high";
    case FaultCause::kDtOutOfRange:
      return "dt_out_of_range";
    case FaultCause::kEncoderStale:
      return "encoder_stale";
    case FaultCause::kLoadCellStale:
      return "load_cell_stale";
    case FaultCause::kClock:
      return "clock";
    case FaultCause::kDeviceFault:
      return "device_fault";
    case FaultCause::kInternal:
      return "internal";
    case FaultCause::kInvalidConfig:
      return "invalid_config";
    case FaultCause::kEncoderMismatch:
      return "encoder_mismatch";
    case FaultCause::kEm1Tracking:
      return "em1_tracking";
    case FaultCause::kStrapSlack:
      return "strap_slack";
    case FaultCause::kBrakeIneffective:
      return "brake_ineffective";
  }
  return "?";
}

/// Which measurement a fault refers to.
enum class MeasurementField : std::uint8_t {
  kNone = 0,          ///< not a single field
  kTime = 1,          ///< Measurements::time
  kTheta1 = 2,        ///< Measurements::theta1
  kTheta2 = 3,        ///< Measurements::theta2
  kW1 = 4,            ///< Measurements::w1
  kW2 = 5,            ///< Measurements::w2
  kEncoderStamp = 6,  ///< Measurements::encoder_stamp
  kForce = 7,         ///< Measurements::force
  kForceStamp = 8,    ///< Measurements::force_stamp
  kDt = 9,            ///< the step's dt argument
};

/// Name of a measurement field.
constexpr const char* to_string(MeasurementField f) noexcept {
  switch (f) {
    case MeasurementField::kNone:
      return "-";
    case MeasurementField::kTime:
      return "time";
    case MeasurementField::kTheta1:
      return "theta1";
    case MeasurementField::kTheta2:
      return "theta2";
    case MeasurementField::kW1:
      return "w1";
    case MeasurementField::kW2:
      return "w2";
    case MeasurementField::kEncoderStamp:
      return "encoder_stamp";
    case MeasurementField::kForce:
      return "force";
    case MeasurementField::kForceStamp:
      return "force_stamp";
    case MeasurementField::kDt:
      return "dt";
  }
  return "?";
}

/// A fault: its cause, the field, the value and the limit it violated.
struct SafetyFault {
  FaultCause cause = FaultCause::kNone;              ///< why
  MeasurementField field = MeasurementField::kNone;  ///< which measurement
  float value = 0.0f;  ///< offending value (speed [rad/s], force [N], age or clock step [s], ...)
  float limit = 0.0f;  ///< the limit (or, for kEncoderStale, the period count)
  std::uint32_t faults = 0;  ///< FaultFlag bits (kDeviceFault)

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("cause", &SafetyFault::cause, "-", "why");
    v("field", &SafetyFault::field, "-", "which measurement");
    v("value", &SafetyFault::value, "s",
      "offending value (speed [rad/s], force [N], age or clock step, ...)");
    v("limit", &SafetyFault::limit, "-", "the limit (or, for kEncoderStale, the period count)");
    v("faults", &SafetyFault::faults, "-", "FaultFlag bits (kDeviceFault)");
  }

  /// True when there is a fault.
  constexpr bool active() const noexcept { return cause != FaultCause::kNone; }

  /// Writes a one-line message into `buf` (no heap; host side: uses snprintf); returns the
  /// length needed.
  int format(char* buf, std::size_t size) const noexcept {
    const double fv = static_cast<double>(this->value);
    const double fl = static_cast<double>(this->limit);
    switch (cause) {
      case FaultCause::kNone:
        return std::snprintf(buf, size, "no fault");
      case FaultCause::kNonFinite:
        return std::snprintf(buf, size, "measurement %s is not finite (%g)", to_string(field), fv);
      case FaultCause::kEm1Overspeed:
        return std::snprintf(buf, size, "EM1 speed %.1f rad/s beyond the %.1f rad/s limit", fv, fl);
      case FaultCause::kEm2Overspeed:
        return std::snprintf(buf, size, "EM2 speed %.1f rad/s beyond the %.1f rad/s limit", fv, fl);
      case FaultCause::kForceLow:
        return std::snprintf(buf, size, "load cell %.1f N below the %.1f N minimum", fv, fl);
      case FaultCause::kForceHigh:
        return std::snprintf(buf, size, "load cell %.1f N above the %.1f N maximum", fv, fl);
      case FaultCause::kDtOutOfRange:
        return std::snprintf(buf, size,
                             "control period %.6g s outside the allowed range (limit "
                             "%.6g s)",
                             fv, fl);
      case FaultCause::kEncoderStale:
        return std::snprintf(buf, size, "encoder sample %.6g s old: not advanced for %.0f periods",
                             fv, fl);
      case FaultCause::kLoadCellStale:
        return std::snprintf(buf, size, "load-cell sample %.3f s old, older than %.3f s", fv, fl);
      case FaultCause::kClock:
        return std::snprintf(buf, size, "clock inconsistent: %s off by %.6g s (limit %.6g s)",
                             to_string(field), fv, fl);
      case FaultCause::kDeviceFault:
        return std::snprintf(buf, size, "device fault bits 0x%02x reported",
                             static_cast<unsigned>(faults));
      case FaultCause::kInternal:
        return std::snprintf(buf, size, "controller produced a non-finite command");
      case FaultCause::kInvalidConfig:
        return std::snprintf(
            buf, size, "configuration invalid (%.0f issues): unconfigured, safe command only", fv);
      case FaultCause::kEncoderMismatch:
        return std::snprintf(buf, size,
                             "encoder %s: position and speed disagree by %.1f rad/s (limit "
                             "%.1f rad/s)",
                             to_string(field), fv, fl);
      case FaultCause::kEm1Tracking:
        return std::snprintf(buf, size,
                             "EM1 does not follow its command: off by %.1f rad/s (limit %.1f "
                             "rad/s)",
                             fv, fl);
      case FaultCause::kStrapSlack:
        return std::snprintf(buf, size, "strap slack in Assistance: %.1f N below %.1f N", fv, fl);
      case FaultCause::kBrakeIneffective:
        return std::snprintf(buf, size,
                             "brake ineffective in a fall: %.0f N of braking seen where %.0f N "
                             "was required; the brake did not prove to hold",
                             fv, fl);
    }
    return std::snprintf(buf, size, "unknown fault");
  }
};

/// Configuration of SafetyMonitor.
template <typename S = double>
struct SafetyConfig {
  S speed_factor = S(1.5);          ///< |w| allowed = factor x the motor's no-load speed [-]
  S force_margin = S(50);           ///< load cell may read down to -force_margin [N]
  S force_max_factor = S(1.25);     ///< load cell above this x the HF peak force is a fault [-]
  S dt_min = S(1e-4);               ///< shortest control period accepted [s]
  S dt_max = S(0.02);               ///< longest control period accepted [s]
  int encoder_stale_periods = 5;    ///< encoder_stamp may repeat this many periods [-]
  S load_cell_max_age = S(0.25);    ///< oldest load-cell sample accepted (HX711 at 10 Hz: 0.1) [s]
  S clock_tolerance = S(1e-3);      ///< a stamp may lie this far ahead of `time` [s]
  S max_time_jump = S(1);           ///< `time` may advance at most this much per period [s]
  S max_time_skew = S(0.01);        ///< `time`'s step may differ from dt by at most this [s]
  S encoder_max_age = S(0.05);      ///< oldest encoder sample accepted (`time - encoder_stamp`) [s]
  int force_nonfinite_samples = 3;  ///< non-finite load-cell samples in a row that fault [-]
  S spike_speed = S(0.5);           ///< one-sample encoder jump rejected above this [m/s output]
  S mismatch_fraction = S(0.25);    ///< |w - dtheta/dt| allowed, x the motor's no-load speed [-]
  int mismatch_periods = 5;         ///< encoder samples in a row beyond it that fault [-]
  S em1_tracking_fraction = S(0.2);  ///< |w1 - command| allowed, x EM1's no-load speed [-]
  S em1_tracking_time = S(0.25);     ///< ... for longer than this (HF modes) [s]
  S slack_force = S(20);             ///< Assistance: strap below this is slack [N]
  S slack_time = S(0.1);             ///< ... for longer than this (set-point >= 2x it) [s]
  int slack_samples = 3;             ///< ... and over this many load-cell samples in a row [-]

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "speed_factor", speed_factor, 1.0, 10.0);
    // Every limit bounded (issue 13): an unbounded margin, age or jump switches its guard off.
    v.range(section, "force_margin", force_margin, 0.0, 1000.0);
    v.range(section, "force_max_factor", force_max_factor, 1.0, 10.0);
    v.range(section, "dt_min", dt_min, 0.0, 0.1, true, false);
    v.range(section, "dt_max", dt_max, dt_min, 1.0, true, false, "must exceed dt_min");
    v.range(section, "encoder_stale_periods", encoder_stale_periods, 1.0, 250.0);
    v.range(section, "load_cell_max_age", load_cell_max_age, 0.0, 2.0, true, false);
    v.range(section, "clock_tolerance", clock_tolerance, 0.0, 1.0);
    v.range(section, "max_time_jump", max_time_jump, dt_max, 10.0, false, false,
            "must be >= dt_max");
    v.range(section, "max_time_skew", max_time_skew, 1e-4, 1.0);
    v.range(section, "encoder_max_age", encoder_max_age, 1e-4, 1.0);
    v.range(section, "force_nonfinite_samples", force_nonfinite_samples, 1.0, 1000.0);
    v.range(section, "spike_speed", spike_speed, 0.01, 100.0);
    v.range(section, "mismatch_fraction", mismatch_fraction, 0.01, 10.0);
    v.range(section, "mismatch_periods", mismatch_periods, 1.0, 1e6);
    v.range(section, "em1_tracking_fraction", em1_tracking_fraction, 0.01, 10.0);
    v.range(section, "em1_tracking_time", em1_tracking_time, 1e-3, 10.0);
    v.range(section, "slack_force", slack_force, 0.0, 1e4);
    v.range(section, "slack_time", slack_time, 1e-3, 10.0);
    v.range(section, "slack_samples", slack_samples, 1, 100);
  }
  /// Every invalid field.
  Validation validate() const noexcept {
    Validation v;
    validate(v, "safety");
    return v;
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("speed_factor", &SafetyConfig::speed_factor, "-",
      "|w| allowed = factor x the motor's no-load speed");
    v("force_margin", &SafetyConfig::force_margin, "N", "load cell may read down to -force_margin");
    v("force_max_factor", &SafetyConfig::force_max_factor, "-",
      "load cell above this x the HF peak force is a fault");
    v("dt_min", &SafetyConfig::dt_min, "s", "shortest control period accepted");
    v("dt_max", &SafetyConfig::dt_max, "s", "longest control period accepted");
    v("encoder_stale_periods", &SafetyConfig::encoder_stale_periods, "-",
      "encoder_stamp may repeat this many periods");
    v("load_cell_max_age", &SafetyConfig::load_cell_max_age, "s",
      "oldest load-cell sample accepted (HX711 at 10 Hz: 0.1)");
    v("clock_tolerance", &SafetyConfig::clock_tolerance, "s",
      "a stamp may lie this far ahead of `time`");
    v("max_time_jump", &SafetyConfig::max_time_jump, "s",
      "`time` may advance at most this much per period");
    v("max_time_skew", &SafetyConfig::max_time_skew, "s",
      "`time`'s step may differ from dt by at most this");
    v("encoder_max_age", &SafetyConfig::encoder_max_age, "s",
      "oldest encoder sample accepted (`time - encoder_stamp`)");
    v("force_nonfinite_samples", &SafetyConfig::force_nonfinite_samples, "-",
      "non-finite load-cell samples in a row that fault");
    v("spike_speed", &SafetyConfig::spike_speed, "m/s",
      "one-sample encoder jump rejected above this (output speed)");
    v("mismatch_fraction", &SafetyConfig::mismatch_fraction, "-",
      "|w - dtheta/dt| allowed, x the motor's no-load speed");
    v("mismatch_periods", &SafetyConfig::mismatch_periods, "-",
      "encoder samples in a row beyond it that fault");
    v("em1_tracking_fraction", &SafetyConfig::em1_tracking_fraction, "-",
      "|w1 - command| allowed, x EM1's no-load speed");
    v("em1_tracking_time", &SafetyConfig::em1_tracking_time, "s",
      "... for longer than this (HF modes)");
    v("slack_force", &SafetyConfig::slack_force, "N", "Assistance: strap below this is slack");
    v("slack_time", &SafetyConfig::slack_time, "s",
      "... for longer than this (set-point >= 2x it)");
    v("slack_samples", &SafetyConfig::slack_samples, "-",
      "... and over this many load-cell samples in a row");
  }
};

/// What the controller did and in which regime, for SafetyMonitor::supervise().
template <typename S = double>
struct Supervision {
  bool em1_supervised = false;  ///< EM1 carries the load under velocity control (HF modes)
  S w1_command = S(0);          ///< EM1 velocity command of the previous period [rad/s]
  S w1 = S(0);                  ///< EM1 speed measured this period [rad/s]
  bool assisting = false;       ///< Assistance: the strap must stay taut
  S force = S(0);               ///< load-cell value [N]
  S force_desired = S(0);       ///< unloading force set-point in use [N]
  bool force_new = true;        ///< `force` is a new load-cell sample (first period it is seen)
};

/// Checks measurements every period and latches the first fault.
///
/// Checks, in order (the first failing one is the period's cause): every value finite (theta1,
/// theta2, w1, w2, force, dt); device fault bits; dt within [dt_min, dt_max]; time (integer
/// ticks) neither going backwards nor jumping ahead by more than max_time_jump, an encoder
/// stamp present and no stamp more than clock_tolerance ahead of time; |w1|, |w2| within
/// speed_factor x no-load speed; force within [-force_margin, force_max]; encoder_stamp advancing
/// (stale after encoder_stale_periods repeats); load-cell age `time - force_stamp` <=
/// load_cell_max_age, no sample at all (kNoStamp) being stale (the load cell legitimately updates
/// at only 10-80 Hz, so staleness is an age, not a repeated value). Plausibility (sensor samples
/// as a faulty sensor delivers them): the step of `time` must agree with dt within
/// max_time_skew (a clock jump larger than the period), the encoder sample must be at most
/// encoder_max_age old.
///
/// screen() (called by the controller before step(), on the raw measurements) drops what one
/// bad sample would break: a non-finite load-cell sample is replaced by the last good one and its
/// stamp (so the age keeps growing), force_nonfinite_samples of them in a row pass through and
/// fault (kNonFinite); a one-sample encoder jump (speed step, or a position step, beyond
/// spike_speed at the output) is replaced by the prediction from the previous sample, once (the
/// second implausible sample in a row is accepted: a real change is one sample late); and an
/// encoder whose position change disagrees with its speed by more than mismatch_fraction x the
/// motor's no-load speed for mismatch_periods samples in a row faults (kEncoderMismatch: a
/// slipping encoder, or a driver estimate that is wrong). supervise() checks what needs the
/// command and the regime: EM1 not following its velocity command in the HF modes for
/// em1_tracking_time (kEm1Tracking: a driver silently off, lost torque), and a slack strap in
/// Assistance for slack_time (kStrapSlack). The latched fault is cleared only by request_reset()
/// in a period whose checks passed.
template <typename S = double>
class SafetyMonitor {
 public:
  /// Limits from `cfg` and the actuator `p`: speeds from the motors' no-load speeds, the force
  /// limit from the HF line's peak force (derived here, once).
  SafetyMonitor(const SafetyConfig<S>& cfg, const ActuatorParams<S>& p) noexcept
      : cfg_(cfg),
        w1_max_(cfg.speed_factor * p.em1.no_load_speed()),
        w2_max_(cfg.speed_factor * p.em2.no_load_speed()),
        force_max_(cfg.force_max_factor * capabilities(p).hf_max_force),
        max_jump_(to_ticks(cfg.max_time_jump)),
        tolerance_(to_ticks(cfg.clock_tolerance)),
        max_age_(to_ticks(cfg.load_cell_max_age)),
        max_skew_(to_ticks(cfg.max_time_skew)),
        enc_max_age_(to_ticks(cfg.encoder_max_age)),
        spike_w_{cfg.spike_speed * p.R1 / p.r, cfg.spike_speed * p.R2 / p.r},
        mismatch_w_{cfg.mismatch_fraction * p.em1.no_load_speed(),
                    cfg.mismatch_fraction * p.em2.no_load_speed()},
        track_w1_(cfg.em1_tracking_fraction * p.em1.no_load_speed()),
        force_min_(-cfg.force_margin),
        force_fast_max_(force_max_),
        enc_window_(static_cast<std::uint64_t>(tolerance_ + enc_max_age_)),
        force_window_(static_cast<std::uint64_t>(tolerance_ + max_age_)) {}
  /// Clears the latch and the history (power-up).
  void reset() noexcept {
    latched_ = SafetyFault{};
    current_ = SafetyFault{};
    w2_fall_ = S(0);
    have_time_ = false;
    have_enc_ = false;
    last_time_ = 0;
    last_enc_ = 0;
    enc_repeats_ = 0;
    sc_ = Screen{};
    super_ = SafetyFault{};
    track_time_ = S(0);
    slack_time_ = S(0);
    slack_count_ = 0;
  }

  /// Screens this period's raw measurements (see the class comment): returns what the
  /// controller should use. Call once per period, before step(). @rt_safe
  Measurements<S> screen(const Measurements<S>& raw) noexcept {
    Measurements<S> m = raw;
    Screen& z = sc_;
    // Load cell: drop non-finite samples (counted per sample, by stamp).
    if (!is_finite(raw.force)) {
      if (!z.have_bad_stamp || raw.force_stamp != z.bad_stamp) ++z.bad_samples;
      z.bad_stamp = raw.force_stamp;
      z.have_bad_stamp = true;
      if (z.have_force && z.bad_samples < cfg_.force_nonfinite_samples) {
        m.force = z.force;
        m.force_stamp = z.force_stamp;
      }
    } else {
      z.bad_samples = 0;
      z.have_bad_stamp = false;
      z.force = raw.force;
      z.force_stamp = raw.force_stamp;
      z.have_force = true;
    }
    // Encoders: a new sample is judged once; repeats of it get the same verdict.
    if (z.have_enc && raw.encoder_stamp == z.enc_stamp) {
      for (int i = 0; i < 2; ++i) {
        set_enc(m, i, z.out_theta[i], z.out_w[i]);
      }
      return m;
    }
    if (z.have_enc) {
      const Tick d = tick_diff(raw.encoder_stamp, z.enc_stamp);
      if (d != z.h_ticks) {  // converted when the interval changes
        z.h_ticks = d;
        z.h = to_seconds<S>(d);
        z.h_ok = z.h > S(0) && is_finite(z.h);
        z.spike_theta[0] = spike_w_[0] * z.h;
        z.spike_theta[1] = spike_w_[1] * z.h;
      }
    }
    // A sample is judged against the previous one over a valid interval.
    const bool judge = z.have_enc && z.h_ok;
    // x - x is 0 for a finite x and NaN otherwise: one test for the four values.
    const bool finite =
        ((m.theta1 - m.theta1) + (m.w1 - m.w1)) + ((m.theta2 - m.theta2) + (m.w2 - m.w2)) == S(0);
    if (z.fault.active()) z.fault = SafetyFault{};  // present while a mismatch persists
    // Written out per encoder (no loop, no index branches): EM1, then EM2 (the first mismatch
    // wins).
    screen_encoder(0, judge, finite, z.h, w1_max_, MeasurementField::kTheta1, m.theta1, m.w1);
    screen_encoder(1, judge, finite, z.h, w2_max_, MeasurementField::kTheta2, m.theta2, m.w2);
    z.enc_stamp = raw.encoder_stamp;
    z.have_enc = true;
    return m;
  }

  /// Checks what needs the command and the regime (see the class comment) and latches a fault
  /// the same way as step(). Call once per period, before step(). @rt_safe
  const SafetyFault& supervise(const Supervision<S>& in, S dt) noexcept {
    const S h = (is_finite(dt) && dt > S(0)) ? dt : S(0);
    if (super_.active()) super_ = SafetyFault{};
    const S err = std::abs(in.w1 - in.w1_command);
    track_time_ = in.em1_supervised && err > track_w1_ ? track_time_ + h : S(0);
    if (track_time_ > cfg_.em1_tracking_time) {
      super_ = make(FaultCause::kEm1Tracking, MeasurementField::kW1, err, track_w1_);
    }
    // Slack for slack_time and over slack_samples load-cell samples in a row: with a slow load
    // cell one low sample is held for a whole cell period (100 ms at 10 Hz), which a walking
    // patient's brief unloading of a lightly set strap produces; a detached strap stays low.
    const bool slack =
        in.assisting && in.force_desired >= S(2) * cfg_.slack_force && in.force < cfg_.slack_force;
    slack_time_ = slack ? slack_time_ + h : S(0);
    slack_count_ = slack ? slack_count_ + (in.force_new ? 1 : 0) : 0;
    if (!super_.active() && slack_time_ > cfg_.slack_time && slack_count_ >= cfg_.slack_samples) {
      super_ = make(FaultCause::kStrapSlack, MeasurementField::kForce, in.force, cfg_.slack_force);
    }
    if (super_.active() && !latched_.active()) latched_ = super_;
    return latched_;
  }
  /// Checks this period and latches the first fault; returns the latched fault. @rt_safe
  const SafetyFault& step(const Measurements<S>& m, S dt) noexcept {
    // History first (so that staleness keeps being tracked while a fault is latched). The
    // history follows the latest values, so a clock discontinuity (backwards, or a jump forward
    // by more than max_time_jump) faults in the period it happens and healthy periods
    // afterwards let a reset through (no permanent fault after one wild timestamp). All time
    // arithmetic is on integer ticks; only differences reach the scalar type.
    const Tick step = tick_diff(m.time, last_time_);
    const bool have_step = have_time_;
    last_time_ = m.time;
    have_time_ = true;
    if (have_enc_ && !(m.encoder_stamp > last_enc_)) {
      ++enc_repeats_;
    } else if (enc_repeats_ != 0) {
      enc_repeats_ = 0;
    }
    last_enc_ = m.encoder_stamp;
    have_enc_ = true;
    if (!(dt == dt_s_)) set_period(dt);
    if (passes(m, dt, step, have_step)) {
      if (current_.active()) current_ = SafetyFault{};
      return latched_;
    }
    current_ = check(m, dt, step, have_step);
    if (current_.active() && !latched_.active()) latched_ = current_;
    return latched_;
  }
  /// Latches `f` (e.g. FaultCause::kInternal raised by the controller) unless a fault is latched.
  void raise(const SafetyFault& f) noexcept {
    if (!latched_.active()) latched_ = f;
  }
  /// Operator reset: clears the latch when this period's check passed. @return true if cleared.
  bool request_reset() noexcept {
    if (current_.active() || super_.active()) return false;
    latched_ = SafetyFault{};
    return true;
  }
  /// The latched fault (cause kNone when none).
  const SafetyFault& fault() const noexcept { return latched_; }
  /// This period's check result (whether the cause is still present; step()'s checks first,
  /// then supervise()'s).
  const SafetyFault& current() const noexcept { return current_.active() ? current_ : super_; }
  /// True while a fault is latched.
  bool latched() const noexcept { return latched_.active(); }
  /// The configuration.
  const SafetyConfig<S>& config() const noexcept { return cfg_; }
  /// EM1 speed limit [rad/s].
  S w1_limit() const noexcept { return w1_max_; }
  /// EM2 speed limit [rad/s].
  S w2_limit() const noexcept { return w2_max_; }
  /// During a fall arrest only (set by the lift controller each period, 0 otherwise, and 0
  /// while EM2 turns downward no faster than w2_limit(), where it cannot matter): the
  /// downward EM2 speed magnitude [rad/s] that the fall's own motion explains. An EM2 speed in
  /// the falling direction (`w2 < 0`) up to it is not an overspeed fault; beyond it, or upward
  /// beyond w2_limit(), it is (docs/fall_arrest.md, "EM2 overspeed during an arrest"). @rt_safe
  void set_em2_fall_allowance(S w2_down) noexcept {
    w2_fall_ = (is_finite(w2_down) && w2_down > S(0)) ? w2_down : S(0);
  }
  /// The downward EM2 speed limit in use [rad/s]: max(w2_limit(), the fall allowance).
  S w2_down_limit() const noexcept { return w2_fall_ > w2_max_ ? w2_fall_ : w2_max_; }
  /// Load-cell force limit [N].
  S force_limit() const noexcept { return force_max_; }
  /// The load cell's full scale `full_scale` [N] (set once, by the lift controller's
  /// configure(); +inf, the default, when unknown or not finite and positive). Any reading at
  /// or above it is force_high, even below force_limit(), unless tolerate_force_saturation().
  void set_force_full_scale(S full_scale) noexcept {
    sat_scale_ = is_finite(full_scale) && full_scale > S(0) ? full_scale
                                                            : std::numeric_limits<S>::infinity();
    // passes(): a reading at most this is below the full scale and not above force_max_.
    const S below = std::nextafter(sat_scale_, -std::numeric_limits<S>::infinity());
    force_fast_max_ = below < force_max_ ? below : force_max_;
  }
  /// Whether a saturated reading (within 1 % above the full scale: a cell at saturation reads
  /// its full scale) is `tolerated` this period (Transfer: the controller refuses upward motion
  /// and lowers slowly). A tolerated saturated reading is not force_high; a reading more than
  /// 1 % above the full scale always is (no healthy cell reads it). @rt_safe
  void tolerate_force_saturation(bool tolerated) noexcept { sat_tolerated_ = tolerated; }

 private:
  static SafetyFault make(FaultCause c, MeasurementField f, S value, S limit) noexcept {
    SafetyFault s;
    s.cause = c;
    s.field = f;
    s.value = static_cast<float>(value);
    s.limit = static_cast<float>(limit);
    return s;
  }

  // The period `dt` changed: its ticks, and passes()'s window for the step of `time`: within
  // max_time_skew of the period, not backwards, not beyond max_time_jump.
  void set_period(S dt) noexcept {
    dt_s_ = dt;
    dt_ticks_ = to_ticks(dt);
    Tick lo = dt_ticks_ - max_skew_;
    Tick hi = dt_ticks_ + max_skew_;
    if (lo < 0) lo = 0;
    if (hi > max_jump_) hi = max_jump_;
    step_lo_ = static_cast<std::uint64_t>(lo);
    step_span_ = static_cast<std::uint64_t>(hi - lo);
    period_fast_ = dt >= cfg_.dt_min && dt <= cfg_.dt_max && lo <= hi;
  }
  // True only if every check of check() passes (then it would return no fault), in fewer
  // tests: each integer window [lo, hi] as one unsigned comparison `x - lo <= hi - lo`, the
  // speed and force limits as one window each. False whenever one may fail (check() then
  // finds which). `step`, `have_step`: the step of `time` since the last period, if any.
  DUALMOTOR_ALWAYS_INLINE bool passes(const Measurements<S>& m, S dt, Tick step,
                                      bool have_step) const noexcept {
    using U = std::uint64_t;
    // Device fault bits first: in Fault they are usually what persists, and check() names them.
    if (m.faults != kFaultNone) return false;
    // x - x is 0 for a finite x and NaN otherwise.
    const S z = ((m.theta1 - m.theta1) + (m.theta2 - m.theta2)) + ((m.w1 - m.w1) + (m.w2 - m.w2)) +
                ((m.force - m.force) + (dt - dt));
    // dt_s_ == dt here; period_fast_: dt within [dt_min, dt_max] and the window not empty.
    if (!(z == S(0)) || !have_step || !period_fast_) return false;
    // 0 <= step <= max_jump_ and |step - dt_ticks_| <= max_skew_
    if (static_cast<U>(step) - step_lo_ > step_span_) return false;
    // -clock_tolerance <= time - stamp <= max age (no stamp in the future, none too old)
    if (m.encoder_stamp == kNoStamp || m.force_stamp == kNoStamp) return false;
    const U tol = static_cast<U>(tolerance_);
    if (static_cast<U>(tick_diff(m.time, m.encoder_stamp)) + tol > enc_window_) return false;
    if (static_cast<U>(tick_diff(m.time, m.force_stamp)) + tol > force_window_) return false;
    // |w2| <= w2_max_ <= w2_down_limit()
    if (!(std::abs(m.w1) <= w1_max_ && std::abs(m.w2) <= w2_max_)) return false;
    // force_fast_max_ < the full scale and <= force_max_
    if (!(m.force >= force_min_ && m.force <= force_fast_max_)) return false;
    return !sc_.fault.active() && enc_repeats_ < cfg_.encoder_stale_periods;
  }

  // The ordered search for the period's first failing check (step() calls it when passes()
  // does not pass); no fault when all pass.
  SafetyFault check(const Measurements<S>& m, S dt, Tick step, bool have_step) const noexcept {
    using F = MeasurementField;
    const bool time_back = have_step && step < 0;
    const bool time_jump = have_step && step > max_jump_;

    // x - x is 0 for a finite x and NaN otherwise: one test for all six values; the ordered
    // search (the first non-finite field is reported) only when one is not finite.
    const S z = ((m.theta1 - m.theta1) + (m.theta2 - m.theta2)) + ((m.w1 - m.w1) + (m.w2 - m.w2)) +
                ((m.force - m.force) + (dt - dt));
    if (!(z == S(0))) {
      const S vals[] = {m.theta1, m.theta2, m.w1, m.w2, m.force, dt};
      const F fields[] = {F::kTheta1, F::kTheta2, F::kW1, F::kW2, F::kForce, F::kDt};
      for (std::size_t i = 0; i < sizeof(vals) / sizeof(vals[0]); ++i) {
        if (!is_finite(vals[i])) return make(FaultCause::kNonFinite, fields[i], vals[i], S(0));
      }
    }
    if (m.faults != kFaultNone) {
      SafetyFault s = make(FaultCause::kDeviceFault, F::kNone, S(0), S(0));
      s.faults = m.faults;
      s.value = static_cast<float>(m.faults);
      return s;
    }
    if (dt < cfg_.dt_min) return make(FaultCause::kDtOutOfRange, F::kDt, dt, cfg_.dt_min);
    if (dt > cfg_.dt_max) return make(FaultCause::kDtOutOfRange, F::kDt, dt, cfg_.dt_max);
    if (time_back) return make_ticks(FaultCause::kClock, F::kTime, step, 0);
    if (time_jump) return make_ticks(FaultCause::kClock, F::kTime, step, max_jump_);
    if (have_step) {
      const Tick skew = step - dt_ticks_;  // dt_ticks_: to_ticks(dt) (step() converted it)
      if (skew > max_skew_ || skew < -max_skew_) {
        return make_ticks(FaultCause::kClock, F::kTime, skew, max_skew_);
      }
    }
    if (m.encoder_stamp == kNoStamp || tick_diff(m.encoder_stamp, m.time) > tolerance_) {
      return make_ticks(FaultCause::kClock, F::kEncoderStamp, stamp_offset(m.encoder_stamp, m.time),
                        tolerance_);
    }
    if (m.force_stamp != kNoStamp && tick_diff(m.force_stamp, m.time) > tolerance_) {
      return make_ticks(FaultCause::kClock, F::kForceStamp, tick_diff(m.force_stamp, m.time),
                        tolerance_);
    }
    if (std::abs(m.w1) > w1_max_) return make(FaultCause::kEm1Overspeed, F::kW1, m.w1, w1_max_);
    if (m.w2 > w2_max_) return make(FaultCause::kEm2Overspeed, F::kW2, m.w2, w2_max_);
    if (-m.w2 > w2_down_limit()) {
      return make(FaultCause::kEm2Overspeed, F::kW2, m.w2, w2_down_limit());
    }
    if (m.force < -cfg_.force_margin) {
      return make(FaultCause::kForceLow, F::kForce, m.force, -cfg_.force_margin);
    }
    if (m.force >= sat_scale_) {
      const bool at_scale = m.force <= sat_scale_ * S(1.01);
      if (!(at_scale && sat_tolerated_)) {
        return make(FaultCause::kForceHigh, F::kForce, m.force,
                    force_max_ < sat_scale_ ? force_max_ : sat_scale_);
      }
    } else if (m.force > force_max_) {
      return make(FaultCause::kForceHigh, F::kForce, m.force, force_max_);
    }
    if (sc_.fault.active()) return sc_.fault;
    if (tick_diff(m.time, m.encoder_stamp) > enc_max_age_) {
      return make_ticks(FaultCause::kEncoderStale, F::kEncoderStamp,
                        tick_diff(m.time, m.encoder_stamp), enc_max_age_);
    }
    if (enc_repeats_ >= cfg_.encoder_stale_periods) {
      SafetyFault f = make_ticks(FaultCause::kEncoderStale, F::kEncoderStamp,
                                 tick_diff(m.time, m.encoder_stamp), 0);
      f.limit = static_cast<float>(enc_repeats_);
      return f;
    }
    // No sample yet counts as infinitely old.
    if (m.force_stamp == kNoStamp) {
      SafetyFault f =
          make(FaultCause::kLoadCellStale, F::kForceStamp, S(0), cfg_.load_cell_max_age);
      f.value = std::numeric_limits<float>::infinity();
      return f;
    }
    const Tick age = tick_diff(m.time, m.force_stamp);
    if (age > max_age_) {
      return make_ticks(FaultCause::kLoadCellStale, F::kForceStamp, age, max_age_);
    }
    return SafetyFault{};
  }

  static SafetyFault make_ticks(FaultCause c, MeasurementField f, Tick value, Tick limit) noexcept {
    SafetyFault s;
    s.cause = c;
    s.field = f;
    s.value = to_seconds<float>(value);
    s.limit = to_seconds<float>(limit);
    return s;
  }
  // screen(): judges encoder `i`'s new sample (`theta`, `w`: in, the raw values; out, the
  // values to use) when `judge`; `w_max` its overspeed limit; `finite`: both encoders' raw
  // values are finite (else this one's are tested).
  DUALMOTOR_ALWAYS_INLINE void screen_encoder(int i, bool judge, bool finite, S h, S w_max,
                                              MeasurementField f, S& theta, S& w) noexcept {
    Screen& z = sc_;
    const S th = theta, wi = w;
    if (judge && (finite || (is_finite(th) && is_finite(wi)))) {
      const S pred = z.out_theta[i] + z.out_w[i] * h;
      const bool jump =
          std::abs(wi - z.out_w[i]) > spike_w_[i] || std::abs(th - pred) > z.spike_theta[i];
      // A value beyond the overspeed limit is not a spike to hide: step() faults on it.
      const bool possible = std::abs(wi) <= w_max;
      if (jump && possible && !z.held[i]) {
        theta = pred;
        w = z.out_w[i];
        z.held[i] = true;
      } else {
        z.held[i] = false;
        const S diff = std::abs((th - z.out_theta[i]) / h - S(0.5) * (wi + z.out_w[i]));
        z.mismatch[i] = diff > mismatch_w_[i] ? z.mismatch[i] + 1 : 0;
        if (z.mismatch[i] >= cfg_.mismatch_periods && !z.fault.active()) {  // first wins
          z.fault = make(FaultCause::kEncoderMismatch, f, diff, mismatch_w_[i]);
        }
      }
    } else {
      z.held[i] = false;
    }
    z.out_theta[i] = theta;
    z.out_w[i] = w;
  }
  static Tick stamp_offset(Tick stamp, Tick time) noexcept {
    return stamp == kNoStamp ? tick_diff(0, time) : tick_diff(stamp, time);
  }
  static void set_enc(Measurements<S>& m, int i, S theta, S w) noexcept {
    if (i == 0) {
      m.theta1 = theta;
      m.w1 = w;
    } else {
      m.theta2 = theta;
      m.w2 = w;
    }
  }

  // screen()'s state.
  struct Screen {
    bool have_force = false;
    S force = S(0);
    Tick force_stamp = kNoStamp;
    int bad_samples = 0;
    bool have_bad_stamp = false;
    Tick bad_stamp = 0;
    bool have_enc = false;
    Tick enc_stamp = 0;
    S out_theta[2] = {S(0), S(0)};
    Tick h_ticks = 0;                 // the last encoder interval [ticks] ...
    S h = S(0);                       // ... in seconds
    bool h_ok = false;                // ... h > 0 and finite
    S spike_theta[2] = {S(0), S(0)};  // ... times spike_w_
    S out_w[2] = {S(0), S(0)};
    bool held[2] = {false, false};
    int mismatch[2] = {0, 0};
    SafetyFault fault{};
  };

  SafetyConfig<S> cfg_;
  S w1_max_, w2_max_, force_max_;
  S w2_fall_ = S(0);  // downward EM2 speed a fall arrest's own motion explains [rad/s]
  S sat_scale_ = std::numeric_limits<S>::infinity();  // load-cell full scale [N]
  bool sat_tolerated_ = false;                        // a saturated reading is tolerated
  Tick max_jump_, tolerance_, max_age_, max_skew_, enc_max_age_;
  S spike_w_[2];
  S mismatch_w_[2];
  S track_w1_;
  Screen sc_{};
  SafetyFault super_{};
  S track_time_ = S(0);
  S slack_time_ = S(0);
  int slack_count_ = 0;
  SafetyFault latched_{};
  SafetyFault current_{};
  bool have_time_ = false;
  bool have_enc_ = false;
  Tick last_time_ = 0;
  Tick last_enc_ = 0;
  int enc_repeats_ = 0;
  S dt_s_ = S(0);                            // the last period [s] ...
  Tick dt_ticks_ = 0;                        // ... and to_ticks() of it
  std::uint64_t step_lo_ = 0;                // ... passes()'s window for the step of `time` [ticks]
  std::uint64_t step_span_ = 0;              // ... its width [ticks]
  bool period_fast_ = false;                 // see set_period()
  S force_min_, force_fast_max_;             // passes(): -force_margin; the force window's top [N]
  std::uint64_t enc_window_, force_window_;  // passes(): tolerance_ + each maximum age
};

/// The safe command: brake closed at `cal.angle_max` (its torque as intent), EM1 in velocity
/// mode at 0 (holding the load), EM2 torque 0. Never "all off": for a hanging patient that is
/// free fall. With a servo brake (BrakeParams::normally_closed == false) the hold depends on
/// the servo's power: on kFaultPowerLoss the brake opens whatever is commanded. @rt_safe
template <typename S>
Command<S> safe_command(const BrakeCalibration<S>& cal) noexcept {
  Command<S> c;
  c.em1_mode = Em1Mode::kVelocity;
  c.em1_velocity = S(0);
  c.em1_torque = S(0);
  c.em2_torque = S(0);
  c.brake_torque = cal.max_torque();
  c.brake_angle = cal.angle_max;
  return c;
}

}  // namespace dualmotor
