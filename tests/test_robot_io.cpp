// SPDX-License-Identifier: MIT
// Robot description files: robots/*.json against the C++ presets, lossless round trips, every
// field of every field list reachable from JSON, and the error messages (path + valid range).
#include <catch2/catch.hpp>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>

#include "dualmotor/control/filters.hpp"
#include "dualmotor/control/lift_controller.hpp"
#include "dualmotor/core/capabilities.hpp"
#include "dualmotor/core/dynamics.hpp"
#include "dualmotor/core/fields.hpp"
#include "dualmotor_sim/campaign.hpp"
#include "dualmotor_sim/experiments.hpp"
#include "dualmotor_sim/identification.hpp"
#include "dualmotor_sim/robot_io.hpp"
#include "dualmotor_sim/scenario_io.hpp"
#include "support/repo_file.hpp"

using namespace dualmotor;
using namespace dualmotor::sim;

namespace {

using dualmotor::test::repo_file;

// Sets every leaf field of `x` to a value no default has (counter `k` makes each distinct).
template <typename T>
void perturb(T& x, int& k, int& leaves) {
  T::visit_fields([&](const char*, auto mp, const char*, const char*) {
    auto& v = x.*mp;
    using M = std::decay_t<decltype(v)>;
    ++k;
    if constexpr (has_fields_v<M>) {
      perturb(v, k, leaves);
    } else {
      ++leaves;
      if constexpr (std::is_same_v<M, bool>) {
        v = !v;
      } else if constexpr (std::is_enum_v<M>) {
        v = static_cast<M>(static_cast<int>(v) == 0 ? 1 : 0);
      } else if constexpr (std::is_integral_v<M>) {
        v = static_cast<M>(1000 + k);
      } else {
        v = 1000.0 + k + 1.0 / 3.0;  // needs all 17 digits
      }
    }
  });
}

std::string load_error(const std::string& text) {
  const RobotLoad l = parse_robot(text, "t.json");
  CHECK_FALSE(l.ok);
  return l.error;
}

}  // namespace

TEST_CASE("robots/prototype.json is LiftConfig::prototype() + prototype_sim_config()", "[robot]") {
  const RobotLoad l = load_robot_file(repo_file("robots/prototype.json"));
  INFO(l.error);
  REQUIRE(l.ok);
  Robot expected = prototype_robot();
  expected.notes = l.robot.notes;
  std::string diff;
  CHECK(same_robot(l.robot, expected, &diff));
  INFO("first difference: " << diff);
  CHECK(diff.empty());
  // ... and the file is exactly what the saver writes for the prototype.
  CHECK(robot_to_json(l.robot) == robot_to_json(expected));
}

TEST_CASE("robots/alt_333_16.json validates and its lift is for_actuator()", "[robot]") {
  const RobotLoad l = load_robot_file(repo_file("robots/alt_333_16.json"));
  INFO(l.error);
  REQUIRE(l.ok);
  const Robot& r = l.robot;
  CHECK(r.lift.actuator.R1 == 333.0);
  CHECK(r.lift.actuator.R2 == 16.0);
  CHECK(r.lift.actuator.r == 0.05);
  Robot derived = r;
  derived.lift = LiftConfig<double>::for_actuator(r.lift.actuator, r.lift.algorithm);
  std::string diff;
  CHECK(same_robot(r, derived, &diff));
  INFO("first difference: " << diff);
  CHECK(r.lift.validate().ok());
  CHECK(r.sim.validate().ok());
  // The paper's figures for this architecture: 8 kg HS reflected inertia, ~0.81 m/s HS speed.
  const Capabilities<double> c = capabilities(r.lift.actuator);
  CHECK(c.hs_reflected_inertia == Approx(8.0).epsilon(1e-9));
  CHECK(c.hf_max_force / 9.80665 >= 272.0);
}

TEST_CASE("robot files round-trip losslessly", "[robot]") {
  for (const char* f : {"robots/prototype.json", "robots/alt_333_16.json"}) {
    const RobotLoad a = load_robot_file(repo_file(f));
    REQUIRE(a.ok);
    const RobotLoad b = parse_robot(robot_to_json(a.robot), "again");
    INFO(f << ": " << b.error);
    REQUIRE(b.ok);
    std::string diff;
    CHECK(same_robot(a.robot, b.robot, &diff));
    INFO(diff);
    CHECK(robot_to_json(b.robot) == robot_to_json(a.robot));
  }
}

