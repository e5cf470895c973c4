// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Motor drivers: a current (torque) loop with bandwidth and limits, and EM1's ESCON-style
/// PI velocity loop running at its own rate.

#include <cmath>

#include "dualmotor/core/params.hpp"
#include "dualmotor/core/validation.hpp"

namespace dualmotor::sim {

/// Torque range the driver can apply at motor speed `w` [rad/s]: the current limit
/// (`peak`, >= 0) and the voltage limit `|R i + kt w| <= V`, i.e.
/// `tau in [kt (-V - kt w) / R, kt (V - kt w) / R]`. @rt_safe
inline void torque_limits(const MotorParams<double>& m, double peak, double w, double& lo,
                          double& hi) noexcept {
  lo = -peak;
  hi = peak;
  if (m.resistance > 0.0) {
    const double kt = m.torque_constant;
    const double vhi = kt * (m.supply_voltage - kt * w) / m.resistance;
    const double vlo = kt * (-m.supply_voltage - kt * w) / m.resistance;
    if (vhi < hi) hi = vhi;
    if (vlo > lo) lo = vlo;
    if (hi < lo) hi = lo = 0.5 * (hi + lo);  // beyond the no-load speed: only braking
  }
}

/// A driver's current loop seen as torque: a first-order lag of bandwidth `bandwidth` on the
/// (limited) reference times `torque_gain`, exactly discretised, then the voltage limit at the
/// actual speed.
/// @ingroup sim
struct TorqueLoopConfig {
  double bandwidth = 2000.0;  ///< closed-loop current bandwidth [rad/s]
  double torque_gain = 1.0;   ///< true torque / commanded torque (torque-constant error) [-]

  /// Appends every invalid field.
  void validate(Validation& v, const char* section) const noexcept {
    v.positive(section, "bandwidth", bandwidth);
    v.range(section, "torque_gain", torque_gain, 0.5, 1.5);
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("bandwidth", &TorqueLoopConfig::bandwidth, "rad/s", "closed-loop current bandwidth");
    v("torque_gain", &TorqueLoopConfig::torque_gain, "-",
      "true torque / commanded torque (torque-constant error)");
  }
};

/// State of a torque loop. @ingroup sim
class TorqueLoop {
 public:
  TorqueLoop() = default;
  /// Loop for `motor` (limits: its usable peak torque and voltage line).
  TorqueLoop(const TorqueLoopConfig& cfg, const MotorParams<double>& motor) noexcept
      : cfg_(cfg), motor_(motor) {}
  /// Torque 0.
  void reset() noexcept { tau_ = 0.0; }
  /// Tracks `ref` [N m] at motor speed `w` for `dt`; returns the applied torque. @rt_safe
  double step(double ref, double w, double dt) noexcept {
    double lo = 0.0, hi = 0.0;
    torque_limits(motor_, motor_.usable_peak_torque(), w, lo, hi);
    const double g = cfg_.torque_gain * ref;
    const double r = g < lo ? lo : (g > hi ? hi : g);
    if (dt != dt_) {  // the lag factor of the last dt, cached: no exp() per step
      dt_ = dt;
      lag_ = 1.0 - std::exp(-cfg_.bandwidth * dt);
    }
    tau_ += (r - tau_) * lag_;
    tau_ = tau_ < lo ? lo : (tau_ > hi ? hi : tau_);
    return tau_;
  }
  /// Drops the torque to 0 at once (bridge disabled).
  void disable() noexcept { tau_ = 0.0; }
  double torque() const noexcept { return tau_; }                       ///< applied torque [N m]
  const MotorParams<double>& motor() const noexcept { return motor_; }  ///< motor limits

