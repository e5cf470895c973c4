// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Physical parameters of a dual-motor actuator and the prototype's parameter set.

#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/validation.hpp"

namespace dualmotor {

/// One motor line: the motor, its driver's limits and any gearbox mounted on the motor.
///
/// Torques and speeds are at the motor shaft. The speed available at a torque follows the DC/BLDC
/// voltage limit `w_max(tau) = (V - R tau / kt) / kt` (back-EMF constant = torque constant in SI).
/// @ingroup core
template <typename S = double>
struct MotorParams {
  S inertia = S(1e-5);            ///< everything turning at motor speed [kg m^2]
  S damping = S(0);               ///< viscous friction b at the motor shaft [N m s/rad]
  S torque_constant = S(0.03);    ///< kt [N m/A]
  S resistance = S(0.3);          ///< terminal (phase-to-phase) resistance [ohm]
  S supply_voltage = S(24);       ///< voltage the driver can apply to the motor [V]
  S continuous_torque = S(0.1);   ///< thermally continuous torque (driver/motor limit) [N m]
  S peak_torque = S(0.3);         ///< short-term torque limit [N m]
  S gearbox_ratio = S(1);         ///< reduction of a gearbox on the motor (part of R) [-]
  S gearbox_torque_limit = S(0);  ///< rated torque at that gearbox's output, 0 = no limit [N m]

  /// Speed at zero torque, `V / kt` [rad/s].
  S no_load_speed() const noexcept { return supply_voltage / torque_constant; }
  /// Largest speed at which the motor can still produce `torque` [rad/s] (>= 0).
  S max_speed_at(S torque) const noexcept {
    const S w =
        (supply_voltage - resistance * std::abs(torque) / torque_constant) / torque_constant;
    return w > S(0) ? w : S(0);
  }
  /// Peak motor torque allowed by both the driver and the gearbox rating [N m].
  S usable_peak_torque() const noexcept {
    if (gearbox_torque_limit > S(0)) {
      const S g = gearbox_torque_limit / gearbox_ratio;
      return g < peak_torque ? g : peak_torque;
    }
    return peak_torque;
  }

  /// Appends every invalid field (prefix `section`, e.g. "actuator.em1").
  void validate(Validation& v, const char* section) const noexcept {
    // Physically meaningful ranges (issue 13): wide enough for any lift motor, narrow enough
    // that no derived speed, force or inertia overflows and no guard limit becomes unbounded.
    v.range(section, "inertia", inertia, 0.0, 1.0, true, false);
    v.range(section, "damping", damping, 0.0, 10.0);
    v.range(section, "torque_constant", torque_constant, 1e-4, 100.0);
    v.range(section, "resistance", resistance, 0.0, 1000.0);
    v.range(section, "supply_voltage", supply_voltage, 0.0, 1000.0, true, false);
    v.range(section, "continuous_torque", continuous_torque, 0.0, 1000.0, true, false);
    v.range(section, "peak_torque", peak_torque, continuous_torque, 1000.0, false, false,
            "must be >= continuous_torque");
    v.range(section, "gearbox_ratio", gearbox_ratio, 1.0, 1e4);
    v.range(section, "gearbox_torque_limit", gearbox_torque_limit, 0.0, 1e5, false, false,
            "0 means no limit");
    // Derived: the no-load speed bounds the overspeed guard (1-10x of it); 20000 rad/s is
    // 191000 rpm, beyond any motor of this size.
    if (is_finite(supply_voltage) && is_finite(torque_constant) && torque_constant >= S(1e-4) &&
        supply_voltage > S(0) && supply_voltage <= S(1000)) {
      v.range(section, "supply_voltage", supply_voltage, 0.0, S(2e4) * torque_constant, true, false,
              "the no-load speed supply_voltage / torque_constant must not exceed 2e4 rad/s");
    }
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("inertia", &MotorParams::inertia, "kg m^2", "everything turning at motor speed");
    v("damping", &MotorParams::damping, "N m s/rad", "viscous friction b at the motor shaft");
    v("torque_constant", &MotorParams::torque_constant, "N m/A", "kt");
    v("resistance", &MotorParams::resistance, "ohm", "terminal (phase-to-phase) resistance");
    v("supply_voltage", &MotorParams::supply_voltage, "V",
      "voltage the driver can apply to the motor");
    v("continuous_torque", &MotorParams::continuous_torque, "N m",
      "thermally continuous torque (driver/motor limit)");
    v("peak_torque", &MotorParams::peak_torque, "N m", "short-term torque limit");
    v("gearbox_ratio", &MotorParams::gearbox_ratio, "-",
      "reduction of a gearbox on the motor (part of R)");
    v("gearbox_torque_limit", &MotorParams::gearbox_torque_limit, "N m",
      "rated torque at that gearbox's output, 0 = no limit");
  }
};

/// The disk brake on the EM2 line.
/// @ingroup core
template <typename S = double>
struct BrakeParams {
  S max_torque = S(3);           ///< kinetic (slipping) torque capacity, fully closed [N m]
  S static_ratio = S(1.1);       ///< static capacity / kinetic capacity [-], >= 1
  bool normally_closed = false;  ///< true: spring-applied, closes on power loss (product);
                                 ///< false: the prototype's servo brake opens without power

