// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// maxon ESCON 50/5 driven by a PWM set value on DigIN1: duty 10 % .. 90 % maps linearly to
/// [-max, +max] of the quantity configured in ESCON Studio (speed or current), 50 % = zero.
/// Duties outside 10..90 % are never produced: the value is clamped and the clamp reported.
/// An enable output and a ready/fault input complete the interface.
///
/// Timing: the ESCON's PWM input has an input switching delay below 8 ms (hardware reference),
/// so a new set value takes effect up to kInputSwitchingDelay after it was written — two 4 ms
/// periods. The set value's accuracy is 0.1 % at 10 Hz, 0.5 % at 1 kHz and 2.5 % at 5 kHz.

#include <cstdint>

#include "dualmotor/core/time.hpp"
#include "dualmotor/hw/ascii.hpp"
#include "dualmotor/hw/transport.hpp"

namespace dualmotor::hw {

/// Upper bound of the ESCON PWM input switching delay [us] (datasheet: < 8 ms).
inline constexpr Tick kEsconInputSwitchingDelay = 8000;

/// ESCON PWM set-value scaling (must match ESCON Studio's "value at 10 % / 90 %").
struct EsconConfig {
  float max = 300.0f;              ///< value at 90 % duty; -max at 10 % [rad/s or A]
  float frequency = 1000.0f;       ///< PWM frequency, 10 Hz .. 5 kHz [Hz]
  float min_duty = 0.1f;           ///< duty of -max [1] (ESCON minimum 0.1)
  float max_duty = 0.9f;           ///< duty of +max [1] (ESCON maximum 0.9)
  bool enable_active_high = true;  ///< enable line polarity
  bool ready_active_high = true;   ///< ready line polarity (DigOUT open drain + pull-up)

  /// Checks every field; the message names the field and its valid range.
  Status validate() const noexcept {
    if (!(max > 0.0f) || !ascii::is_finite(max))
      return Status::failure(Code::kInvalidArgument, "escon: max must be finite and > 0");
    if (!(frequency >= 10.0f && frequency <= 5000.0f))
      return Status::failure(Code::kInvalidArgument, "escon: frequency must be in [10, 5000] Hz");
    if (!(min_duty >= 0.1f && max_duty <= 0.9f && min_duty < max_duty))
      return Status::failure(Code::kInvalidArgument,
                             "escon: duties must satisfy 0.1 <= min_duty < max_duty <= 0.9");
    return Status::success();
  }
};

/// Duty for `value` (linear, clamped to [min_duty, max_duty]; NaN -> the zero duty).
/// `clamped` is set when the value was outside [-max, +max] or not finite. @rt_safe
inline float escon_duty(const EsconConfig& c, float value, bool& clamped) noexcept {
  clamped = false;
  const float mid = 0.5f * (c.min_duty + c.max_duty);
  if (value != value) {
    clamped = true;
    return mid;
  }
  if (value > c.max) {
    clamped = true;
    return c.max_duty;
  }
  if (value < -c.max) {
    clamped = true;
    return c.min_duty;
  }
  const float d = mid + value / c.max * 0.5f * (c.max_duty - c.min_duty);
  return d < c.min_duty ? c.min_duty : (d > c.max_duty ? c.max_duty : d);
}

/// Inverse of escon_duty() (what the ESCON reads from a duty; beyond 10..90 % the ESCON
/// would flag an error — here the value saturates). @rt_safe
inline float escon_value(const EsconConfig& c, float duty) noexcept {
  const float mid = 0.5f * (c.min_duty + c.max_duty);
  float d = duty < c.min_duty ? c.min_duty : (duty > c.max_duty ? c.max_duty : duty);
  return (d - mid) / (0.5f * (c.max_duty - c.min_duty)) * c.max;
}

/// ESCON adapter: PWM set value, enable output, ready input. Non-copyable; pins not owned.
class Escon {
 public:
  /// Uses `pwm` (DigIN1), `enable` (DigIN2 as enable) and `ready` (DigOUT as ready).
  Escon(PwmOut& pwm, DigitalOut& enable, DigitalIn& ready) noexcept
      : pwm_(pwm), enable_(enable), ready_(ready) {}
  Escon(const Escon&) = delete;
  Escon& operator=(const Escon&) = delete;
  ~Escon() { close(); }

  /// Validates `cfg`, starts the PWM at the zero duty with the drive disabled.
  Status open(const EsconConfig& cfg) noexcept {
    const Status v = cfg.validate();
    if (!v.ok()) return v;
    cfg_ = cfg;
    Status s = enable_.set(!cfg_.enable_active_high);
    if (!s.ok()) return s;
    s = pwm_.open(cfg_.frequency);
    if (!s.ok()) return s;
    open_ = true;
    return write(0.0f, 0);
  }
  /// Disables the drive and stops the PWM (idempotent).
  void close() noexcept {
    if (!open_) return;
    enable_.set(!cfg_.enable_active_high);
    pwm_.close();
    open_ = false;
  }
  /// Enables (true) or disables the drive.
  Status enable(bool on) noexcept {
    if (!open_) return Status::failure(Code::kNotOpen, "escon: not open");
    return enable_.set(on == cfg_.enable_active_high);
  }
  /// Writes set value `value` [rad/s or A] at `now`. Out of range or NaN: clamped (NaN -> 0),
  /// the duty stays within 10..90 %, and kInvalidArgument names the value. @rt_safe
  Status write(float value, Tick now) noexcept {
    if (!open_) return Status::failure(Code::kNotOpen, "escon: not open");
    bool clamped = false;
    duty_ = escon_duty(cfg_, value, clamped);
    clamped_ = clamped;
    const Status s = pwm_.set_duty(duty_);
    if (!s.ok()) return s;
    written_at_ = now;
    if (!clamped) return Status::success();
    return ascii::make_status(Code::kInvalidArgument, [&](ascii::TextBuilder& b) {
      b.str("escon: set value ").num(value, 3).str(" outside [-").num(cfg_.max, 3).str(", ");
      b.num(cfg_.max, 3).str("], duty clamped to ").num(duty_, 4);
    });
  }
  /// Reads the ready line (true = ready, polarity applied). @rt_safe
  Status ready(bool& is_ready) noexcept {
    bool level = false;
    const Status s = ready_.get(level);
    if (!s.ok()) return s;
    is_ready = level == cfg_.ready_active_high;
    return Status::success();
  }
  /// True when the last write() clamped.
  bool clamped() const noexcept { return clamped_; }
  /// Duty of the last write().
  float duty() const noexcept { return duty_; }
  /// The time by which the last set value is surely in effect [us].
  Tick effective_by() const noexcept { return written_at_ + kEsconInputSwitchingDelay; }

 private:
  PwmOut& pwm_;
  DigitalOut& enable_;
  DigitalIn& ready_;
  EsconConfig cfg_{};
  bool open_ = false;
  bool clamped_ = false;
  float duty_ = 0.5f;
  Tick written_at_ = 0;
};

}  // namespace dualmotor::hw