TEST_CASE("every field of every field list is written and read back", "[robot]") {
  Robot r = prototype_robot();
  int k = 0, lift_leaves = 0, sim_leaves = 0;
  perturb(r.lift, k, lift_leaves);
  perturb(r.sim, k, sim_leaves);
  CHECK(lift_leaves == 159);  // update when a field list grows
  CHECK(sim_leaves == 109);
  const std::string text = robot_to_json(r);
  // Every leaf appears in the file once: count the "key": value pairs that are not objects.
  std::size_t pairs = 0;
  for (std::size_t p = text.find("\": "); p != std::string::npos; p = text.find("\": ", p + 1)) {
    if (text[p + 3] != '{' && text[p + 3] != '[') ++pairs;
  }
  // + schema, name and checksum; - sim.plant.actuator.brake.normally_closed (flipped to true in
  // both actuators, so equal to the controller's and not written).
  CHECK(pairs == static_cast<std::size_t>(lift_leaves + sim_leaves) + 3 - 1);
  const RobotLoad l = parse_robot(text, "perturbed", false);
  INFO(l.error);
  REQUIRE(l.ok);
  std::string diff;
  CHECK(same_robot(r, l.robot, &diff));
  INFO("first difference: " << diff);
  CHECK(diff.empty());
  // A field that is not in the file keeps its default: break one on purpose.
  Robot s = l.robot;
  s.sim.load_cell.range += 1.0;
  CHECK_FALSE(same_robot(s, l.robot, &diff));
  CHECK(diff == "sim.load_cell.range");
}

TEST_CASE("robot file errors name the JSON path and the valid range", "[robot]") {
  const std::string base = robot_to_json(prototype_robot());
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = base;
    const auto p = t.find(from);
    REQUIRE(p != std::string::npos);
    t.replace(p, from.size(), to);
    return t;
  };
  CHECK_THAT(load_error(with("\"R1\": 600.0", "\"R1\": -600.0")),
             Catch::Contains("t.json: lift.actuator.R1 = -600 is outside the valid range"));
  CHECK_THAT(load_error(with("\"R1\": 600.0", "\"R1x\": 600.0")),
             Catch::Contains("lift.actuator.R1x is not a field of lift.actuator"));
  CHECK_THAT(load_error(with("\"R1\": 600.0", "\"R1\": 600.0, \"R1\": 601.0")),
             Catch::Contains("lift.actuator.R1 appears twice"));
  CHECK_THAT(load_error(with("\"R1\": 600.0", "\"R1\": 6e999")),
             Catch::Contains("lift.actuator.R1 is outside the double range"));
  CHECK_THAT(load_error(with("\"R1\": 600.0", "\"R1\": \"600\"")),
             Catch::Contains("lift.actuator.R1 must be a number [-]"));
  CHECK_THAT(load_error(with("\"iterations\": 40", "\"iterations\": 99999999999")),
             Catch::Contains("lift.planner.iterations = 99999999999 is outside the valid range"));
  CHECK_THAT(load_error(with("\"iterations\": 40", "\"iterations\": 0")),
             Catch::Contains("lift.planner.iterations = 0 is outside the valid range [1, 200]"));
  CHECK_THAT(load_error(with("\"algorithm\": \"dob\"", "\"algorithm\": \"zz\"")),
             Catch::Contains("lift.algorithm = \"zz\" is not one of"));
  CHECK_THAT(load_error(with("\"dt\": 0.0001", "\"dt\": 1.0")),
             Catch::Contains("sim.plant.dt = 1 is outside the valid range"));
  CHECK_THAT(load_error(with("\"em2_torque_limit\": 2.18", "\"em2_torque_limit\": 9.0")),
             Catch::Contains("lift.force.em2_torque_limit = 9 is outside the valid range"));
  CHECK_THAT(load_error("{\"schema\": 1"), Catch::Contains("t.json: invalid JSON at line 1"));
  CHECK_THAT(load_error("[]"), Catch::Contains("must be a JSON object"));
  CHECK_THAT(load_robot_file("/nonexistent/r.json").error,
             Catch::Contains("cannot open the robot file"));
}

TEST_CASE("a minimal robot file: missing lift fields follow the actuator", "[robot]") {
  const std::string text = R"({"schema": "dualmotor.robot/1", "name": "mini",
    "lift": {"actuator": {"R1": 333, "R2": 16, "r": 0.05}}, "sim": {}})";
  const RobotLoad l = parse_robot(text, "mini", false);
  INFO(l.error);
  REQUIRE(l.ok);
  ActuatorParams<double> p = prototype_params<double>();
  p.R1 = 333;
  p.R2 = 16;
  p.r = 0.05;
  Robot expected = l.robot;
  expected.lift = LiftConfig<double>::for_actuator(p);
  expected.sim.plant.actuator = p;
  std::string diff;
  CHECK(same_robot(l.robot, expected, &diff));
  INFO(diff);
}

