// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The brake actuator: a hobby servo (transport delay, rate limit, angle range) pushing the
/// caliper through a preloaded spring, and the true servo-angle -> brake-torque map.

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "dualmotor/core/validation.hpp"

namespace dualmotor::sim {

/// Servo and caliper parameters. The torque map is monotone but not linear:
///
///     u = (angle - contact_angle) / (full_angle - contact_angle),  clipped to [0, 1]
///     tau_k(angle) = max_torque [ p min(u / u_p, 1) + (1 - p) (u + kappa u^2) / (1 + kappa) ]
///
/// (`p` = preload_fraction, `u_p` = preload_span, `kappa` = progressive): once the pads touch, the
/// linkage is rigid until the spring's preload is reached, then the spring's slightly
/// progressive rate takes over. No hysteresis. The static capacity is `static_ratio tau_k`.
/// @ingroup sim
struct BrakeServoConfig {
  double max_torque = 2.9;              ///< kinetic torque at full_angle and beyond [N m]
  double static_ratio = 1.15;           ///< static / kinetic capacity [-] (>= 1)
  double contact_angle = 0.6;           ///< servo angle at which the pads touch [rad]
  double full_angle = 2.4;              ///< servo angle giving max_torque [rad]
  double preload_fraction = 0.08;       ///< p: torque fraction reached at the preload [-]
  double preload_span = 0.03;           ///< u_p: normalised travel to reach the preload [-]
  double progressive = 0.35;            ///< kappa: progressive stiffness factor [-]
  double angle_min = 0.0;               ///< servo travel, lower end [rad]
  double angle_max = 3.14159265358979;  ///< servo travel, upper end [rad] (180 deg servo)
  double rate_limit = 8.0;              ///< servo slew rate [rad/s] (DS3235SG ~0.13 s/60 deg)
  double delay = 0.02;                  ///< transport delay command -> servo motion [s]
  bool normally_closed = false;  ///< true: spring-applied (closes without power); false: opens
  double initial_angle = 0.0;    ///< servo angle at t = 0 [rad]

  /// Appends every invalid field.
  void validate(Validation& v, const char* section) const noexcept {
    v.positive(section, "max_torque", max_torque);
    v.range(section, "static_ratio", static_ratio, 1.0, 3.0);
    v.finite(section, "contact_angle", contact_angle);
    v.range(section, "full_angle", full_angle, contact_angle, 6.2831853, true, false,
            "must be > contact_angle");
    v.range(section, "preload_fraction", preload_fraction, 0.0, 1.0, false, true);
    v.range(section, "preload_span", preload_span, 0.0, 1.0, true, false);
    v.range(section, "progressive", progressive, 0.0, 10.0);
    v.finite(section, "angle_min", angle_min);
    v.range(section, "angle_max", angle_max, angle_min, 6.2831853, true, false,
            "must be > angle_min");
    v.positive(section, "rate_limit", rate_limit);
    v.range(section, "delay", delay, 0.0, 1.0);
    v.range(section, "initial_angle", initial_angle, angle_min, angle_max);
  }

