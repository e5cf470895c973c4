// SPDX-License-Identifier: MIT
// Scenarios as data: the trajectory builder against closed forms and finite differences, the
// scenario files' kinematics against the biomechanics the spec asks for, validation and the JSON
// loader's error messages (each names the field path).
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "dualmotor/sim/scenario.hpp"
#include "dualmotor_sim/scenario_io.hpp"
#include "support/alloc_counter.hpp"

using namespace dualmotor::sim;

namespace {

Scenario one_phase(const Phase& p, double y0 = 0.58) {
  Scenario s;
  s.set_name("t");
  s.patient.initial_height = y0;
  s.add_phase(p);
  s.sim.duration = p.length() + 1.0;
  return s;
}

// Samples the built trajectory on a fine grid: extremes of y and v, and the largest mismatch
// between the trajectory's speed and the central difference of its position.
struct Sampled {
  double y_min = 1e9, y_max = -1e9, v_max = 0.0, v_min = 0.0, fd_err = 0.0;
};
Sampled sample(const Trajectory& t, double t0, double t1, double h = 1e-3) {
  Sampled s;
  for (double x = t0; x <= t1; x += h) {
    double y, v, a, yp, vp, ym, vm;
    t.evaluate(x, y, v, a);
    t.evaluate(x + 1e-6, yp, vp, a);
    t.evaluate(x - 1e-6, ym, vm, a);
    s.y_min = std::min(s.y_min, y);
    s.y_max = std::max(s.y_max, y);
    s.v_max = std::max(s.v_max, v);
    s.v_min = std::min(s.v_min, v);
    s.fd_err = std::max(s.fd_err, std::abs((yp - ym) / 2e-6 - v));
  }
  return s;
}

}  // namespace

TEST_CASE("minimum-jerk sit-to-stand matches the quintic's closed form", "[scenario]") {
  Phase p;
  p.kind = PhaseKind::kSitToStand;
  p.duration = 1.8;
  p.height = 0.4;
  const Scenario s = one_phase(p);
  Trajectory t;
  const TrajectoryBuild b = build_trajectory(s, t);
  REQUIRE(b.ok);
  // Quintic y = y0 + h (10 s^3 - 15 s^4 + 6 s^5): half way at mid-phase, peak speed 1.875 h / T.
  double y, v, a;
  t.evaluate(0.9, y, v, a);
  CHECK(y == Approx(0.58 + 0.2).margin(1e-9));
  CHECK(v == Approx(1.875 * 0.4 / 1.8).epsilon(1e-9));
  for (double x = 0.0; x <= 1.8; x += 0.01) {
    const double sx = x / 1.8;
    const double exact =
        0.58 + 0.4 * (10 * std::pow(sx, 3) - 15 * std::pow(sx, 4) + 6 * std::pow(sx, 5));
    t.evaluate(x, y, v, a);
    INFO("t = " << x);
    CHECK(y == Approx(exact).margin(1e-4));
  }
  const Sampled sm = sample(t, 0.0, 2.5);
  CHECK(sm.y_min == Approx(0.58).margin(1e-12));
  CHECK(sm.y_max == Approx(0.98).margin(1e-12));
  CHECK(sm.fd_err < 1e-6);  // speed is the derivative of the position
  CHECK(p.move_peak_speed() == Approx(1.875 * 0.4 / 1.8));
}

TEST_CASE("walking oscillates once per step with zero speed at both ends", "[scenario]") {
  Phase p;
  p.kind = PhaseKind::kWalk;
  p.distance = 4.0;
  p.speed = 0.7;
  p.step_length = 0.5;
  p.amplitude = 0.022;
  const Scenario s = one_phase(p, 0.98);
  Trajectory t;
  const TrajectoryBuild b = build_trajectory(s, t);
  REQUIRE(b.ok);
  CHECK(b.end_time == Approx(4.0 / 0.7));
  const Sampled sm = sample(t, 0.0, b.end_time + 0.5);
  // Peak-to-peak excursion 2 A below the standing height; peak vertical speed about 2 pi f A.
  CHECK(sm.y_max == Approx(0.98).margin(1e-9));
  CHECK(sm.y_min == Approx(0.98 - 2 * 0.022).margin(2e-3));
  const double vpk = 2 * M_PI * (0.7 / 0.5) * 0.022;
  CHECK(std::max(sm.v_max, -sm.v_min) == Approx(vpk).epsilon(0.08));
  CHECK(sm.fd_err < 1e-6);
  double y, v, a;
  t.evaluate(b.end_time, y, v, a);
  CHECK(v == 0.0);
  CHECK(y == Approx(0.98).margin(1e-9));
  // Number of downward zero crossings of y - mean = steps walked (frequency check).
  int minima = 0;
  double prev_v = 0.0;
  for (double x = 0.0; x <= b.end_time; x += 1e-3) {
    t.evaluate(x, y, v, a);
    if (prev_v < 0.0 && v >= 0.0) ++minima;
    prev_v = v;
  }
  CHECK(minima == static_cast<int>(std::round(4.0 / 0.5)));
}

