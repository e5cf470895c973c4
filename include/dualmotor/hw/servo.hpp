// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Hobby servo of the DS3235SG class (brake actuator): pulse width <-> angle with calibrated
/// end points (500..2500 us class), frame rate 50..330 Hz, and a model of what the horn does:
/// a dead band (pulse changes smaller than it do not move the horn) and a rate limit [rad/s].
/// The DS3235SG figures (2 us dead band, 0.11 s/60 deg at 7.4 V) are unverified. An unpowered
/// servo does not hold: the brake must be spring-applied and servo-released.

#include "dualmotor/core/time.hpp"
#include "dualmotor/hw/ascii.hpp"
#include "dualmotor/hw/transport.hpp"

namespace dualmotor::hw {

/// Servo calibration and limits.
struct ServoConfig {
  float min_pulse_us = 500.0f;    ///< pulse at end point A
  float max_pulse_us = 2500.0f;   ///< pulse at end point B
  float min_angle = 0.0f;         ///< horn angle at min_pulse_us [rad]
  float max_angle = 4.71238898f;  ///< horn angle at max_pulse_us [rad] (270 deg)
  float frame_rate = 50.0f;       ///< pulses per second, 50..330 [Hz]
  float max_rate = 9.52f;         ///< horn speed limit [rad/s] (60 deg / 0.11 s, unverified)
  float dead_band_us = 2.0f;      ///< pulse changes below this do not move the horn

  /// Checks every field; the message names the field and its valid range.
  Status validate() const noexcept {
    if (!(min_pulse_us >= 400.0f && max_pulse_us <= 2600.0f && min_pulse_us < max_pulse_us))
      return Status::failure(Code::kInvalidArgument,
                             "servo: need 400 <= min_pulse_us < max_pulse_us <= 2600");
    if (!ascii::is_finite(min_angle) || !ascii::is_finite(max_angle) || min_angle == max_angle)
      return Status::failure(Code::kInvalidArgument, "servo: end angles finite and distinct");
    if (!(frame_rate >= 50.0f && frame_rate <= 330.0f))
      return Status::failure(Code::kInvalidArgument, "servo: frame_rate must be in [50, 330] Hz");
    if (!(1e6f / frame_rate > max_pulse_us))
      return Status::failure(Code::kInvalidArgument, "servo: max_pulse_us exceeds the frame");
    if (!(max_rate > 0.0f) || !ascii::is_finite(max_rate))
      return Status::failure(Code::kInvalidArgument, "servo: max_rate must be > 0 rad/s");
    if (!(dead_band_us >= 0.0f && dead_band_us < 100.0f))
      return Status::failure(Code::kInvalidArgument, "servo: dead_band_us must be in [0, 100)");
    return Status::success();
  }
};

/// Calibrates end points from two measured (pulse, angle) pairs: the line through them is
/// extended to the pulse limits [lo_us, hi_us]. @return kInvalidArgument for equal pulses.
inline Status calibrate_servo(float pulse_a_us, float angle_a, float pulse_b_us, float angle_b,
                              float lo_us, float hi_us, ServoConfig& cfg) noexcept {
  if (!(pulse_a_us != pulse_b_us) || !ascii::is_finite(angle_a) || !ascii::is_finite(angle_b))
    return Status::failure(Code::kInvalidArgument, "servo: calibration needs distinct pulses");
  const float slope = (angle_b - angle_a) / (pulse_b_us - pulse_a_us);
  cfg.min_pulse_us = lo_us;
  cfg.max_pulse_us = hi_us;
  cfg.min_angle = angle_a + (lo_us - pulse_a_us) * slope;
  cfg.max_angle = angle_a + (hi_us - pulse_a_us) * slope;
  return cfg.validate();
}

/// Pulse for `angle`, clamped to the end points (`clamped` set; NaN -> the middle). @rt_safe
inline float servo_pulse_us(const ServoConfig& c, float angle, bool& clamped) noexcept {
  clamped = false;
  if (angle != angle) {
    clamped = true;
    return 0.5f * (c.min_pulse_us + c.max_pulse_us);
  }
  float u = (angle - c.min_angle) / (c.max_angle - c.min_angle);
  if (u < 0.0f) {
    u = 0.0f;
    clamped = true;
  } else if (u > 1.0f) {
    u = 1.0f;
    clamped = true;
  }
  return c.min_pulse_us + u * (c.max_pulse_us - c.min_pulse_us);
}

/// Angle for `pulse_us` (clamped to the end points). @rt_safe
inline float servo_angle(const ServoConfig& c, float pulse_us) noexcept {
  float u = (pulse_us - c.min_pulse_us) / (c.max_pulse_us - c.min_pulse_us);
  u = u < 0.0f ? 0.0f : (u > 1.0f ? 1.0f : u);
  return c.min_angle + u * (c.max_angle - c.min_angle);
}

/// State of the horn model.
struct ServoModelState {
  float angle = 0.0f;        ///< modelled horn angle [rad]
  float target_us = 0.0f;    ///< pulse the servo is tracking (after the dead band)
  bool initialized = false;  ///< false until the first step

