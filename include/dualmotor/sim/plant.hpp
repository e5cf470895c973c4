// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The simulated lift's mechanics: full 2-DOF actuator, hybrid stick/slip brake, load-dependent
/// LuGre friction on both motor lines, drivers, a tension-only strap and the patient body.
/// See docs/simulator.md for the equations, the assumptions and the integration method.

#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>
#include <cstdint>

#include "dualmotor/core/dynamics.hpp"
#include "dualmotor/sim/brake.hpp"
#include "dualmotor/sim/drivers.hpp"
#include "dualmotor/sim/line_friction.hpp"
#include "dualmotor/sim/patient.hpp"

namespace dualmotor::sim {

/// The strap (polyester webbing plus harness): a spring-damper that only pulls.
/// @ingroup sim
struct StrapConfig {
  double stiffness = 4e4;  ///< k [N/m]
  double damping = 200.0;  ///< c [N s/m] (acts only while taut; the tension never goes < 0)

  /// Appends every invalid field.
  void validate(Validation& v, const char* section) const noexcept {
    v.positive(section, "stiffness", stiffness);
    v.non_negative(section, "damping", damping);
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("stiffness", &StrapConfig::stiffness, "N/m", "k");
    v("damping", &StrapConfig::damping, "N s/m",
      "c (acts only while taut; the tension never goes < 0)");
  }
};

/// Everything the plant needs. The "true" prototype is `prototype_plant_config()`
/// (sim/sim_params.hpp).
/// @ingroup sim
struct PlantConfig {
  ActuatorParams<double> actuator{};         ///< true inertias, ratios, viscous b, motor limits
  LineFrictionConfig friction1{};            ///< EM1 line friction, at EM1's shaft
  LineFrictionConfig friction2{};            ///< EM2 line friction, at EM2's shaft
  StrapConfig strap{};                       ///< strap spring-damper
  BrakeServoConfig brake{};                  ///< servo, caliper and torque map
  HoldingBrakeConfig em1_brake{};            ///< EM1's spring-applied holding brake (optional)
  Em1DriverConfig em1_driver{};              ///< ESCON-class velocity/torque driver
  TorqueLoopConfig em2_driver{1885.0, 1.0};  ///< ODrive-class current loop (300 Hz)
  PatientConfig patient{};                   ///< the body on the strap
  Trajectory trajectory{};                   ///< imposed centre-of-mass trajectory (assisted)
  double initial_tension = -1.0;  ///< strap tension at t = 0 [N]; < 0: the patient's weight
  double dt = 1e-4;               ///< physics step [s]