TEST_CASE("building a trajectory does not allocate", "[scenario]") {
  const ScenarioLoad l = builtin_scenario("get_up_and_go");
  REQUIRE(l.ok);
  Trajectory t;
  dualmotor::test::AllocationGuard g;
  const TrajectoryBuild b = build_trajectory(l.scenario, t);
  CHECK(g.count() == 0);
  CHECK(b.ok);
}

TEST_CASE("every embedded scenario loads, validates and round-trips", "[scenario]") {
  const auto names = builtin_scenario_names();
  REQUIRE(names.size() >= 9);
  for (const std::string& n : names) {
    INFO("scenario " << n);
    const ScenarioLoad l = builtin_scenario(n);
    CAPTURE(l.error);
    REQUIRE(l.ok);
    CHECK(std::string(l.scenario.name.data()) == n);
    const ScenarioLoad back = parse_scenario(scenario_to_json(l.scenario), "roundtrip");
    CAPTURE(back.error);
    REQUIRE(back.ok);
    CHECK(scenario_to_json(back.scenario) == scenario_to_json(l.scenario));
    CHECK(l.scenario.patient.mass >= 45.0);
    const double motion_end = l.scenario.phase_start(l.scenario.phase_count);
    CHECK(motion_end <= l.scenario.sim.duration + 1e-9);
  }
}

TEST_CASE("scenario kinematics are those of real movements", "[scenario]") {
  // Sit-to-stand: CoM up 0.35-0.45 m with a peak speed >= 0.35 m/s (SPEC §6); walking: speeds
  // below the paper's 0.3 m/s split; patient masses 45-100 kg for the assistance scenarios.
  for (const char* n : {"sit_to_stand", "stand_to_sit", "get_up_and_go", "complete_trial"}) {
    INFO(n);
    const ScenarioLoad l = builtin_scenario(n);
    REQUIRE(l.ok);
    for (std::size_t i = 0; i < l.scenario.phase_count; ++i) {
      const Phase& p = l.scenario.phases[i];
      if (p.kind == PhaseKind::kSitToStand || p.kind == PhaseKind::kStandToSit) {
        CHECK(p.height >= 0.35);
        CHECK(p.height <= 0.45);
        CHECK(p.move_peak_speed() >= 0.35);
      }
      if (p.kind == PhaseKind::kWalk) CHECK(p.walk_peak_speed() < 0.3);
    }
    CHECK(l.scenario.patient.mass >= 45.0);
    CHECK(l.scenario.patient.mass <= 100.0);
  }
  const ScenarioLoad w = builtin_scenario("walking");
  REQUIRE(w.ok);
  Trajectory t;
  const TrajectoryBuild b = build_trajectory(w.scenario, t);
  REQUIRE(b.ok);
  CHECK(b.peak_speed < 0.3);
  CHECK(b.peak_speed > 0.1);  // still a real oscillation
  // The get-up-and-go course: sit, stand, walk 4 m, sit.
  const ScenarioLoad g = builtin_scenario("get_up_and_go");
  REQUIRE(g.ok);
  double walked = 0.0;
  int ups = 0, downs = 0;
  for (std::size_t i = 0; i < g.scenario.phase_count; ++i) {
    const Phase& p = g.scenario.phases[i];
    if (p.kind == PhaseKind::kWalk) walked += p.distance;
    ups += p.kind == PhaseKind::kSitToStand;
    downs += p.kind == PhaseKind::kStandToSit;
  }
  CHECK(walked == Approx(4.0));
  CHECK(ups == 1);
  CHECK(downs == 1);
  CHECK(builtin_scenario("fall").scenario.fall_time() <
        builtin_scenario("fall").scenario.sim.duration);
}

