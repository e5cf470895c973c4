// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// LiftConfig (what a person tunes for one robot) and LiftModel (everything that follows from
/// its actuator, computed once when a configuration is accepted, then handed to the blocks by
/// `const&`: pinocchio's model/data split). A configuration never carries a derived number, so
/// a second robot cannot inherit the prototype's: change the actuator and every guard follows.

#include <cstdint>

#include "dualmotor/actuator.hpp"
#include "dualmotor/control/arrest_planner.hpp"
#include "dualmotor/control/brake.hpp"
#include "dualmotor/control/fall.hpp"
#include "dualmotor/control/fall_detection.hpp"
#include "dualmotor/control/force_control.hpp"
#include "dualmotor/control/fsm.hpp"
#include "dualmotor/control/safety.hpp"
#include "dualmotor/control/weighing.hpp"
#include "dualmotor/core/capabilities.hpp"
#include "dualmotor/core/kinematics.hpp"
#include "dualmotor/core/params.hpp"
#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/validation.hpp"

namespace dualmotor {

/// Which fall detector the lift uses.
enum class FallDetectorKind : std::uint8_t {
  kPaperSpeed = 0,  ///< the paper's rule: downward speed beyond v_detect (FallDetector)
  kPredictive = 1,  ///< speed + predicted speed + strap-force signature (PredictiveFallDetector)
};

/// Name of a FallDetectorKind ("paper_speed", "predictive").
constexpr const char* to_string(FallDetectorKind k) noexcept {
  return k == FallDetectorKind::kPredictive
             ? "predictive"
             : (k == FallDetectorKind::kPaperSpeed ? "paper_speed" : "?");
}

/// What a person tunes in the budget-keeping arrest planner; its physical side (drum, ratio,
/// brake capacity and slope, servo rate, EM2 peak, moving mass, g) comes from the actuator and
/// the brake calibration (LiftModel::planner).
template <typename S = double>
struct ArrestPlannerTuning {
  S mass_margin = S(0.05);      ///< plan for `m (1 + mass_margin)` (weighing error) [-]
  S budget = S(0.40);           ///< height budget from the fall's onset (knee height) [m]
  S distance_margin = S(0.02);  ///< kept unused out of the budget (discretisation) [m]
  S a_min = S(0.5);             ///< never plan a gentler deceleration than this [m/s^2]
  S a_preferred = S(1);         ///< comfortable deceleration [m/s^2]
  S a_tolerable = S(2);         ///< tolerable deceleration [m/s^2]
  S a_absolute = S(5);          ///< never plan more than this [m/s^2]
  int iterations = 40;          ///< bisection iterations per plan [-]
  // What the robot is certified with and the falls it is certified for (the interlock's worst
  // case; docs/fall_arrest.md "Margins").
  S brake_tolerance = S(0.3);    ///< true brake torque within +-this of the calibration [-]
  S strap_stiffness = S(4e4);    ///< strap + harness stiffness, 0 = rigid [N/m]
  S fall_accel_min = S(3.0);     ///< slowest fall certified: mean downward acceleration from
                                 ///< the onset to the detection [m/s^2]
  S dip_allowance = S(0);        ///< height a stumble may lose before the fall proper [m]
  S detection_delay = S(0.012);  ///< detector threshold -> first arrest command beyond the
                                 ///< debounce: control period, encoder sampling, speed lag [s]

