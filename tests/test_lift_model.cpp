// SPDX-License-Identifier: MIT
// Robots as data: one derived model. Every guard follows the actuator it was derived from; a
// configuration whose parts belong to another robot is refused, never run stale; for_actuator()
// gives a valid configuration for any valid actuator.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "dualmotor/control/lift_controller.hpp"
#include "dualmotor/core/capabilities.hpp"
#include "support/random.hpp"

using dualmotor::ActuatorParams;
using dualmotor::LiftConfig;
using dualmotor::LiftController;
using dualmotor::LiftModel;
using dualmotor::test::Rng;

namespace {

std::string text(const dualmotor::Validation& v) {
  char buf[4096];
  v.format(buf, sizeof buf);
  return buf;
}

template <typename S>
bool names(const dualmotor::Validation& v, const char* section, const char* field) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (std::string(v[i].section) == section && std::string(v[i].field) == field) return true;
  }
  return false;
}

// A random but physically plausible dual-motor actuator (R1 >> R2, motors with kt, R, V).
template <typename S>
ActuatorParams<S> random_actuator(Rng& rng) {
  ActuatorParams<S> p = dualmotor::prototype_params<S>();
  p.R1 = S(rng.uniform(150, 1200));
  p.R2 = S(rng.uniform(6, 40));
  p.r = S(rng.uniform(0.02, 0.08));
  p.output_mass = S(rng.uniform(0.1, 3));
  p.b0 = S(rng.uniform(0, 2));
  p.em1.inertia = S(rng.uniform(5e-6, 1e-4));
  p.em1.torque_constant = S(rng.uniform(0.015, 0.1));
  p.em1.resistance = S(rng.uniform(0.1, 1.5));
  p.em1.supply_voltage = S(rng.uniform(12, 48));
  p.em1.continuous_torque = S(rng.uniform(0.05, 0.5));
  p.em1.peak_torque = p.em1.continuous_torque * S(rng.uniform(1.5, 4));
  p.em1.gearbox_ratio = S(rng.uniform(10, 100));
  p.em1.gearbox_torque_limit = S(rng.uniform(2, 40));
  p.em2.inertia = S(rng.uniform(5e-6, 1e-4));
  p.em2.torque_constant = S(rng.uniform(0.03, 0.2));
  p.em2.resistance = S(rng.uniform(0.1, 1));
  p.em2.supply_voltage = S(rng.uniform(12, 48));
  p.em2.continuous_torque = S(rng.uniform(0.3, 3));
  p.em2.peak_torque = p.em2.continuous_torque * S(rng.uniform(1.2, 3));
  p.brake.max_torque = S(rng.uniform(1, 30));
  p.brake.static_ratio = S(rng.uniform(1, 1.5));
  p.g = S(rng.uniform(9.78, 9.83));
  return p;
}

// Every guard and limit the controller uses, computed here from the actuator alone (the oracle
// is capabilities() and the documented formulas, not LiftModel).
// The brake calibration is measured data, not derived: the output stage limits the brake torque
// to the calibration's fully closed torque, and the planner uses the lower of it and the
// actuator's nominal capacity.
template <typename S>
void check_guards_follow(const LiftController<S>& lc, const ActuatorParams<S>& p) {
  const auto caps = dualmotor::capabilities(p);
  const LiftModel<S>& md = lc.model();
  const double rel = sizeof(S) == 4 ? 1e-5 : 1e-12;
  CHECK(double(md.fsm.hs_capacity) == Approx(double(caps.hs_nominal_force)).epsilon(rel));
  CHECK(double(md.fsm.brake_force) == Approx(double(p.R2 * p.brake.max_torque / p.r)).epsilon(rel));
  const double hold =
      std::min(double(caps.brake_max_force * p.brake.static_ratio), double(caps.hf_max_force));
  CHECK(double(md.fsm.hold_capacity) == Approx(hold).epsilon(rel));
  CHECK(double(md.fsm.mass_max) ==
        Approx(std::min(272.0, double(caps.hf_max_force / p.g))).epsilon(rel));
  CHECK(double(md.fsm.g) == double(p.g));
  CHECK(double(md.g) == double(p.g));
  CHECK(double(lc.safety().force_limit()) == Approx(1.25 * double(caps.hf_max_force)).epsilon(rel));
  CHECK(double(lc.safety().w1_limit()) ==
        Approx(1.5 * double(p.em1.supply_voltage / p.em1.torque_constant)).epsilon(rel));
  CHECK(double(lc.safety().w2_limit()) ==
        Approx(1.5 * double(p.em2.supply_voltage / p.em2.torque_constant)).epsilon(rel));
  CHECK(double(md.em2_peak_torque) == double(p.em2.peak_torque));
  const double cal = double(lc.config().brake.max_torque());
  CHECK(double(md.brake_max_torque) == Approx(cal).epsilon(rel));
  CHECK(
      double(md.planner.brake_force_max()) ==
      Approx(double(p.R2) * std::min(cal, double(p.brake.max_torque)) / double(p.r)).epsilon(rel));
  CHECK(double(md.planner.g) == double(p.g));
  CHECK(double(md.kin.R1) == double(p.R1));
  CHECK(double(md.kin.R2) == double(p.R2));
  CHECK(double(md.kin.r) == double(p.r));
}

}  // namespace

