// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Safety monitor (SPEC §9): checks every period's measurements, latches the first fault cause
/// until an operator reset that is accepted only once the cause is gone, and defines the safe
/// command (brake closed, EM1 holding at zero speed, EM2 torque zero; never "all off").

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
  kNone = 0,            ///< no fault
  kNonFinite = 1,       ///< a measurement (field) is NaN or infinite
  kEm1Overspeed = 2,    ///< |w1| beyond speed_factor x EM1's no-load speed
  kEm2Overspeed = 3,    ///< |w2| beyond speed_factor x EM2's no-load speed
  kForceLow = 4,        ///< load cell below -force_margin (sensor or wiring fault)
  kForceHigh = 5,       ///< load cell above force_max
  kDtOutOfRange = 6,    ///< control period outside [dt_min, dt_max]
  kEncoderStale = 7,    ///< encoder_stamp has not advanced for encoder_stale_periods periods
  kLoadCellStale = 8,   ///< load-cell sample older than load_cell_max_age
  kClock = 9,           ///< time went backwards, or a sample stamp lies in the future
  kDeviceFault = 10,    ///< Measurements::faults != 0 (driver, comm, power, ... bits in `faults`)
  kInternal = 11,       ///< the controller produced a non-finite command (replaced by safe state)
  kInvalidConfig = 12,  ///< the configuration did not validate: unconfigured (value = issues)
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
    }
    return std::snprintf(buf, size, "unknown fault");
  }
};

/// Configuration of SafetyMonitor.
template <typename S = double>
struct SafetyConfig {
  S speed_factor = S(1.5);        ///< |w| allowed = factor x the motor's no-load speed [-]
  S force_margin = S(50);         ///< load cell may read down to -force_margin [N]
  S force_max_factor = S(1.25);   ///< load cell above this x the HF peak force is a fault [-]
  S dt_min = S(1e-4);             ///< shortest control period accepted [s]
  S dt_max = S(0.02);             ///< longest control period accepted [s]
  int encoder_stale_periods = 5;  ///< encoder_stamp may repeat this many periods [-]
  S load_cell_max_age = S(0.25);  ///< oldest load-cell sample accepted (HX711 at 10 Hz: 0.1) [s]
  S clock_tolerance = S(1e-3);    ///< a stamp may lie this far ahead of `time` [s]
  S max_time_jump = S(1);         ///< `time` may advance at most this much per period [s]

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
  }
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
/// at only 10-80 Hz, so staleness is an age, not a repeated value). The latched fault is cleared
/// only by request_reset() in a period whose check passed.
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
        max_age_(to_ticks(cfg.load_cell_max_age)) {}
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
  }
  /// Checks this period and latches the first fault; returns the latched fault. @rt_safe
  const SafetyFault& step(const Measurements<S>& m, S dt) noexcept {
    current_ = check(m, dt);
    if (current_.active() && !latched_.active()) latched_ = current_;
    return latched_;
  }
  /// Latches `f` (e.g. FaultCause::kInternal raised by the controller) unless a fault is latched.
  void raise(const SafetyFault& f) noexcept {
    if (!latched_.active()) latched_ = f;
  }
  /// Operator reset: clears the latch when this period's check passed. @return true if cleared.
  bool request_reset() noexcept {
    if (current_.active()) return false;
    latched_ = SafetyFault{};
    return true;
  }
  /// The latched fault (cause kNone when none).
  const SafetyFault& fault() const noexcept { return latched_; }
  /// This period's check result (whether the cause is still present).
  const SafetyFault& current() const noexcept { return current_; }
  /// True while a fault is latched.
  bool latched() const noexcept { return latched_.active(); }
  /// The configuration.
  const SafetyConfig<S>& config() const noexcept { return cfg_; }
  /// EM1 speed limit [rad/s].
  S w1_limit() const noexcept { return w1_max_; }
  /// EM2 speed limit [rad/s].
  S w2_limit() const noexcept { return w2_max_; }
  /// During a fall arrest only (set by the lift controller each period, 0 otherwise): the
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

 private:
  static SafetyFault make(FaultCause c, MeasurementField f, S value, S limit) noexcept {
    SafetyFault s;
    s.cause = c;
    s.field = f;
    s.value = static_cast<float>(value);
    s.limit = static_cast<float>(limit);
    return s;
  }

  SafetyFault check(const Measurements<S>& m, S dt) noexcept {
    using F = MeasurementField;
    // History first (so that staleness keeps being tracked while a fault is latched). The
    // history follows the latest values, so a clock discontinuity (backwards, or a jump forward
    // by more than max_time_jump) faults in the period it happens and healthy periods
    // afterwards let a reset through (no permanent fault after one wild timestamp). All time
    // arithmetic is on integer ticks; only differences reach the scalar type.
    const Tick step = tick_diff(m.time, last_time_);
    const bool time_back = have_time_ && step < 0;
    const bool time_jump = have_time_ && step > max_jump_;
    last_time_ = m.time;
    have_time_ = true;
    enc_repeats_ = (have_enc_ && !(m.encoder_stamp > last_enc_)) ? enc_repeats_ + 1 : 0;
    last_enc_ = m.encoder_stamp;
    have_enc_ = true;

    const S vals[] = {m.theta1, m.theta2, m.w1, m.w2, m.force, dt};
    const F fields[] = {F::kTheta1, F::kTheta2, F::kW1, F::kW2, F::kForce, F::kDt};
    for (std::size_t i = 0; i < sizeof(vals) / sizeof(vals[0]); ++i) {
      if (!is_finite(vals[i])) return make(FaultCause::kNonFinite, fields[i], vals[i], S(0));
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
    if (m.force > force_max_) return make(FaultCause::kForceHigh, F::kForce, m.force, force_max_);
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
  static Tick stamp_offset(Tick stamp, Tick time) noexcept {
    return stamp == kNoStamp ? tick_diff(0, time) : tick_diff(stamp, time);
  }

  SafetyConfig<S> cfg_;
  S w1_max_, w2_max_, force_max_;
  S w2_fall_ = S(0);  // downward EM2 speed a fall arrest's own motion explains [rad/s]
  Tick max_jump_, tolerance_, max_age_;
  SafetyFault latched_{};
  SafetyFault current_{};
  bool have_time_ = false;
  bool have_enc_ = false;
  Tick last_time_ = 0;
  Tick last_enc_ = 0;
  int enc_repeats_ = 0;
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