  /// Appends every invalid field (prefix `section`).
  void validate(Validation& v, const char* section) const noexcept {
    v.range(section, "mass_margin", mass_margin, 0.0, 1.0);
    v.range(section, "budget", budget, 0.0, 5.0, true, false);
    v.range(section, "distance_margin", distance_margin, 0.0, budget, false, true,
            "must lie in [0, budget)");
    v.range(section, "a_min", a_min, 0.0, 20.0);
    v.range(section, "a_preferred", a_preferred, a_min, 20.0);
    v.range(section, "a_tolerable", a_tolerable, a_preferred, 20.0);
    v.range(section, "a_absolute", a_absolute, a_tolerable, 50.0);
    v.range(section, "iterations", iterations, 1.0, 200.0);
    v.range(section, "brake_tolerance", brake_tolerance, 0.0, 0.9, false, true);
    v.range(section, "strap_stiffness", strap_stiffness, 0.0, 1e9);
    v.range(section, "fall_accel_min", fall_accel_min, 0.0, 100.0, true, false);
    v.range(section, "dip_allowance", dip_allowance, 0.0, budget);
    v.range(section, "detection_delay", detection_delay, 0.0, 1.0);
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("mass_margin", &ArrestPlannerTuning::mass_margin, "-",
      "plan for `m (1 + mass_margin)` (weighing error)");
    v("budget", &ArrestPlannerTuning::budget, "m",
      "height budget from the fall's onset (knee height)");
    v("distance_margin", &ArrestPlannerTuning::distance_margin, "m",
      "kept unused out of the budget (discretisation)");
    v("a_min", &ArrestPlannerTuning::a_min, "m/s^2", "never plan a gentler deceleration than this");
    v("a_preferred", &ArrestPlannerTuning::a_preferred, "m/s^2", "comfortable deceleration");
    v("a_tolerable", &ArrestPlannerTuning::a_tolerable, "m/s^2", "tolerable deceleration");
    v("a_absolute", &ArrestPlannerTuning::a_absolute, "m/s^2", "never plan more than this");
    v("iterations", &ArrestPlannerTuning::iterations, "-", "bisection iterations per plan");
    v("brake_tolerance", &ArrestPlannerTuning::brake_tolerance, "-",
      "true brake torque within +-this of the calibration");
    v("strap_stiffness", &ArrestPlannerTuning::strap_stiffness, "N/m",
      "strap + harness stiffness, 0 = rigid");
    v("fall_accel_min", &ArrestPlannerTuning::fall_accel_min, "m/s^2",
      "slowest fall certified: mean downward acceleration from the onset to the detection");
    v("dip_allowance", &ArrestPlannerTuning::dip_allowance, "m",
      "height a stumble may lose before the fall proper");
    v("detection_delay", &ArrestPlannerTuning::detection_delay, "s",
      "detector threshold -> first arrest command beyond the debounce: control period, encoder "
      "sampling, speed lag");
  }
};

/// Everything the lift controller needs for one robot, as a person tunes it. Build one with
/// for_actuator() (any actuator that validates) and adjust; prototype() is for_actuator() of
/// the paper's prototype.
template <typename S = double>
struct LiftConfig {
  ActuatorParams<S> actuator = prototype_params<S>();  ///< the actuator (the robot's mechanics)
  ForceAlgorithm algorithm = ForceAlgorithm::kDob;     ///< preset `force` was built from (reported)
  ForceControlConfig<S> force{};                       ///< assistance force controller
  BrakeCalibration<S> brake{};                         ///< servo angle <-> brake torque
  FallDetectorKind detector_kind = FallDetectorKind::kPaperSpeed;  ///< which fall detector
  FallDetectorConfig<S> detector{};                                ///< the paper's speed detector
  PredictiveFallDetectorConfig<S> predictive{};                    ///< the predictive detector
  FallArrestConfig<S> arrest{};      ///< arrest sequence (law, a_d, gain k...)
  ArrestPlannerTuning<S> planner{};  ///< the planner law's budget and limits
  WeighingConfig<S> weighing{};      ///< patient weighing in Transfer
  SafetyConfig<S> safety{};          ///< measurement checks
  FsmConfig<S> fsm{};                ///< guard tuning
  S transfer_speed = S(0.04);        ///< Transfer speed at jog = 1 [m/s]
  S recovery_speed = S(0.04);        ///< FallRecovery's speed limit [m/s]
  S recovery_gain = S(2);            ///< FallRecovery position loop gain [1/s]
  S recovery_tolerance = S(0.005);   ///< |x0 - target| counted as arrived [m]
  S recovery_settle = S(0.2);        ///< arrived and still for this long: RecoveryDone [s]
  S unloading_force = S(200);        ///< unloading force after reset [N] (paper: 200 N)
  S unloading_rate = S(400);         ///< rate limit of the unloading force set-point [N/s]
  S brake_settle_time = S(0.05);     ///< wait after the servo estimate reached its target [s]
  S em2_release_time = S(0.2);       ///< ramp of EM2's torque to 0 once the brake holds [s]
  /// Top travel limit: the highest output position x0 above the reference taken at power-up
  /// (reset) that Up or an upward jog may reach in Transfer [m]; lowering stays allowed. The
  /// prototype's 2.0 m is a ceiling lift's strap travel (bed to the highest transfer height).
  S top_travel = S(2.0);
  /// Overload: upward motion is refused in Transfer while the strap carries more than this x
  /// the rated load (FsmLimits::mass_max g) [-]. Below the strap load at which EM1, at the
  /// transfer speed, falls behind its command (else the EM1 tracking check latches first).
  S overload_factor = S(1.03);
  /// The load cell's full scale [N]: a reading at or above it is saturated (the load is
  /// unknown). In Transfer upward motion is refused and lowering runs at
  /// saturated_speed_fraction x transfer_speed; elsewhere it is force_high (the safe state),
  /// whether or not it exceeds the safety monitor's force limit. A reading more than 1 %
  /// above the full scale is force_high in every mode (no healthy cell reads it).
  S load_cell_full_scale = S(5000);
  S saturated_speed_fraction = S(0.25);  ///< lowering speed on a saturated reading, of
                                         ///< transfer_speed [-]