  /// True kinetic brake torque at servo angle `angle` [N m] (>= 0, monotone). @rt_safe
  double torque_at(double angle) const noexcept {
    double u = (angle - contact_angle) / (full_angle - contact_angle);
    if (!(u > 0.0)) return 0.0;
    if (u > 1.0) u = 1.0;
    const double pre = preload_fraction * (u < preload_span ? u / preload_span : 1.0);
    const double spring =
        (1.0 - preload_fraction) * (u + progressive * u * u) / (1.0 + progressive);
    return max_torque * (pre + spring);
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("max_torque", &BrakeServoConfig::max_torque, "N m",
      "kinetic torque at full_angle and beyond");
    v("static_ratio", &BrakeServoConfig::static_ratio, "-", "static / kinetic capacity (>= 1)");
    v("contact_angle", &BrakeServoConfig::contact_angle, "rad",
      "servo angle at which the pads touch");
    v("full_angle", &BrakeServoConfig::full_angle, "rad", "servo angle giving max_torque");
    v("preload_fraction", &BrakeServoConfig::preload_fraction, "-",
      "p: torque fraction reached at the preload");
    v("preload_span", &BrakeServoConfig::preload_span, "-",
      "u_p: normalised travel to reach the preload");
    v("progressive", &BrakeServoConfig::progressive, "-", "kappa: progressive stiffness factor");
    v("angle_min", &BrakeServoConfig::angle_min, "rad", "servo travel, lower end");
    v("angle_max", &BrakeServoConfig::angle_max, "rad", "servo travel, upper end (180 deg servo)");
    v("rate_limit", &BrakeServoConfig::rate_limit, "rad/s",
      "servo slew rate (DS3235SG ~0.13 s/60 deg)");
    v("delay", &BrakeServoConfig::delay, "s", "transport delay command -> servo motion");
    v("normally_closed", &BrakeServoConfig::normally_closed, "-",
      "true: spring-applied (closes without power); false: opens");
    v("initial_angle", &BrakeServoConfig::initial_angle, "rad", "servo angle at t = 0");
  }
};

/// EM1's spring-applied holding brake (optional; the prototype has none): a motor holding brake
/// wired to the EM1 driver's brake output, released only while that driver is powered and
/// enabled. From the moment the driver goes off (power loss, disable, not ready, its bridge off)
/// it takes `engage_time` to engage (the armature's release), then acts on EM1's shaft as a
/// friction brake: it holds (w1 = 0) while the torque needed is within `holding_torque`, and
/// slips at `kinetic_ratio * holding_torque` against the motion otherwise (plant.hpp). It is
/// released again the moment the driver is back on. Its rotor inertia is neglected.
/// @ingroup sim
struct HoldingBrakeConfig {
  bool enabled = false;         ///< fitted (false: the HF line is free with EM1's driver off)
  double holding_torque = 0.4;  ///< static (holding) torque at EM1's shaft [N m]
  double kinetic_ratio = 0.8;   ///< slipping / holding torque [-]
  double engage_time = 0.02;    ///< driver off -> brake engaged [s]

  /// Appends every invalid field (checked whether fitted or not).
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "holding_torque", holding_torque, 0.0, 20.0, true, false,
            "a holding brake on EM1's shaft: > 0, at most 20 N m");
    v.range(section, "kinetic_ratio", kinetic_ratio, 0.0, 1.0, true, false,
            "slipping torque / holding torque, in (0, 1]");
    v.range(section, "engage_time", engage_time, 0.0, 1.0);
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("enabled", &HoldingBrakeConfig::enabled, "-",
      "fitted (false: the HF line is free with EM1's driver off)");
    v("holding_torque", &HoldingBrakeConfig::holding_torque, "N m",
      "static (holding) torque at EM1's shaft");
    v("kinetic_ratio", &HoldingBrakeConfig::kinetic_ratio, "-", "slipping / holding torque");
    v("engage_time", &HoldingBrakeConfig::engage_time, "s", "driver off -> brake engaged");
  }
};

/// Servo state: delayed command, rate-limited motion, the resulting brake capacity.
/// @ingroup sim
class BrakeServo {
 public:
  static constexpr std::size_t kDelaySlots = 256;  ///< commands remembered for the delay line

  BrakeServo() = default;
  /// Uses `cfg` (which should pass its validate()).
  explicit BrakeServo(const BrakeServoConfig& cfg) noexcept : cfg_(cfg) { reset(); }

  /// Servo at initial_angle, no command pending.
  void reset() noexcept {
    angle_ = clamp_angle(cfg_.initial_angle);
    target_ = angle_;
    head_ = 0;
    count_ = 0;
    seq_ = 0;
    found_ = 0;
    have_found_ = false;
    ordered_ = true;
    last_t_ = -std::numeric_limits<double>::infinity();
    last_due_ = -std::numeric_limits<double>::infinity();
  }