  /// Every invalid field, each naming the field, its value and the valid range.
  Validation validate() const noexcept {
    Validation v = actuator.validate();
    friction1.validate(v, "plant.friction1");
    friction2.validate(v, "plant.friction2");
    strap.validate(v, "plant.strap");
    brake.validate(v, "plant.brake");
    em1_brake.validate(v, "plant.em1_brake");
    em1_driver.validate(v, "plant.em1_driver");
    em2_driver.validate(v, "plant.em2_driver");
    patient.validate(v, "plant.patient");
    v.finite("plant", "initial_tension", initial_tension);
    v.range("plant", "dt", dt, 1e-6, 1e-2);
    if (patient.initial_mode == PatientMode::kImposed && trajectory.size() == 0) {
      v.range("plant", "trajectory.size", 0.0, 1.0, Validation::kInf, false, true,
              "imposed mode needs at least one knot");
    }
    return v;
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("actuator", &PlantConfig::actuator, "-", "true inertias, ratios, viscous b, motor limits");
    v("friction1", &PlantConfig::friction1, "-", "EM1 line friction, at EM1's shaft");
    v("friction2", &PlantConfig::friction2, "-", "EM2 line friction, at EM2's shaft");
    v("strap", &PlantConfig::strap, "-", "strap spring-damper");
    v("brake", &PlantConfig::brake, "-", "servo, caliper and torque map");
    v("em1_brake", &PlantConfig::em1_brake, "-",
      "EM1's spring-applied holding brake (optional; released while EM1's driver is on)");
    v("em1_driver", &PlantConfig::em1_driver, "-", "ESCON-class velocity/torque driver");
    v("em2_driver", &PlantConfig::em2_driver, "-", "ODrive-class current loop (300 Hz)");
    v("patient", &PlantConfig::patient, "-", "the body on the strap");
    v("initial_tension", &PlantConfig::initial_tension, "N",
      "strap tension at t = 0; < 0: the patient's weight");
    v("dt", &PlantConfig::dt, "s", "physics step");
  }
};

/// What the drivers and the servo receive (already sanitised by SimulatedActuator).
/// @ingroup sim
struct PlantCommand {
  bool em1_velocity_mode = true;  ///< EM1 driver in speed mode (else torque mode)
  double em1_velocity = 0.0;      ///< EM1 speed set-point [rad/s]
  double em1_torque = 0.0;        ///< EM1 torque set-point [N m]
  double em2_torque = 0.0;        ///< EM2 torque set-point [N m]
  double brake_angle = 0.0;       ///< servo angle command [rad]
};

/// Which parts have power / are enabled (fault injection).
/// @ingroup sim
struct PlantPower {
  bool em1 = true;    ///< EM1's driver enabled
  bool em2 = true;    ///< EM2's driver enabled
  bool servo = true;  ///< brake servo powered
};

/// The plant. Generalised coordinates are the motor angles (theta1, theta2), velocities
/// (w1, w2); `x0 = r (theta1/R1 + theta2/R2) + x0(0)` and `v0 = r (w1/R1 + w2/R2)`. Using w2 as
/// a coordinate makes the stuck brake an exact `w2 = 0`. The mass matrix is `M = T^T H T` with
/// the core's H and `(v0, w1) = T (w1, w2)`; damping `T^T D T`; inputs `T^T B u`.
///
/// Per physics step (semi-implicit Euler): forces at the step start; free velocity without the
/// brake; brake impulse from the implicit (Moreau) law: stick when the torque that brings w2 to
/// 0 within the step is within the capacity (static when stuck, kinetic when slipping),
/// otherwise slip at the kinetic torque opposing the motion; then positions with the new
/// velocities. With EM1's holding brake engaged (PlantConfig::em1_brake) the same law holds on
/// w1 and w2 jointly: the impulses (l1, l2) with `w = wfree + dt Minv l` such that each brake
/// either holds (w_i = 0, |l_i| within its capacity) or slips (l_i = -sign(w_i) kinetic), found
/// by trying stick/slip for each (at most 8 small 2x2 cases). Deterministic, allocation-free.
/// @ingroup sim
class Plant {
 public:
  using Vec2 = Eigen::Matrix<double, 2, 1>;  ///< (w1, w2) or (theta1, theta2)
  using Mat2 = Eigen::Matrix<double, 2, 2>;  ///< 2x2 matrix

  /// Builds the plant from `cfg` (which should pass cfg.validate()) and resets it.
  explicit Plant(const PlantConfig& cfg) noexcept
      : cfg_(cfg),
        patient_(cfg.patient, cfg.trajectory),
        f1_(cfg.friction1),
        f2_(cfg.friction2),
        servo_(cfg.brake),
        em1_(cfg.em1_driver, cfg.actuator.em1),
        em2_(cfg.em2_driver, cfg.actuator.em2) {
    const Dynamics<double> dyn(cfg.actuator);
    const double a = cfg.actuator.r / cfg.actuator.R1, b = cfg.actuator.r / cfg.actuator.R2;
    Mat2 T;
    T << a, b, 1.0, 0.0;
    M_ = T.transpose() * dyn.H() * T;
    Dm_ = T.transpose() * dyn.D() * T;
    Minv_ = M_.inverse();
    alpha_ = a;
    beta_ = b;
    reset();
  }

