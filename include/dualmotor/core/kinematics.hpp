// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Kinematics and static force map of the dual-motor differential (paper eqs. (1)-(2)).

#include "dualmotor/core/params.hpp"

namespace dualmotor {

/// Velocity and static-force relations between the motors and the strap.
///
/// - `v0 / r = w1 / R1 + w2 / R2` (eq. kinematic)
/// - `F r = R1 tau1 = R2 (tau2 - tau_B sign(w2))` (static force)
/// - nullspace: motor speeds along `(R1, -R2)` leave v0 unchanged.
/// @ingroup core
template <typename S = double>
struct Kinematics {
  S R1 = S(600);  ///< total ratio EM1 -> drum [-]
  S R2 = S(18);   ///< total ratio EM2 -> drum [-]
  S r = S(0.04);  ///< drum radius [m]

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, docs). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("R1", &Kinematics::R1, "-", "total ratio EM1 -> drum");
    v("R2", &Kinematics::R2, "-", "total ratio EM2 -> drum");
    v("r", &Kinematics::r, "m", "drum radius");
  }

  Kinematics() = default;
  /// Takes the ratios and the radius from the actuator parameters.
  explicit Kinematics(const ActuatorParams<S>& p) noexcept : R1(p.R1), R2(p.R2), r(p.r) {}

  /// Strap speed from both motor speeds [m/s]. @rt_safe
  S output_speed(S w1, S w2) const noexcept { return r * (w1 / R1 + w2 / R2); }
  /// EM2 speed that gives output speed `v0` while EM1 turns at `w1` [rad/s]. @rt_safe
  S w2_from(S v0, S w1) const noexcept { return R2 * (v0 / r - w1 / R1); }
  /// EM1 speed that gives output speed `v0` while EM2 turns at `w2` [rad/s]. @rt_safe
  S w1_from(S v0, S w2) const noexcept { return R1 * (v0 / r - w2 / R2); }
  /// EM1's contribution to the strap speed, `r w1 / R1` [m/s]. @rt_safe
  S em1_contribution(S w1) const noexcept { return r * w1 / R1; }
  /// EM2's contribution to the strap speed, `r w2 / R2` [m/s]. @rt_safe
  S em2_contribution(S w2) const noexcept { return r * w2 / R2; }

  /// Unit-scale nullspace direction in (w1, w2): `(R1, -R2)`; any multiple leaves v0 unchanged.
  void nullspace(S& dw1, S& dw2) const noexcept {
    dw1 = R1;
    dw2 = -R2;
  }
  /// Motor speeds that produce `v0` with EM2 offset by `w2_offset` from its share of `v0`
  /// when EM1 is still: `w2 = R2 v0 / r + w2_offset`, `w1 = -R1 w2_offset / R2`. @rt_safe
  void with_nullspace_offset(S v0, S w2_offset, S& w1, S& w2) const noexcept {
    w2 = R2 * v0 / r + w2_offset;
    w1 = -R1 * w2_offset / R2;
  }

  /// Strap force balanced by EM1's torque alone (brake locked, static) [N]. @rt_safe
  S force_from_tau1(S tau1) const noexcept { return R1 * tau1 / r; }
  /// Strap force balanced by EM2's line, `R2 (tau2 - tau_B sign(w2)) / r` [N]. @rt_safe
  S force_from_tau2(S tau2, S tau_brake, S w2) const noexcept {
    return R2 * (tau2 - tau_brake * sign(w2)) / r;
  }
  /// EM1 torque that holds strap force `F` statically [N m]. @rt_safe
  S tau1_for_force(S F) const noexcept { return F * r / R1; }
  /// EM2 torque that holds strap force `F` statically with the brake open [N m]. @rt_safe
  S tau2_for_force(S F) const noexcept { return F * r / R2; }
};

}  // namespace dualmotor