TEST_CASE("the prototype file runs exactly the built-in prototype", "[robot]") {
  const RobotLoad l = load_robot_file(repo_file("robots/prototype.json"));
  REQUIRE(l.ok);
  const Identification id = robot_identification(l.robot);
  const Identification& ref = prototype_identification();
  CHECK(id.friction.fit.params.b == ref.friction.fit.params.b);
  CHECK(id.friction.fit.params.c == ref.friction.fit.params.c);
  CHECK(id.friction.fit.params.d == ref.friction.fit.params.d);
  CHECK(id.brake.calibration.k == ref.brake.calibration.k);
  const ScenarioLoad s = builtin_scenario("complete_trial");
  REQUIRE(s.ok);
  for (const AlgorithmName& n : kAlgorithmNames) {
    Scenario sc = s.scenario;
    sc.controller.algorithm = n.algorithm;
    Robot a = l.robot, b = l.robot;
    a.lift = lift_config_for(sc, ref, &l.robot);
    b.lift = lift_config_for(sc, ref);
    std::string diff;
    const bool same = same_robot(a, b, &diff);
    INFO(n.name << ": first difference " << diff);
    CHECK(same);
  }
}

// ---- Every data member of every listed struct is in its field list ----------------------------
// The number of data members of an aggregate, found by brace-initialising it from N values that
// convert to anything: the largest N that compiles. It does not read the field lists, so a member
// added to a struct without its list entry makes the counts differ.
namespace arity {

struct AnyValue {
  template <typename T>
  operator T() const;  // NOLINT: unevaluated only
};

template <typename T, typename Seq, typename = void>
struct braces_ok : std::false_type {};
template <typename T, std::size_t... I>
struct braces_ok<T, std::index_sequence<I...>,
                 std::void_t<decltype(T{(static_cast<void>(I), AnyValue{})...})>> : std::true_type {
};

template <typename T, std::size_t N = 0>
constexpr std::size_t members() {
  if constexpr (braces_ok<T, std::make_index_sequence<N + 1>>::value) {
    return members<T, N + 1>();
  } else {
    return N;
  }
}

template <typename T>
void check(const char* name, std::size_t unlisted = 0) {
  static_assert(std::is_aggregate_v<T>, "the member count needs an aggregate");
  INFO(name << ": " << members<T>() << " data members, " << field_count<T>() << " listed, "
            << unlisted << " deliberately unlisted");
  CHECK(members<T>() == field_count<T>() + unlisted);
}

}  // namespace arity