 private:
  TorqueLoopConfig cfg_{};
  MotorParams<double> motor_{};
  double tau_ = 0.0;
  double dt_ = -1.0;  // dt of the cached lag factor
  double lag_ = 0.0;  // 1 - exp(-bandwidth dt_)
};

/// EM1's driver (ESCON 50/5 class): speed mode = PI velocity loop at `rate`, feeding the torque
/// loop; torque mode = the torque loop alone.
/// @ingroup sim
struct Em1DriverConfig {
  TorqueLoopConfig torque_loop{4000.0, 1.0};  ///< current loop (ESCON: a few kHz)
  double rate = 5000.0;                       ///< velocity-loop update rate [Hz]
  double kp = 4e-3;                           ///< proportional gain [N m s/rad]
  double ki = 0.2;                            ///< integral gain [N m/rad]
  double max_speed = 700.0;                   ///< speed set-points are clamped to +-this [rad/s]

  /// Appends every invalid field.
  void validate(Validation& v, const char* section) const noexcept {
    torque_loop.validate(v, section);
    v.positive(section, "rate", rate);
    v.non_negative(section, "kp", kp);
    v.non_negative(section, "ki", ki);
    v.positive(section, "max_speed", max_speed);
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("torque_loop", &Em1DriverConfig::torque_loop, "-", "current loop (ESCON: a few kHz)");
    v("rate", &Em1DriverConfig::rate, "Hz", "velocity-loop update rate");
    v("kp", &Em1DriverConfig::kp, "N m s/rad", "proportional gain");
    v("ki", &Em1DriverConfig::ki, "N m/rad", "integral gain");
    v("max_speed", &Em1DriverConfig::max_speed, "rad/s", "speed set-points are clamped to +-this");
  }
};

/// State of EM1's driver. @ingroup sim
class Em1Driver {
 public:
  Em1Driver() = default;
  /// Driver for `motor`.
  Em1Driver(const Em1DriverConfig& cfg, const MotorParams<double>& motor) noexcept
      : cfg_(cfg), loop_(cfg.torque_loop, motor) {}
  /// Integrator, timer and torque cleared.
  void reset() noexcept {
    integ_ = 0.0;
    ref_ = 0.0;
    timer_ = 0.0;
    loop_.reset();
  }
  /// One physics step. `velocity_mode`: track `w_set`, else apply `tau_set`; `w` is the
  /// speed the driver measures. @rt_safe
  double step(bool velocity_mode, double w_set, double tau_set, double w, double dt) noexcept {
    if (velocity_mode) {
      timer_ -= dt;
      if (timer_ <= 0.5 * dt) {
        timer_ += 1.0 / cfg_.rate;
        const double ws = w_set < -cfg_.max_speed
                              ? -cfg_.max_speed
                              : (w_set > cfg_.max_speed ? cfg_.max_speed : w_set);
        const double e = ws - w;
        double lo = 0.0, hi = 0.0;
        torque_limits(loop_.motor(), loop_.motor().usable_peak_torque(), w, lo, hi);
        const double trial = integ_ + cfg_.ki * e / cfg_.rate;
        const double u = cfg_.kp * e + trial;
        // Conditional integration (anti-windup): keep integrating only while not pushing
        // further into a limit.
        if ((u < hi || e < 0.0) && (u > lo || e > 0.0)) integ_ = trial;
        const double out = cfg_.kp * e + integ_;
        ref_ = out < lo ? lo : (out > hi ? hi : out);
      }
    } else {
      integ_ = loop_.torque();  // bumpless return to speed mode
      timer_ = 0.0;
      ref_ = tau_set;
    }
    return loop_.step(ref_, w, dt);
  }
  /// Bridge disabled: torque 0, integrator cleared.
  void disable() noexcept {
    integ_ = 0.0;
    ref_ = 0.0;
    loop_.disable();
  }
  double torque() const noexcept { return loop_.torque(); }  ///< applied torque [N m]
  double reference() const noexcept { return ref_; }         ///< torque reference of the PI [N m]

 private:
  Em1DriverConfig cfg_{};
  TorqueLoop loop_{};
  double integ_ = 0.0;
  double ref_ = 0.0;
  double timer_ = 0.0;
};

}  // namespace dualmotor::sim
