// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// A small test plant for the lift-side tests (fall arrest, lift controller): the 2-DOF
/// Dynamics with the patient rigidly on the strap, a stick/slip brake driven by a rate-limited
/// servo through the linear calibration, EM1 under a PI velocity loop with torque saturation,
/// EM2 as a saturated torque source, a floor/chair support that can be removed (the fall), and a
/// load cell sampled at its own rate. Double precision, fixed sub-steps. Written for the tests;
/// deliberately simpler than the simulator.

#include <Eigen/Dense>
#include <cmath>

#include <dualmotor/actuator.hpp>
#include <dualmotor/control/brake.hpp>
#include <dualmotor/core/dynamics.hpp>

namespace dualmotor::test {

/// The plant. Public fields are the state and the knobs.
class LiftPlant {
 public:
  LiftPlant(const ActuatorParams<double>& p, const BrakeCalibration<double>& cal, double patient)
      : p_(p), cal_(cal), m_p_(patient), dyn_(p, p.output_mass + patient) {}

  // ---- knobs ----
  double h = 1e-4;                     // physics sub-step [s]
  double em1_kp = 2e-3;                // EM1 velocity loop P [N m s/rad]
  double em1_ki = 0.06;                // EM1 velocity loop I [N m/rad]
  bool support = true;                 // floor/chair under the patient
  double support_x = 0.0;              // support height [m]
  double support_k = 2e4;              // support stiffness [N/m]
  double support_c = 3e3;              // support damping [N s/m]
  double load_cell_period = 1.0 / 80;  // HX711 at 80 Hz [s]

  // ---- state ----
  double t = 0, v0 = 0, w1 = 0, x0 = 0, theta1 = 0, theta2 = 0;
  double servo = 0;    // servo angle [rad]
  bool stuck = true;   // brake sticking (w2 == 0)
  double em1_int = 0;  // EM1 loop integrator [N m]
  double tension = 0;  // true strap tension [N]
  double a0 = 0;       // output acceleration [m/s^2]
  double load_cell = 0, load_cell_stamp = 0, next_sample = 0;

  double w2() const { return p_.R2 * (v0 / p_.r - w1 / p_.R1); }
  double patient_mass() const { return m_p_; }

  /// Advances by `dt` under command `c` (held).
  void advance(const Command<double>& c, double dt) {
    const int n = static_cast<int>(std::lround(dt / h));
    for (int i = 0; i < n; ++i) substep(c);
  }

  /// Measurements at the current time (encoders exact, load cell sampled).
  Measurements<double> measure() const {
    Measurements<double> m;
    m.time = dualmotor::to_ticks(t);
    m.theta1 = theta1;
    m.theta2 = theta2;
    m.w1 = w1;
    m.w2 = w2();
    m.encoder_stamp = m.time;
    m.force = load_cell;
    m.force_stamp = dualmotor::to_ticks(load_cell_stamp);
    return m;
  }

 private:
  double support_force() const {
    if (!support) return 0.0;
    const double pen = support_x - x0;
    if (pen <= 0) return 0.0;
    const double f = support_k * pen - support_c * v0;
    return f > 0 ? f : 0.0;
  }

  void substep(const Command<double>& c) {
    // Servo: rate limited towards the command.
    const double d = c.brake_angle - servo, mv = cal_.servo.max_speed * h;
    servo += d > mv ? mv : (d < -mv ? -mv : d);
    const double tb = cal_.torque_at(servo);
    const double tb_static = tb * p_.brake.static_ratio;

    // EM1 PI velocity loop with torque saturation (anti-windup by clamping).
    const double w1_cmd = c.em1_velocity;
    const double tmax1 = p_.em1.usable_peak_torque();
    const double e = w1_cmd - w1;
    double tau1 = em1_kp * e + em1_int;
    if (tau1 > tmax1) {
      tau1 = tmax1;
    } else if (tau1 < -tmax1) {
      tau1 = -tmax1;
    } else {
      em1_int += em1_ki * e * h;
    }
    const double tmax2 = p_.em2.peak_torque;
    const double tau2 = std::max(-tmax2, std::min(tmax2, c.em2_torque));
    const double G = support_force();
    const double F = m_p_ * p_.g - G;  // load on the drum from gravity on the patient

    using V2 = Dynamics<double>::Vec2;
    using V3 = Dynamics<double>::Vec3;
    V2 q(v0, w1);
    V2 qd;
    if (stuck) {
      // Constrained: w2 = 0. Unknowns (v0', w1', Tb) with H q' + D q = B (tau1, tau2 + Tb, F)
      // and (R2/r) v0' - (R2/R1) w1' = 0.
      Eigen::Matrix3d A;
      A.setZero();
      A.block<2, 2>(0, 0) = dyn_.H();
      A.block<2, 1>(0, 2) = -dyn_.B().col(1);
      A(2, 0) = p_.R2 / p_.r;
      A(2, 1) = -p_.R2 / p_.R1;
      Eigen::Vector3d rhs;
      rhs.head<2>() = dyn_.B() * V3(tau1, tau2, F) - dyn_.D() * q;
      rhs(2) = 0;
      const Eigen::Vector3d sol = A.partialPivLu().solve(rhs);
      if (std::abs(sol(2)) <= tb_static) {
        qd = sol.head<2>();
      } else {
        stuck = false;
        // Slip starts opposite to the reaction: kinetic torque in the reaction's direction.
        const double u2 = tau2 + tb * (sol(2) > 0 ? 1.0 : -1.0);
        qd = dyn_.derivative_u(q, V3(tau1, u2, F));
      }
    } else {
      const double w2n = w2();
      double s = w2n > 0 ? 1.0 : (w2n < 0 ? -1.0 : 0.0);
      qd = dyn_.derivative_u(q, V3(tau1, tau2 - tb * s, F));
    }
    const double w2_before = w2();
    v0 += qd(0) * h;
    w1 += qd(1) * h;
    a0 = qd(0);
    if (stuck) {
      v0 = p_.r * w1 / p_.R1;  // stay on the constraint
    } else if (tb > 0) {
      const double w2_after = w2();
      if ((w2_before > 0 && w2_after <= 0) || (w2_before < 0 && w2_after >= 0)) {
        // w2 crossed zero within the sub-step: stick (checked against the capacity next step).
        stuck = true;
        v0 = p_.r * w1 / p_.R1;
      }
    }
    x0 += v0 * h;
    theta1 += w1 * h;
    theta2 += w2() * h;
    t += h;
    tension = m_p_ * (p_.g + a0) - G;
    if (t + 1e-12 >= next_sample) {
      load_cell = tension;
      load_cell_stamp = t;
      next_sample += load_cell_period;
    }
  }

  ActuatorParams<double> p_;
  BrakeCalibration<double> cal_;
  double m_p_;
  Dynamics<double> dyn_;
};

}  // namespace dualmotor::test
