// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// 2-DOF dynamics of the dual-motor actuator (paper §III.C, with the D-matrix typo fixed).

#include <Eigen/Core>
#include <Eigen/LU>

#include "dualmotor/core/kinematics.hpp"

namespace dualmotor {

/// Generalised inputs of the 2-DOF model.
/// @ingroup core
template <typename S = double>
struct DynamicsInput {
  S tau1 = S(0);       ///< EM1 motor torque [N m]
  S tau2 = S(0);       ///< EM2 motor torque [N m]
  S tau_brake = S(0);  ///< brake torque magnitude (>= 0), opposes w2 [N m]
  S force = S(0);      ///< strap tension F_m (acts downward on the drum) [N]

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("tau1", &DynamicsInput::tau1, "N m", "EM1 motor torque");
    v("tau2", &DynamicsInput::tau2, "N m", "EM2 motor torque");
    v("tau_brake", &DynamicsInput::tau_brake, "N m", "brake torque magnitude (>= 0), opposes w2");
    v("force", &DynamicsInput::force, "N", "strap tension F_m (acts downward on the drum)");
  }
};

/// The lumped 2-DOF model with states `q = (v0, w1)` and `w2 = R2 (v0/r - w1/R1)`:
///
///     H q' = -D q + B u,   u = (tau1, tau2 - tau_B sign(w2), F_m)
///
/// derived from the kinetic energy `T = 1/2 (m v0^2 + I1 w1^2 + I2 w2^2)`, the Rayleigh function
/// `R = 1/2 (b0 v0^2 + b1 w1^2 + b2 w2^2)` and the power of the inputs (docs/model.md). D is
/// symmetric: its off-diagonal terms are `-R2^2 b2 / (R1 r)` (the paper prints `I2` in the
/// lower-left entry, a typo).
///
/// `m` is the mass moving with the strap (drum and strap reflected, plus anything rigidly
/// attached); the patient acts through `F_m`.
/// @ingroup core
template <typename S = double>
class Dynamics {
 public:
  using Vec2 = Eigen::Matrix<S, 2, 1>;   ///< state q = (v0 [m/s], w1 [rad/s])
  using Mat2 = Eigen::Matrix<S, 2, 2>;   ///< 2x2 matrix (H, D)
  using Mat23 = Eigen::Matrix<S, 2, 3>;  ///< input matrix B
  using Vec3 = Eigen::Matrix<S, 3, 1>;   ///< input u = (tau1, tau2 - tau_B sign(w2), F_m)

  /// Builds the constant matrices from `p`; `mass` overrides `p.output_mass` when >= 0 [kg].
  explicit Dynamics(const ActuatorParams<S>& p, S mass = S(-1)) noexcept
      : kin_(p),
        m_(mass >= S(0) ? mass : p.output_mass),
        I1_(p.em1.inertia),
        I2_(p.em2.inertia),
        b0_(p.b0),
        b1_(p.em1.damping),
        b2_(p.em2.damping) {
    const S R1 = p.R1, R2 = p.R2, r = p.r;
    const S a = R2 / r;    // dw2/dv0
    const S c = -R2 / R1;  // dw2/dw1
    H_ << m_ + I2_ * a * a, I2_ * a * c, I2_ * a * c, I1_ + I2_ * c * c;
    D_ << b0_ + b2_ * a * a, b2_ * a * c, b2_ * a * c, b1_ + b2_ * c * c;
    B_ << S(0), a, S(-1), S(1), c, S(0);
    Hinv_ = H_.inverse();
  }

  const Mat2& H() const noexcept { return H_; }        ///< inertia matrix [kg, kg m, kg m^2]
  const Mat2& D() const noexcept { return D_; }        ///< damping matrix (symmetric)
  const Mat23& B() const noexcept { return B_; }       ///< input matrix
  const Mat2& Hinv() const noexcept { return Hinv_; }  ///< inverse of H
  const Kinematics<S>& kinematics() const noexcept { return kin_; }  ///< ratios and radius
  S mass() const noexcept { return m_; }                             ///< output mass m [kg]

  /// EM2 speed of state `q` [rad/s]. @rt_safe
  S w2(const Vec2& q) const noexcept { return kin_.w2_from(q(0), q(1)); }

  /// Input vector `u = (tau1, tau2 - tau_B sign(w2), F)` for state `q`. @rt_safe
  Vec3 input_vector(const Vec2& q, const DynamicsInput<S>& in) const noexcept {
    return Vec3(in.tau1, in.tau2 - in.tau_brake * sign(w2(q)), in.force);
  }

  /// State derivative `q' = H^-1 (B u - D q)` with the brake slipping (sign(w2)). @rt_safe
  Vec2 derivative(const Vec2& q, const DynamicsInput<S>& in) const noexcept {
    return Hinv_ * (B_ * input_vector(q, in) - D_ * q);
  }

  /// State derivative for a given generalised input `u` (e.g. a brake reaction computed by a
  /// stick/slip solver). @rt_safe
  Vec2 derivative_u(const Vec2& q, const Vec3& u) const noexcept {
    return Hinv_ * (B_ * u - D_ * q);
  }

  /// Kinetic energy `1/2 q^T H q` [J]. @rt_safe
  S kinetic_energy(const Vec2& q) const noexcept { return S(0.5) * q.dot(H_ * q); }
  /// Rayleigh dissipation function `1/2 q^T D q` [W]; the dissipated power is twice this. @rt_safe
  S rayleigh(const Vec2& q) const noexcept { return S(0.5) * q.dot(D_ * q); }

  /// HF reduced model (brake locked, w2 = 0): `dv0/dt` [m/s^2]. @see paper eq. (HF) @rt_safe
  S hf_acceleration(S v0, S tau1, S force) const noexcept {
    const S R1 = kin_.R1, r = kin_.r;
    const S w1 = R1 * v0 / r;
    return ((R1 / r) * (tau1 - b1_ * w1) - b0_ * v0 - force) / hf_mass();
  }
  /// HS reduced model (R1 >> R2): `dv0/dt` [m/s^2]. @see paper eq. (HS) @rt_safe
  S hs_acceleration(S v0, S w2, S tau2, S tau_brake, S force) const noexcept {
    const S R2 = kin_.R2, r = kin_.r;
    return ((R2 / r) * (tau2 - tau_brake * sign(w2) - b2_ * w2) - b0_ * v0 - force) / hs_mass();
  }
  /// Effective mass of the HF model, `m + I1 R1^2 / r^2` [kg].
  S hf_mass() const noexcept { return m_ + reflected_inertia_em1(); }
  /// Effective mass of the HS model, `m + I2 R2^2 / r^2` [kg].
  S hs_mass() const noexcept { return m_ + reflected_inertia_em2(); }
  /// EM1's inertia reflected to the strap, `I1 R1^2 / r^2` [kg].
  S reflected_inertia_em1() const noexcept { return I1_ * kin_.R1 * kin_.R1 / (kin_.r * kin_.r); }
  /// EM2's inertia reflected to the strap, `I2 R2^2 / r^2` [kg].
  S reflected_inertia_em2() const noexcept { return I2_ * kin_.R2 * kin_.R2 / (kin_.r * kin_.r); }

 private:
  Kinematics<S> kin_;
  S m_, I1_, I2_, b0_, b1_, b2_;
  Mat2 H_, D_, Hinv_;
  Mat23 B_;
};

}  // namespace dualmotor
