// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Brake actuation: servo pulse mapping, the linear angle -> brake-torque calibration and its
/// least-squares fit, and a rate-limited estimate of where the servo actually is.
///
/// The prototype's caliper is driven by a DS3235SG hobby servo through a spring (series-elastic
/// actuation, paper §III.B): the servo angle roughly sets the clamping force, and the paper fits
/// the brake force as a linear function of the angle from load-cell data. Below the contact angle
/// the pads do not touch the disk (zero torque); above it `tau_B = k (angle - angle_contact)` up
/// to `angle_max`, the fully closed position. `angle_open` is below contact (clearance).

#include <cmath>
#include <cstddef>

#include "dualmotor/core/params.hpp"
#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/validation.hpp"

namespace dualmotor {

/// A pulse-width servo (the prototype's DS3235SG: 500-2500 us over 270 deg).
///
/// Assumptions (datasheet class values, docs/lift_controller.md): the pulse maps linearly onto
/// [0, angle_range]; no-load speed 0.13 s per 60 deg at 6.8 V, i.e. about 8.06 rad/s. Under the
/// spring's load the real servo is slower; `max_speed` is the value the controller assumes.
template <typename S = double>
struct ServoParams {
  S pulse_min_us = S(500);      ///< pulse width at angle 0 [us]
  S pulse_max_us = S(2500);     ///< pulse width at angle_range [us]
  S angle_range = S(4.712389);  ///< mechanical range, 270 deg [rad]
  S max_speed = S(8.055);       ///< slew rate the controller assumes, 60 deg / 0.13 s [rad/s]
  S delay = S(0.02);            ///< dead time from a command to the start of motion [s]
                                ///< (frame period + the servo's own latency; measure it)

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "pulse_min_us", pulse_min_us, 0.0, 1e4, true, false);
    v.range(section, "pulse_max_us", pulse_max_us, pulse_min_us, 1e4, true, false,
            "must exceed pulse_min_us");
    v.range(section, "angle_range", angle_range, 0.0, 6.2831853, true, false);
    v.range(section, "max_speed", max_speed, 0.0, 1000.0, true, false);
    v.range(section, "delay", delay, 0.0, 2.0);
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("pulse_min_us", &ServoParams::pulse_min_us, "us", "pulse width at angle 0");
    v("pulse_max_us", &ServoParams::pulse_max_us, "us", "pulse width at angle_range");
    v("angle_range", &ServoParams::angle_range, "rad", "mechanical range, 270 deg");
    v("max_speed", &ServoParams::max_speed, "rad/s",
      "slew rate the controller assumes, 60 deg / 0.13 s");
    v("delay", &ServoParams::delay, "s",
      "dead time from a command to the start of motion (frame period + the servo's own latency; "
      "measure it)");
  }
};

/// A servo pulse width and whether the requested angle had to be limited to reach it.
template <typename S = double>
struct ServoPulse {
  S pulse_us = S(0);     ///< pulse width to send [us], within [pulse_min_us, pulse_max_us]
  bool limited = false;  ///< true when the requested angle was outside [0, angle_range] or NaN

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("pulse_us", &ServoPulse::pulse_us, "us",
      "pulse width to send, within [pulse_min_us, pulse_max_us]");
    v("limited", &ServoPulse::limited, "-",
      "true when the requested angle was outside [0, angle_range] or NaN");
  }
};

/// Result of the inverse calibration map `angle_for(tau_B)`.
template <typename S = double>
struct BrakeAngle {
  S angle = S(0);          ///< servo angle to command [rad], within [angle_open, angle_max]
  bool saturated = false;  ///< true when tau_B exceeded the capacity (angle_max commanded)
  bool invalid = false;    ///< true when tau_B was NaN (angle_max commanded: fail closed)

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("angle", &BrakeAngle::angle, "rad", "servo angle to command, within [angle_open, angle_max]");
    v("saturated", &BrakeAngle::saturated, "-",
      "true when tau_B exceeded the capacity (angle_max commanded)");
    v("invalid", &BrakeAngle::invalid, "-",
      "true when tau_B was NaN (angle_max commanded: fail closed)");
  }
};

/// Linear brake calibration `tau_B = k (angle - angle_contact)` on [angle_contact, angle_max].
///
/// Validity range of the fit: angles in [angle_contact, angle_max]; below contact the torque is
/// zero, above angle_max the servo is never commanded (torque_at() holds the angle_max value).
/// The torque is the kinetic (slipping) torque; the static capacity is BrakeParams::static_ratio
/// times this. @see paper §III.B (linear fit of the servo angle vs. brake force)
template <typename S = double>
struct BrakeCalibration {
  S k = S(3.333);            ///< slope of the fit [N m/rad]
  S angle_open = S(0.3);     ///< fully open: pads clear of the disk, ~17 deg [rad]
  S angle_contact = S(0.6);  ///< pads touch the disk, zero torque, ~34 deg [rad]
  S angle_max = S(2.4);      ///< fully closed, ~138 deg [rad]
  ServoParams<S> servo{};    ///< the servo that drives the caliper