  /// Back to t = 0: motors at rest, brake stuck (w2 = 0), the patient at its start, the strap
  /// at `initial_tension`.
  void reset() noexcept {
    steps_ = 0;
    theta_.setZero();
    w_.setZero();
    patient_.reset();
    f1_.reset();
    f2_.reset();
    servo_.reset();
    em1_.reset();
    em2_.reset();
    cmd_ = PlantCommand{};
    cmd_.brake_angle = cfg_.brake.initial_angle;
    const double t0 =
        cfg_.initial_tension >= 0.0 ? cfg_.initial_tension : cfg_.patient.mass * cfg_.patient.g;
    x0_ref_ = patient_.y() + t0 / cfg_.strap.stiffness;
    stuck_ = true;
    switches_ = 0;
    lambda_ = 0.0;
    tension_ = strap_tension();
    input_work_ = brake_work_ = brake_energy_ = 0.0;
    last_brake_work_ = last_brake_energy_ = 0.0;
    em1_off_time_ = 0.0;
    stuck1_ = false;
    lambda1_ = 0.0;
    em1_brake_work_ = 0.0;
    nonfinite_ = 0;
  }

  /// Stores the command for the following steps; the servo angle enters its delay line now.
  /// Non-finite set-points are replaced by 0 and counted (nonfinite_commands()). @rt_safe
  void set_command(const PlantCommand& c) noexcept {
    cmd_ = c;
    auto fix = [this](double& x) {
      if (!std::isfinite(x)) {
        x = 0.0;
        ++nonfinite_;
      }
    };
    fix(cmd_.em1_velocity);
    fix(cmd_.em1_torque);
    fix(cmd_.em2_torque);
    if (!std::isfinite(c.brake_angle)) {
      ++nonfinite_;
    } else {
      servo_.command(time(), c.brake_angle);
    }
  }
  /// Power / enable state of the drivers and the servo (fault injection). @rt_safe
  void set_power(const PlantPower& p) noexcept { power_ = p; }

