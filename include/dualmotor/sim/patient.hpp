// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The patient: a body of mass m whose centre of mass either follows an imposed trajectory
/// (assisted: the legs are a motion source) or moves freely under gravity, the strap and a
/// floor/chair contact (fall, transfer).

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/validation.hpp"

namespace dualmotor::sim {

/// One knot of an imposed centre-of-mass trajectory.
/// @ingroup sim
struct TrajectoryKnot {
  double t = 0.0;  ///< time [s]
  double y = 0.0;  ///< centre-of-mass height [m]
  double v = 0.0;  ///< vertical speed [m/s]
};

/// Imposed centre-of-mass height y(t): piecewise cubic Hermite through knots (t, y, v), a
/// fixed-capacity array (no heap, no callbacks). Before the first knot the first position is
/// held, after the last one the last position, both with zero speed (so start and end on knots
/// with v = 0, or the speed jumps there).
/// @ingroup sim
class Trajectory {
 public:
  static constexpr std::size_t kCapacity = 512;  ///< maximum number of knots

  /// Removes every knot.
  void clear() noexcept { n_ = 0; }
  /// Appends a knot; times must increase strictly. @return false (nothing added) when full,
  /// non-finite or not after the previous knot.
  bool add(double t, double y, double v = 0.0) noexcept {
    if (n_ >= kCapacity || !std::isfinite(t) || !std::isfinite(y) || !std::isfinite(v)) {
      return false;
    }
    if (n_ > 0 && !(t > k_[n_ - 1].t)) return false;
    k_[n_++] = TrajectoryKnot{t, y, v};
    return true;
  }
  /// Number of knots.
  std::size_t size() const noexcept { return n_; }
  /// Knot `i` (precondition i < size()).
  const TrajectoryKnot& operator[](std::size_t i) const noexcept { return k_[i]; }
  /// Time of the last knot [s] (0 when empty).
  double end_time() const noexcept { return n_ > 0 ? k_[n_ - 1].t : 0.0; }

  /// Position, speed and acceleration at time `t` (all 0 when empty). @rt_safe
  void evaluate(double t, double& y, double& v, double& a) const noexcept {
    if (n_ == 0) {
      y = v = a = 0.0;
      return;
    }
    if (t <= k_[0].t || n_ == 1) {
      y = k_[0].y;
      v = a = 0.0;
      return;
    }
    if (t >= k_[n_ - 1].t) {
      y = k_[n_ - 1].y;
      v = a = 0.0;
      return;
    }
    // Binary search for the segment [lo, lo + 1] containing t.
    std::size_t lo = 0, hi = n_ - 1;
    while (hi - lo > 1) {
      const std::size_t mid = (lo + hi) / 2;
      if (k_[mid].t <= t) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    const TrajectoryKnot& p = k_[lo];
    const TrajectoryKnot& q = k_[hi];
    const double h = q.t - p.t;
    const double s = (t - p.t) / h;
    const double s2 = s * s, s3 = s2 * s;
    // Cubic Hermite basis and its derivatives with respect to s.
    const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s;
    const double h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
    const double d00 = 6 * s2 - 6 * s, d10 = 3 * s2 - 4 * s + 1;
    const double d01 = -6 * s2 + 6 * s, d11 = 3 * s2 - 2 * s;
    const double e00 = 12 * s - 6, e10 = 6 * s - 4, e01 = -12 * s + 6, e11 = 6 * s - 2;
    y = h00 * p.y + h10 * h * p.v + h01 * q.y + h11 * h * q.v;
    v = (d00 * p.y + d10 * h * p.v + d01 * q.y + d11 * h * q.v) / h;
    a = (e00 * p.y + e10 * h * p.v + e01 * q.y + e11 * h * q.v) / (h * h);
  }

 private:
  std::array<TrajectoryKnot, kCapacity> k_{};
  std::size_t n_ = 0;
};

/// How the patient's centre of mass moves.
/// @ingroup sim
enum class PatientMode : int {
  kImposed = 0,  ///< follows the trajectory; the strap force does not change y (assistance)
  kFree = 1,     ///< free body: `m y'' = -m g + T_strap + contact + residual leg support`
};

/// Patient parameters.
/// @ingroup sim
struct PatientConfig {
  double mass = 70.0;                                ///< body mass m [kg]
  PatientMode initial_mode = PatientMode::kImposed;  ///< mode at t = 0
  double initial_height = 1.0;  ///< y at t = 0 in free mode (imposed: from the trajectory) [m]
  double fall_time = std::numeric_limits<double>::infinity();  ///< legs give way at [s]
  double residual_support = 0.0;        ///< leg force at the fall instant / body weight [-]
  double residual_time_constant = 0.2;  ///< decay time of that residual support [s]
  bool contact_enabled = true;          ///< floor/chair contact active
  double contact_height = 0.5;          ///< centre-of-mass height at which contact starts [m]
  double contact_stiffness = 3e4;       ///< unilateral contact stiffness [N/m]
  double contact_damping = 2000.0;      ///< contact damping (only while in contact) [N s/m]
  double g = kGravity<double>;          ///< gravitational acceleration [m/s^2]