  /// A complete configuration for actuator `p`: the force-controller preset `a` with `p`'s
  /// limits, a brake calibration for `p`'s brake (the prototype caliper's angles, slope from the
  /// capacity), the predictive detector's gravity, weighing with `p`'s g. Valid whenever `p`
  /// validates and the defaults fit it (validate() says what does not).
  static LiftConfig for_actuator(const ActuatorParams<S>& p,
                                 ForceAlgorithm a = ForceAlgorithm::kDob) noexcept {
    LiftConfig c;
    c.algorithm = a;
    c.actuator = p;
    c.force = ForceControlConfig<S>::preset(a, p);
    c.brake = BrakeCalibration<S>::for_brake(p.brake);
    c.weighing.g = p.g;
    c.predictive.g = p.g;
    const S hf_speed = p.em1.no_load_speed() * p.r / p.R1;
    if (c.transfer_speed > S(0.9) * hf_speed) c.transfer_speed = S(0.9) * hf_speed;
    if (c.recovery_speed > S(0.9) * hf_speed) c.recovery_speed = S(0.9) * hf_speed;
    const S hs = capabilities(p).hs_nominal_force;
    if (c.unloading_force > hs) c.unloading_force = S(0.5) * hs;
    return c;
  }

  /// The prototype: for_actuator(prototype_params(), a).
  static LiftConfig prototype(ForceAlgorithm a = ForceAlgorithm::kDob) noexcept {
    return for_actuator(prototype_params<S>(), a);
  }

  /// Every invalid field of every part, plus the cross-checks between parts (a calibration or
  /// limit that belongs to another actuator is refused, never used).
  Validation validate() const noexcept;

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("actuator", &LiftConfig::actuator, "-", "the actuator (the robot's mechanics)");
    v("algorithm", &LiftConfig::algorithm, "-", "preset `force` was built from (reported)");
    v("force", &LiftConfig::force, "-", "assistance force controller");
    v("brake", &LiftConfig::brake, "-", "servo angle <-> brake torque");
    v("detector_kind", &LiftConfig::detector_kind, "-", "which fall detector");
    v("detector", &LiftConfig::detector, "-", "the paper's speed detector");
    v("predictive", &LiftConfig::predictive, "-", "the predictive detector");
    v("arrest", &LiftConfig::arrest, "-", "arrest sequence (law, a_d, gain k...)");
    v("planner", &LiftConfig::planner, "-", "the planner law's budget and limits");
    v("weighing", &LiftConfig::weighing, "-", "patient weighing in Transfer");
    v("safety", &LiftConfig::safety, "-", "measurement checks");
    v("fsm", &LiftConfig::fsm, "-", "guard tuning");
    v("transfer_speed", &LiftConfig::transfer_speed, "m/s", "Transfer speed at jog = 1");
    v("recovery_speed", &LiftConfig::recovery_speed, "m/s", "FallRecovery's speed limit");
    v("recovery_gain", &LiftConfig::recovery_gain, "1/s", "FallRecovery position loop gain");
    v("recovery_tolerance", &LiftConfig::recovery_tolerance, "m",
      "|x0 - target| counted as arrived");
    v("recovery_settle", &LiftConfig::recovery_settle, "s",
      "arrived and still for this long: RecoveryDone");
    v("unloading_force", &LiftConfig::unloading_force, "N",
      "unloading force after reset (paper: 200 N)");
    v("unloading_rate", &LiftConfig::unloading_rate, "N/s",
      "rate limit of the unloading force set-point");
    v("brake_settle_time", &LiftConfig::brake_settle_time, "s",
      "wait after the servo estimate reached its target");
    v("em2_release_time", &LiftConfig::em2_release_time, "s",
      "ramp of EM2's torque to 0 once the brake holds");
    v("top_travel", &LiftConfig::top_travel, "m",
      "highest output position above the power-up reference that Up or an upward jog reaches");
    v("overload_factor", &LiftConfig::overload_factor, "-",
      "Transfer: upward motion refused while the strap carries more than this x the rated load");
    v("load_cell_full_scale", &LiftConfig::load_cell_full_scale, "N",
      "load cell full scale: a reading at or above it is saturated (Transfer: no upward motion, "
      "slow lowering)");
    v("saturated_speed_fraction", &LiftConfig::saturated_speed_fraction, "-",
      "lowering speed on a saturated load-cell reading, of transfer_speed");
  }
};