TEST_CASE("the stale-configuration case: a 1 N m brake and R2 = 9 are refused, not run stale",
          "[model][robot]") {
  auto cfg = LiftConfig<double>::prototype();
  cfg.actuator.brake.max_torque = 1.0;
  cfg.actuator.R2 = 9.0;
  const auto v = cfg.validate();
  INFO(text(v));
  REQUIRE_FALSE(v.ok());
  // The prototype's brake calibration (6 N m closed) does not describe a 1 N m brake...
  CHECK(names<double>(v, "lift.brake", "max_torque"));
  // ...and its force limits (981 N of feedback: R2 = 18) exceed what R2 = 9 gives (491 N).
  CHECK(names<double>(v, "lift.force_control", "max_feedback_force"));
  // The controller refuses to run it: unconfigured, Fault, the safe command of THIS robot's
  // (valid) calibration, nothing of the prototype's derived guards.
  LiftController<double> lc(cfg);
  CHECK_FALSE(lc.status().config_valid);
  CHECK(lc.status().mode == dualmotor::Mode::kFault);
  CHECK(lc.status().fault.cause == dualmotor::FaultCause::kInvalidConfig);
  // Re-derived for the new actuator, it runs, and every guard follows the new actuator: the
  // brake holds 9 x 1 / 0.04 = 225 N (not 2700 N), the HS line 290 N (not 580 N).
  const auto fixed = LiftConfig<double>::for_actuator(cfg.actuator);
  const auto fv = fixed.validate();
  INFO(text(fv));
  REQUIRE(fv.ok());
  LiftController<double> lc2(fixed);
  REQUIRE(lc2.status().config_valid);
  CHECK(lc2.model().fsm.brake_force == Approx(225.0));
  CHECK(lc2.model().fsm.hs_capacity == Approx(9 * 1.29 / 0.04));
  check_guards_follow(lc2, cfg.actuator);
  // The mass-exceeds-brake refusal now protects this machine: a 30 kg patient (294 N) is
  // refused because 225 N of brake cannot hold him.
  dualmotor::GuardInputs<double> gi;
  gi.strap_force = 100;
  gi.mass = 30;
  gi.mass_known = true;
  dualmotor::ModeFsm<double> fsm(fixed.fsm, lc2.model().fsm);
  const auto o = fsm.handle(dualmotor::Event::kSwitchToAssistance, gi);
  CHECK(o.refusal.code == dualmotor::RefusalCode::kMassExceedsBrake);
  CHECK(double(o.refusal.limit) == Approx(225.0).epsilon(1e-6));
}

TEMPLATE_TEST_CASE("for_actuator: a valid configuration for any valid actuator; guards follow it",
                   "[model][robot][property]", float, double) {
  using S = TestType;
  Rng rng(20261216);
  const int n = dualmotor::test::random_cases(300);
  int valid_actuators = 0;
  for (int i = 0; i < n; ++i) {
    const ActuatorParams<S> p = random_actuator<S>(rng);
    if (!p.validate().ok()) continue;
    ++valid_actuators;
    const auto cfg = LiftConfig<S>::for_actuator(p);
    const auto v = cfg.validate();
    CAPTURE(i, text(v));
    REQUIRE(v.ok());
    LiftController<S> lc(cfg);
    REQUIRE(lc.status().config_valid);
    check_guards_follow(lc, p);
  }
  CHECK(valid_actuators > n / 2);
}