  /// Appends every invalid field.
  void validate(Validation& v, const char* section) const noexcept {
    v.positive(section, "mass", mass);
    v.finite(section, "initial_height", initial_height);
    if (!(std::isinf(fall_time) && fall_time > 0)) {
      v.non_negative(section, "fall_time", fall_time, "or +inf for no fall");
    }
    v.range(section, "residual_support", residual_support, 0.0, 1.0);
    v.positive(section, "residual_time_constant", residual_time_constant);
    v.finite(section, "contact_height", contact_height);
    v.non_negative(section, "contact_stiffness", contact_stiffness);
    v.non_negative(section, "contact_damping", contact_damping);
    v.range(section, "g", g, 0.0, 100.0);
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("mass", &PatientConfig::mass, "kg", "body mass m");
    v("initial_mode", &PatientConfig::initial_mode, "-", "mode at t = 0");
    v("initial_height", &PatientConfig::initial_height, "m",
      "y at t = 0 in free mode (imposed: from the trajectory)");
    v("fall_time", &PatientConfig::fall_time, "s", "legs give way at");
    v("residual_support", &PatientConfig::residual_support, "-",
      "leg force at the fall instant / body weight");
    v("residual_time_constant", &PatientConfig::residual_time_constant, "s",
      "decay time of that residual support");
    v("contact_enabled", &PatientConfig::contact_enabled, "-", "floor/chair contact active");
    v("contact_height", &PatientConfig::contact_height, "m",
      "centre-of-mass height at which contact starts");
    v("contact_stiffness", &PatientConfig::contact_stiffness, "N/m",
      "unilateral contact stiffness");
    v("contact_damping", &PatientConfig::contact_damping, "N s/m",
      "contact damping (only while in contact)");
    v("g", &PatientConfig::g, "m/s^2", "gravitational acceleration");
  }
};

/// The patient body: state and one integration step (semi-implicit Euler, like the plant).
/// @ingroup sim
class Patient {
 public:
  Patient() = default;
  /// Takes the parameters and the imposed trajectory (copied; may be empty in free mode).
  Patient(const PatientConfig& cfg, const Trajectory& traj) noexcept : cfg_(cfg), traj_(traj) {
    reset();
  }

  /// Back to t = 0: the initial mode, the trajectory's start (imposed) or initial_height (free).
  void reset() noexcept {
    mode_ = cfg_.initial_mode;
    fallen_ = false;
    fall_instant_ = 0.0;
    leg_force0_ = 0.0;
    contact_force_ = leg_force_ = 0.0;
    if (mode_ == PatientMode::kImposed) {
      double a = 0.0;
      traj_.evaluate(0.0, y_, yd_, a);
    } else {
      y_ = cfg_.initial_height;
      yd_ = 0.0;
    }
  }