  /// Advances one physics step `dt`. @rt_safe
  void step() noexcept {
    const double dt = cfg_.dt;
    const double t = time();
    // Brake servo and its capacity.
    servo_.step(t, dt, power_.servo);
    const double cap_k = servo_.kinetic_capacity(power_.servo);
    const double cap_s = servo_.config().static_ratio * cap_k;  // = static_capacity(), once
    // Drivers (they see the speeds at the step start).
    double tau1 = 0.0, tau2 = 0.0;
    if (power_.em1) {
      tau1 = em1_.step(cmd_.em1_velocity_mode, cmd_.em1_velocity, cmd_.em1_torque, w_(0), dt);
    } else {
      em1_.disable();
    }
    if (power_.em2) {
      tau2 = em2_.step(cmd_.em2_torque, w_(1), dt);
    } else {
      em2_.disable();
    }
    // Strap and friction at the step start.
    tension_ = strap_tension();
    const double tf1 = f1_.step(w_(0), tension_, dt);
    const double tf2 = f2_.step(w_(1), tension_, dt);
    // Generalised forces without the brake: T^T (B u - D T w).
    Vec2 Q(tau1 - tf1 - alpha_ * tension_, tau2 - tf2 - beta_ * tension_);
    Q -= Dm_ * w_;
    const Vec2 wfree = w_ + dt * (Minv_ * Q);
    // EM1's holding brake: engaged once its driver has been off for engage_time.
    const HoldingBrakeConfig& hb = cfg_.em1_brake;
    em1_off_time_ = (hb.enabled && !power_.em1) ? em1_off_time_ + dt : 0.0;
    const bool em1_held = hb.enabled && !power_.em1 && em1_off_time_ >= hb.engage_time - 0.5 * dt;
    const double k = Minv_(1, 1);
    const bool was_stuck = stuck_;
    if (!em1_held) {
      // Brake: implicit stick/slip law on w2.
      const double lam_stick = -wfree(1) / (dt * k);
      const double cap = stuck_ ? cap_s : cap_k;
      if (std::abs(lam_stick) <= cap) {
        lambda_ = lam_stick;
        stuck_ = true;
      } else {
        lambda_ = wfree(1) > 0.0 ? -cap_k : cap_k;
        stuck_ = false;
      }
      w_ = wfree + (dt * lambda_) * Minv_.col(1);
      if (stuck_) w_(1) = 0.0;
      lambda1_ = 0.0;
      stuck1_ = false;
    } else {
      const double c1s = hb.holding_torque, c1k = hb.kinetic_ratio * hb.holding_torque;
      both_brakes(wfree, dt, stuck1_ ? c1s : c1k, c1k, stuck_ ? cap_s : cap_k, cap_k);
    }
    if (stuck_ != was_stuck) ++switches_;
    // Bookkeeping: work of the motors and of the brakes over this step.
    input_work_ += dt * (tau1 * w_(0) + tau2 * w_(1));
    last_brake_work_ = dt * lambda_ * w_(1);
    // Kinetic energy change of the impulses: dt l.wfree + dt^2/2 l' Minv l (<= 0).
    last_brake_energy_ = dt * lambda_ * wfree(1) + 0.5 * dt * dt * lambda_ * lambda_ * k;
    if (em1_held) {
      const Vec2 l(lambda1_, lambda_);
      last_brake_energy_ = dt * l.dot(wfree) + 0.5 * dt * dt * l.dot(Minv_ * l);
      em1_brake_work_ += dt * lambda1_ * w_(0);
    }
    brake_work_ += last_brake_work_;
    brake_energy_ += last_brake_energy_;
    tau1_ = tau1;
    tau2_ = tau2;
    tf1_ = tf1;
    tf2_ = tf2;
    // Positions with the new velocities (semi-implicit Euler), then the patient.
    theta_ += dt * w_;
    patient_.step(t, dt, tension_);
    ++steps_;
  }

  /// Time since reset, `steps * dt` (no accumulated round-off) [s]. @rt_safe
  double time() const noexcept { return static_cast<double>(steps_) * cfg_.dt; }
  /// Number of physics steps since reset.
  std::int64_t steps() const noexcept { return steps_; }
  double theta1() const noexcept { return theta_(0); }  ///< EM1 angle [rad]
  double theta2() const noexcept { return theta_(1); }  ///< EM2 angle [rad]
  double w1() const noexcept { return w_(0); }          ///< EM1 speed [rad/s]
  double w2() const noexcept { return w_(1); }          ///< EM2 speed [rad/s]
  /// Strap position at the drum [m] (the harness height if the strap were rigid).
  double x0() const noexcept {
    return cfg_.actuator.r * (theta_(0) / cfg_.actuator.R1 + theta_(1) / cfg_.actuator.R2) +
           x0_ref_;
  }
  double v0() const noexcept { return alpha_ * w_(0) + beta_ * w_(1); }  ///< strap speed [m/s]
  double em1_contribution() const noexcept { return alpha_ * w_(0); }    ///< `r w1/R1` [m/s]
  double em2_contribution() const noexcept { return beta_ * w_(1); }     ///< `r w2/R2` [m/s]
  double tau1() const noexcept { return tau1_; }      ///< EM1 torque applied last step [N m]
  double tau2() const noexcept { return tau2_; }      ///< EM2 torque applied last step [N m]
  double friction1() const noexcept { return tf1_; }  ///< EM1-line friction last step [N m]
  double friction2() const noexcept { return tf2_; }  ///< EM2-line friction last step [N m]
  /// Strap tension used in the last step (at its start) [N].
  double tension() const noexcept { return tension_; }
  /// Strap tension of the current state, `max(0, k d + c d')` while stretched (`d = x0 - y`) [N].
  double strap_tension() const noexcept {
    const double d = x0() - patient_.y();
    if (d <= 0.0) return 0.0;
    const double f = cfg_.strap.stiffness * d + cfg_.strap.damping * (v0() - patient_.yd());
    return f > 0.0 ? f : 0.0;
  }
  /// Magnitude of the brake torque applied last step [N m] (stuck: the reaction torque).
  double brake_torque() const noexcept { return std::abs(lambda_); }
  /// Signed brake torque on EM2's shaft last step [N m] (opposes w2).
  double brake_torque_signed() const noexcept { return lambda_; }
  /// True while the brake holds (w2 == 0 exactly).
  bool stuck() const noexcept { return stuck_; }
  /// Stick <-> slip transitions since reset.
  std::int64_t mode_switches() const noexcept { return switches_; }
  /// Current kinetic brake capacity [N m].
  double brake_capacity() const noexcept { return servo_.kinetic_capacity(power_.servo); }
  /// Non-finite set-points received (replaced by 0).
  std::int64_t nonfinite_commands() const noexcept { return nonfinite_; }
  const BrakeServo& servo() const noexcept { return servo_; }   ///< brake servo state
  const Patient& patient() const noexcept { return patient_; }  ///< patient state
  Patient& patient() noexcept { return patient_; }  ///< patient (scenario: release(), ...)
  const PlantCommand& command() const noexcept { return cmd_; }  ///< command in force
  const PlantConfig& config() const noexcept { return cfg_; }    ///< parameters
  const Mat2& mass_matrix() const noexcept { return M_; }        ///< M in (w1, w2) coordinates
  const LineFriction& line_friction1() const noexcept { return f1_; }  ///< EM1-line friction
  const LineFriction& line_friction2() const noexcept { return f2_; }  ///< EM2-line friction