TEMPLATE_TEST_CASE("every derived guard follows any change of any actuator field",
                   "[model][robot][property]", float, double) {
  using S = TestType;
  // Each actuator field, changed in a valid configuration WITHOUT re-deriving anything: the
  // configuration is either refused (a part belongs to the old actuator) or, when it still
  // validates, every guard the controller uses is the one of the CHANGED actuator.
  using P = ActuatorParams<S>;
  struct Field {
    const char* name;
    S* (*get)(P&);
  };
  const Field fields[] = {
      {"R1", [](P& p) { return &p.R1; }},
      {"R2", [](P& p) { return &p.R2; }},
      {"r", [](P& p) { return &p.r; }},
      {"output_mass", [](P& p) { return &p.output_mass; }},
      {"b0", [](P& p) { return &p.b0; }},
      {"g", [](P& p) { return &p.g; }},
      {"em1.inertia", [](P& p) { return &p.em1.inertia; }},
      {"em1.damping", [](P& p) { return &p.em1.damping; }},
      {"em1.torque_constant", [](P& p) { return &p.em1.torque_constant; }},
      {"em1.resistance", [](P& p) { return &p.em1.resistance; }},
      {"em1.supply_voltage", [](P& p) { return &p.em1.supply_voltage; }},
      {"em1.continuous_torque", [](P& p) { return &p.em1.continuous_torque; }},
      {"em1.peak_torque", [](P& p) { return &p.em1.peak_torque; }},
      {"em1.gearbox_ratio", [](P& p) { return &p.em1.gearbox_ratio; }},
      {"em1.gearbox_torque_limit", [](P& p) { return &p.em1.gearbox_torque_limit; }},
      {"em2.inertia", [](P& p) { return &p.em2.inertia; }},
      {"em2.damping", [](P& p) { return &p.em2.damping; }},
      {"em2.torque_constant", [](P& p) { return &p.em2.torque_constant; }},
      {"em2.resistance", [](P& p) { return &p.em2.resistance; }},
      {"em2.supply_voltage", [](P& p) { return &p.em2.supply_voltage; }},
      {"em2.continuous_torque", [](P& p) { return &p.em2.continuous_torque; }},
      {"em2.peak_torque", [](P& p) { return &p.em2.peak_torque; }},
      {"brake.max_torque", [](P& p) { return &p.brake.max_torque; }},
      {"brake.static_ratio", [](P& p) { return &p.brake.static_ratio; }},
  };
  Rng rng(77);
  int refused = 0, followed = 0;
  const int rounds = dualmotor::test::random_cases(20);
  for (int round = 0; round < rounds; ++round) {
    P base = random_actuator<S>(rng);
    if (!base.validate().ok()) continue;
    const auto cfg0 = LiftConfig<S>::for_actuator(base);
    if (!cfg0.validate().ok()) continue;
    for (const Field& f : fields) {
      for (const double factor : {0.5, 0.9, 1.1, 2.0}) {
        auto cfg = cfg0;
        S* x = f.get(cfg.actuator);
        *x = *x * S(factor);
        CAPTURE(round, f.name, factor);
        if (!cfg.actuator.validate().ok() || !cfg.validate().ok()) {
          LiftController<S> lc(cfg);
          CHECK_FALSE(lc.status().config_valid);
          ++refused;
          continue;
        }
        LiftController<S> lc(cfg);
        REQUIRE(lc.status().config_valid);
        check_guards_follow(lc, cfg.actuator);
        ++followed;
      }
    }
  }
  // Both branches are exercised: the test is not vacuous.
  CHECK(refused > 10);
  CHECK(followed > 100);
}

TEST_CASE("an unconfigured controller never uses another robot's values", "[model][robot]") {
  // A robot whose caliper closes at 1.9 rad with a 12 N m brake, and a typo elsewhere.
  auto cfg = LiftConfig<double>::prototype();
  cfg.actuator.brake.max_torque = 12.0;
  cfg.brake.angle_max = 1.9;
  cfg.brake.k = 12.0 / (1.9 - cfg.brake.angle_contact);
  cfg.recovery_gain = -1;  // invalid
  LiftController<double> lc(cfg);
  REQUIRE_FALSE(lc.status().config_valid);
  const auto c =
      lc.step(dualmotor::Measurements<double>{}, dualmotor::OperatorInput<double>{}, 0.004);
  CHECK(c.brake_angle == 1.9);  // its own closed angle (the prototype's is 2.4)
  CHECK(c.brake_torque == Approx(12.0));
  CHECK(c.em1_velocity == 0.0);
  CHECK(c.em2_torque == 0.0);
  // Requests are not acted on.
  dualmotor::OperatorInput<double> up;
  up.request = dualmotor::Request::kUp;
  const auto c2 = lc.step(dualmotor::Measurements<double>{}, up, 0.004);
  CHECK(c2.em1_velocity == 0.0);
  CHECK(lc.status().mode == dualmotor::Mode::kFault);
}