  /// Appends every invalid field.
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "max_torque", max_torque, 0.0, 1e4, true, false);
    v.range(section, "static_ratio", static_ratio, 1.0, 3.0);
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("max_torque", &BrakeParams::max_torque, "N m",
      "kinetic (slipping) torque capacity, fully closed");
    v("static_ratio", &BrakeParams::static_ratio, "-", "static capacity / kinetic capacity, >= 1");
    v("normally_closed", &BrakeParams::normally_closed, "-",
      "true: spring-applied, closes on power loss (product); false: the prototype's servo brake "
      "opens without power");
  }
};

/// Parameters of a dual-motor actuator (paper §III): EM1 (high ratio R1) and EM2 (low ratio R2)
/// drive a drum of radius r through a differential; a brake on EM2's line selects the mode.
///
/// Conventions: SI units; x0 positive up; motor speeds and torques positive when they lift;
/// kinematics `v0/r = w1/R1 + w2/R2`.
/// @ingroup core
template <typename S = double>
struct ActuatorParams {
  S R1 = S(600);           ///< total ratio EM1 -> drum [-]
  S R2 = S(18);            ///< total ratio EM2 -> drum [-]
  S r = S(0.04);           ///< drum radius [m]
  S output_mass = S(0.5);  ///< drum and strap reflected to the strap, without the patient [kg]
  S b0 = S(0);             ///< viscous friction of the output [N s/m]
  MotorParams<S> em1{};    ///< highly geared motor (HF line)
  MotorParams<S> em2{};    ///< lightly geared motor (HS line), carries the brake
  BrakeParams<S> brake{};  ///< disk brake on the EM2 line
  S g = kGravity<S>;       ///< gravitational acceleration [m/s^2]

  /// Every invalid field, each naming the field, its value and the valid range.
  Validation validate() const noexcept {
    Validation v;
    v.range("actuator", "R1", R1, 0.0, 1e5, true, false);
    v.range("actuator", "R2", R2, 0.0, 1e4, true, false);
    v.range("actuator", "r", r, 0.0, 1.0, true, false);
    v.range("actuator", "output_mass", output_mass, 0.0, 1000.0);
    v.range("actuator", "b0", b0, 0.0, 1e5);
    v.range("actuator", "g", g, 0.0, 100.0, true, false);
    em1.validate(v, "actuator.em1");
    em2.validate(v, "actuator.em2");
    brake.validate(v, "actuator.brake");
    if (is_finite(R1) && is_finite(em1.gearbox_ratio) && em1.gearbox_ratio > R1) {
      v.range("actuator.em1", "gearbox_ratio", em1.gearbox_ratio, 1.0, R1, false, false,
              "a motor gearbox cannot exceed the line's total ratio R1");
    }
    return v;
  }