TEST_CASE("every data member of every bound struct is in its field list", "[robot][fields]") {
  using S = double;
#define DM_CHECK_FIELDS(...) arity::check<__VA_ARGS__>(#__VA_ARGS__)
  // Config structs (robot files, bindings, docs/parameters.md).
  DM_CHECK_FIELDS(MotorParams<S>);
  DM_CHECK_FIELDS(BrakeParams<S>);
  DM_CHECK_FIELDS(ActuatorParams<S>);
  DM_CHECK_FIELDS(TanhFriction<S>);
  DM_CHECK_FIELDS(LuGreConfig<S>);
  DM_CHECK_FIELDS(PidConfig<S>);
  DM_CHECK_FIELDS(ForceControlConfig<S>);
  DM_CHECK_FIELDS(ServoParams<S>);
  DM_CHECK_FIELDS(BrakeCalibration<S>);
  DM_CHECK_FIELDS(FallDetectorConfig<S>);
  DM_CHECK_FIELDS(PredictiveFallDetectorConfig<S>);
  DM_CHECK_FIELDS(BrakeLawConfig<S>);
  DM_CHECK_FIELDS(FallArrestConfig<S>);
  DM_CHECK_FIELDS(ArrestPlannerTuning<S>);
  DM_CHECK_FIELDS(WeighingConfig<S>);
  DM_CHECK_FIELDS(FsmConfig<S>);
  DM_CHECK_FIELDS(SafetyConfig<S>);
  DM_CHECK_FIELDS(LiftConfig<S>);
  DM_CHECK_FIELDS(StrapConfig);
  DM_CHECK_FIELDS(LineFrictionConfig);
  DM_CHECK_FIELDS(BrakeServoConfig);
  DM_CHECK_FIELDS(TorqueLoopConfig);
  DM_CHECK_FIELDS(Em1DriverConfig);
  DM_CHECK_FIELDS(PatientConfig);
  arity::check<PlantConfig>("PlantConfig", 1);  // + trajectory: the scenario's, not the robot's
  DM_CHECK_FIELDS(EncoderConfig);
  DM_CHECK_FIELDS(LoadCellConfig);
  DM_CHECK_FIELDS(SimConfig);
  DM_CHECK_FIELDS(FirstOrderConfig<S>);
  DM_CHECK_FIELDS(DerivativeConfig<S>);
  DM_CHECK_FIELDS(SecondOrderConfig<S>);
  DM_CHECK_FIELDS(CoulombViscous<S>);
  DM_CHECK_FIELDS(Stribeck<S>);
  // Inputs, outputs and status structs (bindings).
  DM_CHECK_FIELDS(Measurements<S>);
  DM_CHECK_FIELDS(Command<S>);
  DM_CHECK_FIELDS(DynamicsInput<S>);
  DM_CHECK_FIELDS(FitResult<S>);
  DM_CHECK_FIELDS(PidOutput<S>);
  DM_CHECK_FIELDS(ForceControlInput<S>);
  DM_CHECK_FIELDS(ForceControlOutput<S>);
  DM_CHECK_FIELDS(ServoPulse<S>);
  DM_CHECK_FIELDS(BrakeAngle<S>);
  DM_CHECK_FIELDS(BrakeFit<S>);
  DM_CHECK_FIELDS(FallDetection<S>);
  DM_CHECK_FIELDS(BrakeLawOutput<S>);
  arity::check<FallArrestInput<S>>("FallArrestInput", 1);  // + servo: a pointer, not data
  DM_CHECK_FIELDS(FallArrestOutput<S>);
  DM_CHECK_FIELDS(ArrestPlan<S>);
  DM_CHECK_FIELDS(WeighingResult<S>);
  DM_CHECK_FIELDS(Refusal);
  DM_CHECK_FIELDS(FsmLimits<S>);
  DM_CHECK_FIELDS(GuardInputs<S>);
  DM_CHECK_FIELDS(FsmOutcome);
  DM_CHECK_FIELDS(SafetyFault);
  DM_CHECK_FIELDS(OperatorInput<S>);
  DM_CHECK_FIELDS(LiftStatus<S>);
  DM_CHECK_FIELDS(Capabilities<S>);
  DM_CHECK_FIELDS(Transition);  // Kinematics (not an aggregate): tests/python/test_robot_io.py
  // Scenarios, identification and experiments (bindings).
  DM_CHECK_FIELDS(Phase);
  DM_CHECK_FIELDS(OperatorEvent);
  DM_CHECK_FIELDS(PatientSpec);
  DM_CHECK_FIELDS(ControllerSpec);
  DM_CHECK_FIELDS(SimSpec);
  DM_CHECK_FIELDS(TrajectoryBuild);
  DM_CHECK_FIELDS(FrictionSweepOptions);
  DM_CHECK_FIELDS(FrictionPoint);
  DM_CHECK_FIELDS(FrictionIdentification);
  DM_CHECK_FIELDS(BrakeSweepOptions);
  DM_CHECK_FIELDS(BrakePoint);
  DM_CHECK_FIELDS(BrakeIdentification);
  DM_CHECK_FIELDS(Identification);
  DM_CHECK_FIELDS(AssistanceStats);
  DM_CHECK_FIELDS(FallStats);
  DM_CHECK_FIELDS(TrialResult);
  DM_CHECK_FIELDS(Participant);
  DM_CHECK_FIELDS(FidelityRow);
  DM_CHECK_FIELDS(FallRow);
  // Robot files and the campaign (bindings, the manifest, the .npy columns).
  DM_CHECK_FIELDS(Robot);
  DM_CHECK_FIELDS(CampaignSample);
  DM_CHECK_FIELDS(CampaignOutcome);
  // + seed, set, law, detector (parsed on their own: an integer, enumerations) and robot (a
  // pointer to a robot file's contents).
  arity::check<CampaignOptions>("CampaignOptions", 5);
#undef DM_CHECK_FIELDS
}

TEST_CASE("the campaign on the prototype robot is the campaign without a robot", "[robot]") {
  // `dualmotor campaign` always passes its robot (default: the prototype): the records must be
  // those of the built-in prototype, bit for bit, for both sets and both laws.
  const Robot proto = prototype_robot();
  const Identification& id = prototype_identification();
  for (CampaignSet set : {CampaignSet::kFalls, CampaignSet::kNormal}) {
    for (CampaignLaw law : {CampaignLaw::kPaper, CampaignLaw::kPlanner}) {
      CampaignOptions a;
      a.set = set;
      a.law = law;
      CampaignOptions b = a;
      b.robot = &proto;
      for (std::uint64_t i = 0; i < 2; ++i) {
        const CampaignSample s = make_campaign_sample(a, i);
        const CampaignRecord ra = run_campaign_sample(a, s, id);
        const CampaignRecord rb = run_campaign_sample(b, s, id);
        CHECK(std::memcmp(&ra, &rb, sizeof ra) == 0);
      }
    }
  }
}