TEST_CASE("validation names the field path, value and range", "[scenario]") {
  Scenario s;
  s.set_name("bad");
  Phase p;
  s.add_phase(p);
  s.add_phase(p);
  p.duration = -1;
  s.add_phase(p);
  char buf[1024];
  const dualmotor::Validation v = s.validate();
  REQUIRE(v.size() == 1);
  v[0].format(buf, sizeof buf);
  CHECK(std::string(buf) == "phases[2].duration = -1 is outside the valid range (0, 3600]");

  Scenario e;
  e.set_name("events");
  e.sim.duration = 5;
  OperatorEvent a{2.0, OperatorAction::kAssist, 200};
  OperatorEvent b{1.0, OperatorAction::kMove, 0.04};
  e.add_event(a);
  e.add_event(b);
  const dualmotor::Validation ve = e.validate();
  REQUIRE(ve.size() == 1);
  ve[0].format(buf, sizeof buf);
  CHECK(std::string(buf).find("events[1].time = 1") == 0);
  CHECK(std::string(buf).find("time order") != std::string::npos);

  Scenario f;
  f.set_name("after_fall");
  Phase fall;
  fall.kind = PhaseKind::kFall;
  f.add_phase(fall);
  f.add_phase(Phase{});
  f.sim.duration = 100;
  const dualmotor::Validation vf = f.validate();
  REQUIRE(vf.size() == 1);
  vf[0].format(buf, sizeof buf);
  CHECK(std::string(buf).find("scenario.phase_count = 2 is outside the valid range [0, 1]") == 0);

  Scenario r;
  r.set_name("rates");
  r.sim.physics_rate = 1234;
  const dualmotor::Validation vr = r.validate();
  REQUIRE(vr.size() == 1);
  vr[0].format(buf, sizeof buf);
  CHECK(std::string(buf).find("sim.physics_rate = 1234") == 0);
}

TEST_CASE("the JSON loader reports bad input with the field path", "[scenario]") {
  struct Case {
    const char* json;
    const char* expected;  // substring of the message
  };
  const Case cases[] = {
      {R"({"name": "x", "phases": [{"kind": "hold", "duration": 1}, {"kind": "hold", "duration": 1},
          {"kind": "hold", "duration": -1}]})",
       "t.json: phases[2].duration = -1 is outside the valid range (0, 3600]"},
      {R"({"name": "x", "phases": [{"kind": "jump", "duration": 1}]})",
       "phases[0].kind = \"jump\" is not a phase kind"},
      {R"({"name": "x", "phases": [{"kind": "walk", "distance": 4, "speed": 0.5, "duration": 3}]})",
       "phases[0].duration is not a field of a 'walk' phase"},
      {R"({"name": "x", "phases": [{"kind": "walk", "speed": 0.5}]})",
       "phases[0].distance is required"},
      {R"({"name": "x", "patient": {"mass": "heavy"}})",
       "patient.mass must be a number, got a string"},
      {R"({"name": "x", "patient": {"mass": 10}})",
       "patient.mass = 10 is outside the valid range [20, 300]"},
      {R"({"name": "x", "patinet": {}})", "patinet is not a field of a scenario"},
      {R"({"name": "x", "controller": {"algorithm": "magic"}})",
       "controller.algorithm = \"magic\" is not a force controller"},
      {R"({"name": "x", "events": [{"time": 1, "action": "assist"}]})",
       "events[0].value is required"},
      {R"({"name": "x", "events": [{"time": 1, "action": "fly", "value": 1}]})",
       "events[0].action = \"fly\" is not an operator action"},
      {R"({"name": "x", "sim": {"seed": -3}})", "sim.seed must be a non-negative integer"},
      {R"({"phases": []})", "name is required"},
      {"{\"name\": \"x\",\n \"sim\": {\"duration\": 1,,}}", "invalid JSON at line 2"},
      {R"([1, 2])", "the scenario must be a JSON object"},
  };
  for (const Case& c : cases) {
    const ScenarioLoad l = parse_scenario(c.json, "t.json");
    INFO("input: " << c.json << "\nmessage: " << l.error << "\nexpected: " << c.expected);
    CHECK_FALSE(l.ok);
    CHECK(l.error.find(c.expected) != std::string::npos);
  }
  // Several problems are all reported, one per line.
  const ScenarioLoad many =
      parse_scenario(R"({"name": "x", "patient": {"mass": 1}, "sim": {"duration": 0}})", "m.json");
  CHECK(many.error.find("patient.mass") != std::string::npos);
  CHECK(many.error.find("\nm.json: sim.duration") != std::string::npos);
}

TEST_CASE("unknown scenarios and unreadable files are clear errors", "[scenario]") {
  const ScenarioLoad u = builtin_scenario("no_such_scenario");
  CHECK_FALSE(u.ok);
  CHECK(u.error.find("unknown scenario \"no_such_scenario\"") != std::string::npos);
  CHECK(u.error.find("get_up_and_go") != std::string::npos);  // lists the known ones
  const ScenarioLoad f = load_scenario_file("/nonexistent/dir/s.json");
  CHECK_FALSE(f.ok);
  CHECK(f.error.find("/nonexistent/dir/s.json: cannot open") == 0);
  dualmotor::ForceAlgorithm a{};
  CHECK(parse_algorithm("c", a));
  CHECK(a == dualmotor::ForceAlgorithm::kFrictionCompOffset);
  CHECK(parse_algorithm("dob", a));
  CHECK(a == dualmotor::ForceAlgorithm::kDob);
  CHECK_FALSE(parse_algorithm("f", a));
}