  /// Total stored energy: actuator kinetic energy, strap spring, patient kinetic + potential,
  /// contact spring, friction bristles [J]. (The drum's gravity is not modelled: its mass is
  /// mostly rotational inertia.) @rt_safe
  double energy() const noexcept {
    const double d = x0() - patient_.y();
    const double strap = d > 0.0 ? 0.5 * cfg_.strap.stiffness * d * d : 0.0;
    return 0.5 * w_.dot(M_ * w_) + strap + patient_.mechanical_energy() +
           patient_.contact_energy() + f1_.stored_energy() + f2_.stored_energy();
  }
  /// Work done by both motors since reset, `sum dt (tau1 w1 + tau2 w2)` [J].
  double input_work() const noexcept { return input_work_; }
  /// Work of the brake torque since reset, `sum dt lambda w2` (<= 0 every step) [J].
  double brake_work() const noexcept { return brake_work_; }
  /// Kinetic energy change caused by the brake impulses since reset (<= 0 every step) [J].
  double brake_energy_change() const noexcept { return brake_energy_; }
  double last_brake_work() const noexcept { return last_brake_work_; }  ///< last step's [J]
  /// Last step's kinetic energy change due to the brake impulse [J].
  double last_brake_energy_change() const noexcept { return last_brake_energy_; }

  /// True while EM1's holding brake is engaged and holds (w1 == 0 exactly).
  bool em1_brake_stuck() const noexcept { return stuck1_; }
  /// Signed torque of EM1's holding brake on EM1's shaft last step [N m] (0 when released).
  double em1_brake_torque() const noexcept { return lambda1_; }
  /// Work of EM1's holding brake since reset, `sum dt l1 w1` (<= 0 every step) [J].
  double em1_brake_work() const noexcept { return em1_brake_work_; }

  /// Sets the motor state directly (tests); w2 = 0 makes the brake stuck. @rt_safe
  void set_motor_state(double theta1, double theta2, double w1, double w2) noexcept {
    theta_ << theta1, theta2;
    w_ << w1, w2;
    stuck_ = (w2 == 0.0);
  }