  /// A new angle command issued at time `t` [s] (clamped to the travel; NaN ignored). @rt_safe
  void command(double t, double angle) noexcept {
    if (!std::isfinite(angle)) return;
    if (!(t >= last_t_)) ordered_ = false;  // out of order: step() scans every slot
    last_t_ = t;
    slots_[head_] = Slot{t, clamp_angle(angle)};
    head_ = (head_ + 1) % kDelaySlots;
    if (count_ < kDelaySlots) ++count_;
    ++seq_;
  }

  /// Moves the servo over [t, t + dt]; `powered` false freezes it (a limp hobby servo). @rt_safe
  void step(double t, double dt, bool powered) noexcept {
    // Newest command issued at or before t - delay (half a step of tolerance for round-off).
    const double due = t - cfg_.delay + 0.5 * dt;
    // With commands in time order and `due` not decreasing, the commands due form a growing
    // prefix of the sequence, so the newest one due is found by walking forward from the one
    // found last time (O(1) per step). Otherwise (out-of-order input, none found yet, or that
    // one overwritten) scan every slot from the newest.
    const bool incremental = ordered_ && due >= last_due_ && have_found_ && found_ + count_ >= seq_;
    last_due_ = due;
    if (incremental) {
      std::size_t q = found_;
      while (q + 1 < seq_ && slots_[(q + 1) % kDelaySlots].t <= due) ++q;
      if (q != found_) {
        found_ = q;
        target_ = slots_[q % kDelaySlots].angle;
      }
    } else {
      for (std::size_t k = 0; k < count_; ++k) {
        const Slot& s = slots_[(head_ + kDelaySlots - 1 - k) % kDelaySlots];
        if (s.t <= due) {
          target_ = s.angle;
          found_ = seq_ - 1 - k;
          have_found_ = true;
          break;
        }
      }
    }
    if (!powered) return;
    const double max_step = cfg_.rate_limit * dt;
    const double d = target_ - angle_;
    angle_ += d > max_step ? max_step : (d < -max_step ? -max_step : d);
  }

  /// Kinetic (slipping) capacity now [N m]; `powered` false: 0 (normally open) or max. @rt_safe
  double kinetic_capacity(bool powered) const noexcept {
    if (!powered) return cfg_.normally_closed ? cfg_.max_torque : 0.0;
    return cfg_.torque_at(angle_);
  }
  /// Static (holding) capacity now, `static_ratio` times the kinetic one [N m]. @rt_safe
  double static_capacity(bool powered) const noexcept {
    return cfg_.static_ratio * kinetic_capacity(powered);
  }
  double angle() const noexcept { return angle_; }    ///< actual servo angle [rad]
  double target() const noexcept { return target_; }  ///< delayed command being tracked [rad]
  const BrakeServoConfig& config() const noexcept { return cfg_; }  ///< parameters

 private:
  struct Slot {
    double t = 0.0;
    double angle = 0.0;
  };
  double clamp_angle(double a) const noexcept {
    return a < cfg_.angle_min ? cfg_.angle_min : (a > cfg_.angle_max ? cfg_.angle_max : a);
  }
  BrakeServoConfig cfg_{};
  std::array<Slot, kDelaySlots> slots_{};
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  std::size_t seq_ = 0;      // commands received since reset (slot of command q: q % kDelaySlots)
  std::size_t found_ = 0;    // sequence number of the newest command found due
  bool have_found_ = false;  // found_ is valid
  bool ordered_ = true;      // every command so far came in time order
  double last_t_ = -std::numeric_limits<double>::infinity();    // time of the newest command
  double last_due_ = -std::numeric_limits<double>::infinity();  // `due` of the last step
  double angle_ = 0.0;
  double target_ = 0.0;
};

}  // namespace dualmotor::sim