  /// Advances from `t` to `t + dt` with strap tension `strap` [N] acting upward on the body.
  /// Imposed mode switches to free at `fall_time` (the speed is continuous). @rt_safe
  void step(double t, double dt, double strap) noexcept {
    if (mode_ == PatientMode::kImposed && t >= cfg_.fall_time) {
      release(t);
    }
    if (mode_ == PatientMode::kImposed) {
      double a = 0.0;
      traj_.evaluate(t + dt, y_, yd_, a);
      contact_force_ = 0.0;
      leg_force_ = cfg_.mass * (cfg_.g + a) - strap;  // what the legs carry
      return;
    }
    contact_force_ = contact_force(y_, yd_);
    leg_force_ =
        fallen_ ? leg_force0_ * std::exp(-(t - fall_instant_) / cfg_.residual_time_constant) : 0.0;
    const double acc = (strap + contact_force_ + leg_force_) / cfg_.mass - cfg_.g;
    yd_ += dt * acc;
    y_ += dt * yd_;
  }

  /// The legs give way now (imposed -> free), at time `t` [s]. @rt_safe
  void release(double t) noexcept {
    if (mode_ == PatientMode::kFree) return;
    mode_ = PatientMode::kFree;
    fallen_ = true;
    fall_instant_ = t;
    leg_force0_ = cfg_.residual_support * cfg_.mass * cfg_.g;
  }

  /// Unilateral contact force at height `y`, speed `yd` (>= 0, upward) [N]. @rt_safe
  double contact_force(double y, double yd) const noexcept {
    if (!cfg_.contact_enabled || y >= cfg_.contact_height) return 0.0;
    const double f = cfg_.contact_stiffness * (cfg_.contact_height - y) - cfg_.contact_damping * yd;
    return f > 0.0 ? f : 0.0;
  }
  /// Elastic energy stored in the contact spring [J]. @rt_safe
  double contact_energy() const noexcept {
    if (!cfg_.contact_enabled || y_ >= cfg_.contact_height) return 0.0;
    const double d = cfg_.contact_height - y_;
    return 0.5 * cfg_.contact_stiffness * d * d;
  }
  /// Kinetic plus gravitational energy `m yd^2 / 2 + m g y` [J]. @rt_safe
  double mechanical_energy() const noexcept {
    return 0.5 * cfg_.mass * yd_ * yd_ + cfg_.mass * cfg_.g * y_;
  }

  double y() const noexcept { return y_; }                        ///< centre-of-mass height [m]
  double yd() const noexcept { return yd_; }                      ///< centre-of-mass speed [m/s]
  PatientMode mode() const noexcept { return mode_; }             ///< current mode
  bool fallen() const noexcept { return fallen_; }                ///< true after the legs gave way
  double fall_instant() const noexcept { return fall_instant_; }  ///< when they did [s]
  double last_contact_force() const noexcept { return contact_force_; }  ///< last step's [N]
  /// Last step's leg force: imposed mode, what the legs carry `m (g + a) - T`; free mode, the
  /// decaying residual support [N].
  double last_leg_force() const noexcept { return leg_force_; }
  const PatientConfig& config() const noexcept { return cfg_; }    ///< parameters
  const Trajectory& trajectory() const noexcept { return traj_; }  ///< imposed trajectory
  /// Sets the free-body state directly (tests, scenario set-up); switches to free mode.
  void set_free_state(double y, double yd) noexcept {
    mode_ = PatientMode::kFree;
    y_ = y;
    yd_ = yd;
  }

 private:
  PatientConfig cfg_{};
  Trajectory traj_{};
  PatientMode mode_ = PatientMode::kImposed;
  bool fallen_ = false;
  double fall_instant_ = 0.0;
  double leg_force0_ = 0.0;
  double y_ = 0.0;
  double yd_ = 0.0;
  double contact_force_ = 0.0;
  double leg_force_ = 0.0;
};

}  // namespace dualmotor::sim