  /// Defaults for an actuator: the angles above (the prototype's caliper geometry, the same
  /// nominal angles as the simulated brake), `k` chosen so that angle_max gives exactly
  /// `brake.max_torque` (the prototype's 6.0 N m, i.e. 2700 N at the strap). An identified
  /// calibration (docs/identification.md) replaces these on a real or simulated lift.
  static BrakeCalibration for_brake(const BrakeParams<S>& brake) noexcept {
    BrakeCalibration c;
    c.k = brake.max_torque / (c.angle_max - c.angle_contact);
    return c;
  }

  /// Every invalid field, each naming the field, its value and the valid range.
  Validation validate() const noexcept {
    Validation v;
    validate(v, "brake");
    return v;
  }
  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "k", k, 0.0, 1e4, true, false);
    v.range(section, "angle_open", angle_open, 0.0, angle_contact, false, true,
            "must lie in [0, angle_contact)");
    v.range(section, "angle_contact", angle_contact, angle_open, angle_max, true, true,
            "must lie between angle_open and angle_max");
    v.range(section, "angle_max", angle_max, angle_contact, servo.angle_range, true, false,
            "must lie in (angle_contact, servo.angle_range]");
    servo.validate(v, section);
  }

  /// Kinetic brake torque at `angle_max` [N m].
  S max_torque() const noexcept { return k * (angle_max - angle_contact); }

  /// Brake torque of the fit at servo angle `angle` [N m]: 0 below contact, held at the
  /// angle_max value above it. @rt_safe
  S torque_at(S angle) const noexcept {
    if (!(angle > angle_contact)) return S(0);  // also NaN
    const S a = angle < angle_max ? angle : angle_max;
    return k * (a - angle_contact);
  }

  /// Servo angle for a brake torque `tau_B` [N m] (inverse of torque_at()).
  ///
  /// `tau_B <= 0` gives angle_open (brake released, not merely touching); `tau_B` above
  /// max_torque() gives angle_max with `saturated`; NaN gives angle_max with `invalid` (fail
  /// closed). @rt_safe
  BrakeAngle<S> angle_for(S tau_B) const noexcept {
    BrakeAngle<S> out;
    if (std::isnan(tau_B)) {
      out.angle = angle_max;
      out.invalid = true;
      return out;
    }
    if (tau_B <= S(0)) {
      out.angle = angle_open;
      return out;
    }
    const S a = angle_contact + tau_B / k;
    if (a >= angle_max) {
      out.angle = angle_max;
      out.saturated = a > angle_max;
      return out;
    }
    out.angle = a;
    return out;
  }

  /// Pulse width for servo angle `angle` [rad], limited to the servo's range. @rt_safe
  ServoPulse<S> pulse_for(S angle) const noexcept {
    ServoPulse<S> p;
    const S a = clamp(angle, S(0), servo.angle_range);
    p.limited = !(angle >= S(0) && angle <= servo.angle_range);
    p.pulse_us =
        servo.pulse_min_us + (servo.pulse_max_us - servo.pulse_min_us) * a / servo.angle_range;
    return p;
  }

  /// Servo angle of pulse width `pulse_us` [rad]; the pulse is limited to its range first.
  /// @rt_safe
  S angle_for_pulse(S pulse_us) const noexcept {
    const S p = clamp(pulse_us, servo.pulse_min_us, servo.pulse_max_us);
    return (p - servo.pulse_min_us) * servo.angle_range / (servo.pulse_max_us - servo.pulse_min_us);
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("k", &BrakeCalibration::k, "N m/rad", "slope of the fit");
    v("angle_open", &BrakeCalibration::angle_open, "rad",
      "fully open: pads clear of the disk, ~17 deg");
    v("angle_contact", &BrakeCalibration::angle_contact, "rad",
      "pads touch the disk, zero torque, ~34 deg");
    v("angle_max", &BrakeCalibration::angle_max, "rad", "fully closed, ~138 deg");
    v("servo", &BrakeCalibration::servo, "-", "the servo that drives the caliper");
  }
};