  /// Back to "unknown position".
  void reset() noexcept { *this = ServoModelState{}; }
};

/// One step of the horn model: the commanded pulse moves the target only when it differs by
/// more than the dead band; the horn approaches the target at most max_rate * dt. The first
/// step places the horn at the target (position unknown before). @rt_safe
inline float servo_model_step(const ServoConfig& c, float pulse_us, float dt,
                              ServoModelState& s) noexcept {
  if (!s.initialized) {
    s.target_us = pulse_us;
    s.angle = servo_angle(c, pulse_us);
    s.initialized = true;
    return s.angle;
  }
  const float dp = pulse_us - s.target_us;
  if (dp > c.dead_band_us || dp < -c.dead_band_us) s.target_us = pulse_us;
  const float target = servo_angle(c, s.target_us);
  const float step = c.max_rate * (dt > 0.0f ? dt : 0.0f);
  const float e = target - s.angle;
  s.angle += e > step ? step : (e < -step ? -step : e);
  return s.angle;
}

/// Servo adapter on a PwmOut (not owned): open() starts the frame rate, set_angle() writes the
/// pulse. Non-copyable.
class Servo {
 public:
  /// Drives `pwm`.
  explicit Servo(PwmOut& pwm) noexcept : pwm_(pwm) {}
  Servo(const Servo&) = delete;
  Servo& operator=(const Servo&) = delete;
  ~Servo() { close(); }

  /// Validates `cfg` and starts the PWM at frame_rate (no pulse until set_angle()).
  Status open(const ServoConfig& cfg) noexcept {
    const Status v = cfg.validate();
    if (!v.ok()) return v;
    cfg_ = cfg;
    const Status s = pwm_.open(cfg_.frame_rate);
    if (!s.ok()) return s;
    model_.reset();
    open_ = true;
    return Status::success();
  }
  /// Stops the pulses (the servo goes limp; idempotent).
  void close() noexcept {
    if (open_) pwm_.close();
    open_ = false;
  }
  /// Commands `angle` [rad]; a clamped angle is written at the end point and reported with
  /// kInvalidArgument. @rt_safe
  Status set_angle(float angle) noexcept {
    if (!open_) return Status::failure(Code::kNotOpen, "servo: not open");
    bool clamped = false;
    pulse_us_ = servo_pulse_us(cfg_, angle, clamped);
    const Status s = pwm_.set_pulse_us(pulse_us_);
    if (!s.ok()) return s;
    if (!clamped) return Status::success();
    return ascii::make_status(Code::kInvalidArgument, [&](ascii::TextBuilder& b) {
      b.str("servo: angle ").num(angle, 4).str(" rad outside the end points, pulse ");
      b.num(pulse_us_, 1).str(" us");
    });
  }
  /// Advances the horn model by `dt` [s] and returns the modelled angle [rad]. @rt_safe
  float model(float dt) noexcept { return servo_model_step(cfg_, pulse_us_, dt, model_); }
  /// Last pulse written [us].
  float pulse_us() const noexcept { return pulse_us_; }
  /// Frame period [us].
  Tick frame_period() const noexcept { return to_ticks(1.0f / cfg_.frame_rate); }

 private:
  PwmOut& pwm_;
  ServoConfig cfg_{};
  ServoModelState model_{};
  bool open_ = false;
  float pulse_us_ = 0.0f;
};

}  // namespace dualmotor::hw