  /// The same parameters in another scalar type.
  template <typename T>
  ActuatorParams<T> cast() const noexcept {
    auto m = [](const MotorParams<S>& p) {
      MotorParams<T> q;
      q.inertia = T(p.inertia);
      q.damping = T(p.damping);
      q.torque_constant = T(p.torque_constant);
      q.resistance = T(p.resistance);
      q.supply_voltage = T(p.supply_voltage);
      q.continuous_torque = T(p.continuous_torque);
      q.peak_torque = T(p.peak_torque);
      q.gearbox_ratio = T(p.gearbox_ratio);
      q.gearbox_torque_limit = T(p.gearbox_torque_limit);
      return q;
    };
    ActuatorParams<T> o;
    o.R1 = T(R1);
    o.R2 = T(R2);
    o.r = T(r);
    o.output_mass = T(output_mass);
    o.b0 = T(b0);
    o.em1 = m(em1);
    o.em2 = m(em2);
    o.brake.max_torque = T(brake.max_torque);
    o.brake.static_ratio = T(brake.static_ratio);
    o.brake.normally_closed = brake.normally_closed;
    o.g = T(g);
    return o;
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("R1", &ActuatorParams::R1, "-", "total ratio EM1 -> drum");
    v("R2", &ActuatorParams::R2, "-", "total ratio EM2 -> drum");
    v("r", &ActuatorParams::r, "m", "drum radius");
    v("output_mass", &ActuatorParams::output_mass, "kg",
      "drum and strap reflected to the strap, without the patient");
    v("b0", &ActuatorParams::b0, "N s/m", "viscous friction of the output");
    v("em1", &ActuatorParams::em1, "-", "highly geared motor (HF line)");
    v("em2", &ActuatorParams::em2, "-", "lightly geared motor (HS line), carries the brake");
    v("brake", &ActuatorParams::brake, "-", "disk brake on the EM2 line");
    v("g", &ActuatorParams::g, "m/s^2", "gravitational acceleration");
  }
};

/// The paper's prototype (Tables II-III, §III.B). Values the paper gives are used as printed;
/// the others are assumptions, each explained in docs/assumptions.md.
/// @ingroup core
template <typename S = double>
ActuatorParams<S> prototype_params() noexcept {
  ActuatorParams<S> p;
  p.R1 = S(600);
  p.R2 = S(18);
  p.r = S(0.04);
  p.output_mass = S(0.5);  // assumption A1: drum + strap
  p.b0 = S(0.5);           // assumption A2: strap on drum, bearings

  // EM1: Maxon RE40 150 W (24 V winding) + GP 42 C 66:1, ESCON 50/5 (5 A cont., 15 A peak).
  p.em1.inertia = S(1.523e-5);  // from 3427 kg reflected (Table specs): I1 = 3427 r^2 / R1^2
  p.em1.damping = S(2e-6);      // assumption A3
  p.em1.torque_constant = S(0.0302);
  p.em1.resistance = S(0.299);
  p.em1.supply_voltage = S(24);
  p.em1.continuous_torque = S(0.0302 * 5.0);  // driver continuous current 5 A
  p.em1.peak_torque = S(0.0302 * 15.0);       // driver peak current 15 A
  p.em1.gearbox_ratio = S(66);
  p.em1.gearbox_torque_limit = S(13.72);  // assumption A4: gives the paper's 318 kgf

  // EM2: Tecnotion QTR-A-78-25 frameless torque motor, ODrive v3.6 at 24 V.
  p.em2.inertia = S(2.519e-5);        // from 5.1 kg reflected: rotor 59 %, shaft 22 %, disk 19 %
  p.em2.damping = S(1e-4);            // assumption A3
  p.em2.torque_constant = S(0.0624);  // assumption A5
  p.em2.resistance = S(0.414);        // assumption A5
  p.em2.supply_voltage = S(24);
  p.em2.continuous_torque = S(1.29);  // 59 kgf nominal at the output
  p.em2.peak_torque = S(2.18);        // 100 kgf peak (twice nominal current, saturating kt)
  p.em2.gearbox_ratio = S(1);
  p.em2.gearbox_torque_limit = S(0);

  // Assumption A6: in HF the closed brake alone reacts the strap load on EM2's line
  // (F r / R2), so its static capacity must exceed the HF force: 318 kgf needs 6.9 N m.
  // 6.0 N m kinetic x 1.2 static = 7.2 N m holds 330 kgf (docs/assumptions.md).
  p.brake.max_torque = S(6.0);
  p.brake.static_ratio = S(1.2);
  p.brake.normally_closed = false;  // hobby-servo caliper: opens on power loss (hazard, SPEC §9)
  p.g = kGravity<S>;
  return p;
}

}  // namespace dualmotor