/// Result of fit_brake_calibration().
template <typename S = double>
struct BrakeFit {
  S k = S(0);              ///< fitted slope [N m/rad]
  S angle_contact = S(0);  ///< fitted contact angle, where the line crosses zero torque [rad]
  S rms_residual = S(0);   ///< RMS of the torque residuals of the samples used [N m]
  std::size_t used = 0;    ///< number of samples used (those with torque > min_torque)
  bool ok = false;         ///< false when fewer than 2 usable samples, a degenerate spread of
                           ///< angles, a non-positive slope or non-finite data

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("k", &BrakeFit::k, "N m/rad", "fitted slope");
    v("angle_contact", &BrakeFit::angle_contact, "rad",
      "fitted contact angle, where the line crosses zero torque");
    v("rms_residual", &BrakeFit::rms_residual, "N m",
      "RMS of the torque residuals of the samples used");
    v("used", &BrakeFit::used, "-", "number of samples used (those with torque > min_torque)");
    v("ok", &BrakeFit::ok, "-",
      "false when fewer than 2 usable samples, a degenerate spread of angles, a non-positive slope "
      "or non-finite data");
  }
};

/// Least-squares fit of `tau = k (angle - angle_contact)` to a calibration sweep (angles and
/// measured brake torques, e.g. strap force * r / R2 from the load cell with the disk slipping).
///
/// Only samples with `torque > min_torque` are used (below contact the torque is zero and does
/// not belong to the line); non-finite samples are skipped. Computed in double precision.
/// Not for a control path (O(n)), but allocation-free and noexcept.
template <typename S>
BrakeFit<S> fit_brake_calibration(const S* angles, const S* torques, std::size_t n,
                                  S min_torque = S(1e-3)) noexcept {
  BrakeFit<S> f;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  std::size_t m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = static_cast<double>(angles[i]);
    const double y = static_cast<double>(torques[i]);
    if (!std::isfinite(x) || !std::isfinite(y) || !(y > static_cast<double>(min_torque))) continue;
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
    ++m;
  }
  f.used = m;
  if (m < 2) return f;
  const double md = static_cast<double>(m);
  const double mean_x = sx / md, mean_y = sy / md;
  const double vxx = sxx / md - mean_x * mean_x;
  const double vxy = sxy / md - mean_x * mean_y;
  if (!(vxx > 1e-12 * (mean_x * mean_x + 1e-12))) return f;
  const double slope = vxy / vxx;
  const double intercept = mean_y - slope * mean_x;
  if (!(slope > 0) || !std::isfinite(slope) || !std::isfinite(intercept)) return f;
  double ss = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = static_cast<double>(angles[i]);
    const double y = static_cast<double>(torques[i]);
    if (!std::isfinite(x) || !std::isfinite(y) || !(y > static_cast<double>(min_torque))) continue;
    const double e = y - (slope * x + intercept);
    ss += e * e;
  }
  f.k = static_cast<S>(slope);
  f.angle_contact = static_cast<S>(-intercept / slope);
  f.rms_residual = static_cast<S>(std::sqrt(ss / md));
  f.ok = true;
  return f;
}

/// Where the servo is, estimated from the commands: the commanded angle reached at the servo's
/// assumed slew rate (no position feedback on a hobby servo). Used to sequence mode changes
/// ("the brake is closed" = the estimate reached angle_max).
template <typename S = double>
class ServoTracker {
 public:
  /// Starts at `angle` [rad] with slew rate `max_speed` [rad/s] (> 0).
  explicit ServoTracker(S angle = S(0), S max_speed = S(8.055)) noexcept
      : angle_(angle), speed_(max_speed) {}
  /// Sets the estimate to `angle` [rad] (e.g. the angle commanded at power-up).
  void reset(S angle) noexcept { angle_ = angle; }
  /// Sets the assumed slew rate [rad/s].
  void set_speed(S max_speed) noexcept { speed_ = max_speed; }
  /// Advances the estimate towards `command` [rad] over `dt` [s]; returns the estimate.
  /// A non-finite command or dt leaves the estimate unchanged. @rt_safe
  S step(S command, S dt) noexcept {
    if (!is_finite(command) || !is_finite(dt)) return angle_;
    return advance(command, dt);
  }
  /// step() for a `command` and a `dt` the caller knows to be finite (no finiteness tests;
  /// the lift controller's output stage guarantees its command). @rt_safe
  S advance(S command, S dt) noexcept {
    if (!(dt > S(0))) return angle_;
    const S max_move = speed_ * dt;
    const S d = command - angle_;
    angle_ = d > max_move ? angle_ + max_move : (d < -max_move ? angle_ - max_move : command);
    return angle_;
  }
  /// Current estimate [rad].
  S angle() const noexcept { return angle_; }

 private:
  S angle_;
  S speed_;
};

}  // namespace dualmotor