/// Everything that follows from a LiftConfig's actuator and calibration, computed once by
/// derive() when a configuration is accepted. The blocks get their limits from here.
template <typename S = double>
struct LiftModel {
  Kinematics<S> kin{};               ///< R1, R2, r
  Capabilities<S> caps{};            ///< HF/HS forces, speeds, inertias, brake force
  FsmLimits<S> fsm{};                ///< the guards' capacities and mass limit
  ArrestPlannerConfig<S> planner{};  ///< the planner law's complete configuration
  S hf_speed = S(0);                 ///< EM1's no-load output speed, transfer/recovery limit [m/s]
  S em1_no_load_speed = S(0);        ///< output-stage limit on |EM1 velocity| [rad/s]
  S em1_peak_torque = S(0);          ///< output-stage limit on |EM1 torque| [N m]
  S em2_peak_torque = S(0);          ///< output-stage limit on |EM2 torque| [N m]
  S brake_max_torque = S(0);         ///< fully closed brake torque of the calibration [N m]
  S g = kGravity<S>;                 ///< gravity, the actuator's (the only one) [m/s^2]

  /// The model of `c` (which should validate: derive() does not check).
  static LiftModel derive(const LiftConfig<S>& c) noexcept {
    const ActuatorParams<S>& p = c.actuator;
    LiftModel md;
    md.kin = Kinematics<S>(p);
    md.caps = capabilities(p);
    md.fsm = FsmLimits<S>::for_actuator(p, c.fsm);
    md.hf_speed = p.em1.no_load_speed() * p.r / p.R1;
    md.em1_no_load_speed = p.em1.no_load_speed();
    md.em1_peak_torque = p.em1.usable_peak_torque();
    md.em2_peak_torque = p.em2.peak_torque;
    md.brake_max_torque = c.brake.max_torque();
    md.g = p.g;
    ArrestPlannerConfig<S>& a = md.planner;
    a.r = p.r;
    a.R2 = p.R2;
    // The planner's capacity: the lower of the calibration's and the nominal capacity (the
    // interlock must not be optimistic); the torque -> angle mapping stays the calibration's.
    const S cal_max = c.brake.max_torque();
    a.brake_torque_max = cal_max < p.brake.max_torque ? cal_max : p.brake.max_torque;
    a.brake_static_ratio = p.brake.static_ratio;
    a.brake_gain = c.brake.k;
    a.servo_speed = c.brake.servo.max_speed;
    a.servo_delay = c.brake.servo.delay;
    a.clearance_angle = c.brake.angle_contact - c.brake.angle_open;
    a.em2_peak_torque = p.em2.peak_torque;
    a.moving_mass = md.caps.hs_reflected_inertia + p.output_mass;
    a.g = p.g;
    const ArrestPlannerTuning<S>& t = c.planner;
    a.mass_margin = t.mass_margin;
    a.budget = t.budget;
    a.distance_margin = t.distance_margin;
    a.a_min = t.a_min;
    a.a_preferred = t.a_preferred;
    a.a_tolerable = t.a_tolerable;
    a.a_absolute = t.a_absolute;
    a.iterations = t.iterations;
    a.brake_tolerance = t.brake_tolerance;
    a.strap_stiffness = t.strap_stiffness;
    return md;
  }
};