 private:
  // The implicit law for both brakes: the impulses (l1, l2) [N m] with w = wfree + dt Minv l,
  // each brake holding (w_i = 0, |l_i| <= its stick capacity s_i) or slipping (l_i =
  // -sign(w_i) k_i). Holding is tried first (both, then EM2 alone, then EM1 alone), then both
  // slipping; with s_i = k_i this is the unique minimiser of a strictly convex function (M is
  // positive definite), so a consistent case exists. Sets w_, lambda1_, lambda_, stuck1_, stuck_.
  void both_brakes(const Vec2& wfree, double dt, double s1, double k1, double s2,
                   double k2) noexcept {
    const Mat2& A = Minv_;
    auto sgn = [](double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); };
    auto accept = [&](double l1, double l2, bool h1, bool h2) {
      lambda1_ = l1;
      lambda_ = l2;
      stuck1_ = h1;
      stuck_ = h2;
      w_ = wfree + dt * (A * Vec2(l1, l2));
      if (h1) w_(0) = 0.0;
      if (h2) w_(1) = 0.0;
    };
    // Both hold: dt A l = -wfree.
    const Vec2 lb = -(M_ * wfree) / dt;
    if (std::abs(lb(0)) <= s1 && std::abs(lb(1)) <= s2) return accept(lb(0), lb(1), true, true);
    // One holds (index h), the other (o) slips with sign sg: l_o = -sg k_o, l_h from w_h = 0.
    for (int h = 1; h >= 0; --h) {
      const int o = 1 - h;
      const double sh = h == 0 ? s1 : s2, ko = h == 0 ? k2 : k1;
      for (double sg : {1.0, -1.0}) {
        const double lo = -sg * ko;
        const double lh = -(wfree(h) + dt * A(h, o) * lo) / (dt * A(h, h));
        const double wo = wfree(o) + dt * (A(o, h) * lh + A(o, o) * lo);
        if (std::abs(lh) <= sh && sgn(wo) == sg) {
          return h == 0 ? accept(lh, lo, true, false) : accept(lo, lh, false, true);
        }
      }
    }
    // Both slip.
    for (double g1 : {1.0, -1.0}) {
      for (double g2 : {1.0, -1.0}) {
        const Vec2 l(-g1 * k1, -g2 * k2);
        const Vec2 w = wfree + dt * (A * l);
        if (sgn(w(0)) == g1 && sgn(w(1)) == g2) return accept(l(0), l(1), false, false);
      }
    }
    // Not reached for consistent capacities (s_i >= k_i >= 0); hold both as the safe fallback.
    accept(lb(0), lb(1), true, true);
  }

  PlantConfig cfg_;
  Patient patient_;
  LineFriction f1_, f2_;
  BrakeServo servo_;
  Em1Driver em1_;
  TorqueLoop em2_;
  PlantCommand cmd_{};
  PlantPower power_{};
  Mat2 M_, Dm_, Minv_;
  double alpha_ = 0.0, beta_ = 0.0;
  Vec2 theta_ = Vec2::Zero(), w_ = Vec2::Zero();
  double x0_ref_ = 0.0;
  std::int64_t steps_ = 0;
  bool stuck_ = true;
  std::int64_t switches_ = 0;
  double lambda_ = 0.0;
  double tension_ = 0.0;
  double tau1_ = 0.0, tau2_ = 0.0, tf1_ = 0.0, tf2_ = 0.0;
  double input_work_ = 0.0, brake_work_ = 0.0, brake_energy_ = 0.0;
  double last_brake_work_ = 0.0, last_brake_energy_ = 0.0;
  std::int64_t nonfinite_ = 0;
  double em1_off_time_ = 0.0;    // time EM1's driver has been off (with a holding brake) [s]
  bool stuck1_ = false;          // EM1's holding brake holds (w1 == 0)
  double lambda1_ = 0.0;         // EM1's holding brake torque last step [N m]
  double em1_brake_work_ = 0.0;  // its work since reset [J]
};

}  // namespace dualmotor::sim