template <typename S>
Validation LiftConfig<S>::validate() const noexcept {
  Validation v = actuator.validate();
  v.merge(force.validate());
  brake.validate(v, "lift.brake");
  v.range("lift", "detector_kind", static_cast<int>(detector_kind), 0.0, 1.0, false, false,
          "0 = paper_speed, 1 = predictive");
  detector.validate(v, "lift.detector");
  predictive.validate(v, "lift.predictive");
  arrest.validate(v, "lift.arrest");
  planner.validate(v, "lift.planner");
  weighing.validate(v, "lift.weighing");
  safety.validate(v, "lift.safety");
  fsm.validate(v, "lift.fsm");
  // The lift's own fields, bounded by the actuator's capabilities when it is valid.
  const bool act_ok = actuator.validate().ok();
  const Capabilities<S> caps = act_ok ? capabilities(actuator) : Capabilities<S>{};
  const S hf_speed = act_ok ? actuator.em1.no_load_speed() * actuator.r / actuator.R1 : S(10);
  const S hs_force = act_ok ? caps.hs_nominal_force : S(1e5);
  v.range("lift", "transfer_speed", transfer_speed, 0.0, hf_speed, true, false,
          "must not exceed EM1's no-load output speed");
  v.range("lift", "recovery_speed", recovery_speed, 0.0, hf_speed, true, false,
          "must not exceed EM1's no-load output speed");
  v.range("lift", "recovery_gain", recovery_gain, 0.0, 100.0, true, false);
  v.range("lift", "recovery_tolerance", recovery_tolerance, 0.0, 0.5, true, false);
  v.range("lift", "recovery_settle", recovery_settle, 0.0, 60.0);
  v.range("lift", "unloading_force", unloading_force, 0.0, hs_force, false, false,
          "must lie in [0, the HS line's continuous force]");
  v.range("lift", "unloading_rate", unloading_rate, 0.0, 1e5, true, false);
  v.range("lift", "brake_settle_time", brake_settle_time, 0.0, 10.0);
  v.range("lift", "em2_release_time", em2_release_time, 0.0, 10.0, true, false);
  v.range("lift", "top_travel", top_travel, 0.05, 10.0, false, false,
          "the strap travel above the power-up position, in [0.05, 10] m");
  v.range("lift", "overload_factor", overload_factor, 1.0, 2.0, false, false,
          "x the rated load, in [1, 2]");
  v.range("lift", "saturated_speed_fraction", saturated_speed_fraction, 0.0, 1.0, true, false);
  v.range("lift", "load_cell_full_scale", load_cell_full_scale, 100.0, 1e5, false, false);
  if (!act_ok) return v;  // the cross-checks below compare with a valid actuator

  // Cross-checks: every coupling between the parts and the actuator.
  v.range("lift.weighing", "g", weighing.g, actuator.g, actuator.g, false, false,
          "must equal actuator.g");
  v.range("lift.predictive", "g", predictive.g, actuator.g, actuator.g, false, false,
          "must equal actuator.g");
  // The force controller's limits may be tuned down, never above what this actuator gives.
  const S tau2 = actuator.em2.usable_peak_torque();
  v.range("lift.force_control", "em2_torque_limit", force.em2_torque_limit, 0.0, tau2, true, false,
          "must not exceed actuator.em2's usable peak torque");
  v.range("lift.force_control", "em1_speed_limit", force.em1_speed_limit, 0.0,
          actuator.em1.no_load_speed(), true, false,
          "must not exceed actuator.em1's no-load speed");
  v.range("lift.force_control", "max_feedback_force", force.max_feedback_force, 0.0,
          tau2 * actuator.R2 / actuator.r, true, false,
          "must not exceed the strap force of EM2's peak torque, R2 tau2 / r");
  // The brake calibration must describe this actuator's brake: an identified calibration may
  // differ from the nominal capacity (the prototype identifies 6.59 N m for a nominal 6.0),
  // one from another robot (a 1 N m brake) may not.
  const S cal = brake.max_torque();
  const S cap = actuator.brake.max_torque;
  v.range("lift.brake", "max_torque", cal, S(0.75) * cap, S(1.25) * cap, false, false,
          "the calibration's fully closed torque k (angle_max - angle_contact) must match "
          "actuator.brake.max_torque within 25 % (identified vs nominal)");
  return v;
}

/// The safe command of an unconfigured controller, built from the GIVEN robot's brake
/// description: when `c.brake` (the calibration) validates, safe_command(c.brake) (brake
/// closed at its angle_max, EM1 holding at zero speed, EM2 torque 0). When even the calibration
/// is invalid, no angle of it can be trusted: EM1 holds at zero speed, EM2 torque 0, and the
/// brake servo is sent to the end of its travel if `c.brake.servo.angle_range` is a plausible
/// finite angle in (0, 2 pi], else to 0 rad; brake_torque (intent) is 0. In that case the
/// lift's safety rests on EM1's driver holding (HF is self-locking through the 66:1 gearbox
/// only with power) and on a normally-closed brake where one is fitted: fix the configuration.
/// @rt_safe
template <typename S>
Command<S> safe_command_for(const LiftConfig<S>& c) noexcept {
  if (c.brake.validate().ok()) return safe_command(c.brake);
  Command<S> out;
  out.em1_mode = Em1Mode::kVelocity;
  out.em1_velocity = S(0);
  out.em1_torque = S(0);
  out.em2_torque = S(0);
  out.brake_torque = S(0);
  const S range = c.brake.servo.angle_range;
  out.brake_angle = (is_finite(range) && range > S(0) && range <= S(6.2831853)) ? range : S(0);
  return out;
}

}  // namespace dualmotor
