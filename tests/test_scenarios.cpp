// SPDX-License-Identifier: MIT
// Scenarios as data: the trajectory builder against closed forms and finite differences, the
// scenario files' kinematics against the biomechanics the spec asks for, validation and the JSON
// loader's error messages (each names the field path).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "dualmotor/core/fields.hpp"
#include "dualmotor/sim/recorder_io.hpp"
#include "dualmotor/sim/runner.hpp"
#include "dualmotor/sim/scenario.hpp"
#include "dualmotor/sim/sim_params.hpp"
#include "dualmotor_sim/scenario_io.hpp"
#include "support/alloc_counter.hpp"
#include "support/repo_file.hpp"

#include <unistd.h>  // getpid: a log file of this process only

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

// ---- The field lists drive the scenario files and the CSV columns ----------------------------
namespace {

// Other values of the same type to try, in order (a small and a large relative change).
std::vector<double> changes(double v) {
  if (v == 0.0) return {0.125, 0.5};
  return {v * (1.0 + 1.0 / 64.0), v * 2.0, v * 0.5};
}
std::vector<bool> changes(bool v) { return {!v}; }
std::vector<std::uint64_t> changes(std::uint64_t v) { return {v + 7}; }
std::vector<dualmotor::ForceAlgorithm> changes(dualmotor::ForceAlgorithm a) {
  return {a == dualmotor::ForceAlgorithm::kPid ? dualmotor::ForceAlgorithm::kOpenLoop
                                               : dualmotor::ForceAlgorithm::kPid};
}

template <typename M>
bool same_bits(const M& a, const M& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

}  // namespace

TEST_CASE("every field of a scenario section is read from and written to the file",
          "[scenario][fields]") {
  const ScenarioLoad base = builtin_scenario("complete_trial");
  REQUIRE(base.ok);
  std::size_t fields = 0, round_trips = 0;
  Scenario::visit_sections([&](const char* section, auto sec_member, const char*) {
    using Sec = std::decay_t<decltype(base.scenario.*sec_member)>;
    Sec::visit_fields([&](const char* name, auto member, const char*, const char*) {
      ++fields;
      std::string text, error;
      bool read_back = false;
      using M = std::decay_t<decltype((base.scenario.*sec_member).*member)>;
      for (const M value : changes((base.scenario.*sec_member).*member)) {
        Scenario s = base.scenario;
        (s.*sec_member).*member = value;
        text = scenario_to_json(s);
        // The writer writes it under its list name.
        const nlohmann::json j = nlohmann::json::parse(text);
        INFO(section << "." << name << " in\n" << text);
        REQUIRE(j.at(section).contains(name));
        // The reader puts it back into the same member.
        const ScenarioLoad back = parse_scenario(text, "t.json");
        if (back.ok) {
          read_back = true;
          CHECK(same_bits((back.scenario.*sec_member).*member, value));
          CHECK(scenario_to_json(back.scenario) == text);
          break;
        }
        error = back.error;
      }
      if (read_back) {
        ++round_trips;
      } else {  // every changed value is invalid: the refusal names this very field
        INFO(error);
        CHECK(error.find(std::string(section) + "." + name) != std::string::npos);
      }
      const nlohmann::json j = nlohmann::json::parse(text);
      // And a file giving it a value of the wrong type is refused naming it.
      nlohmann::json bad = j;
      bad[section][name] = nlohmann::json::array();
      const ScenarioLoad refused = parse_scenario(bad.dump(), "t.json");
      CHECK_FALSE(refused.ok);
      CHECK(refused.error.find(std::string(section) + "." + name + " must be") !=
            std::string::npos);
    });
    // The unknown-key message lists exactly the section's field list (and "note").
    nlohmann::json j = nlohmann::json::parse(scenario_to_json(base.scenario));
    j[section]["no_such_field"] = 1;
    std::string valid;
    Sec::visit_fields([&](const char* name, auto, const char*, const char*) {
      valid += std::string(valid.empty() ? "" : ", ") + name;
    });
    const ScenarioLoad l = parse_scenario(j.dump(), "t.json");
    INFO(l.error);
    CHECK(l.error.find(std::string(section) + ".no_such_field is not a field of " + section +
                       " (valid fields: " + valid + ", note)") != std::string::npos);
  });
  CHECK(fields == dualmotor::field_count<PatientSpec>() + dualmotor::field_count<ControllerSpec>() +
                      dualmotor::field_count<SimSpec>());
  CHECK(round_trips >= fields - 1);  // patient.hanging = true is invalid with phases
}

TEST_CASE("each phase kind and event action reads and writes exactly the fields it uses",
          "[scenario][fields]") {
  for (int k = 0; k <= 5; ++k) {
    Phase p;
    p.kind = static_cast<PhaseKind>(k);
    p.duration = 1.5;
    p.height = p.kind == PhaseKind::kMove ? -0.25 : 0.25;
    Scenario s;
    s.set_name("t");
    s.patient.initial_height = 0.9;
    s.add_phase(p);
    s.sim.duration = 30.0;
    const nlohmann::json j = nlohmann::json::parse(scenario_to_json(s));
    const nlohmann::json& o = j.at("phases").at(0);
    std::set<std::string> in_use{"kind"}, written;
    Phase::visit_fields([&](const char* name, auto member, const char*, const char*) {
      if constexpr (std::is_same_v<decltype(member), double Phase::*>) {
        if (Phase::use(p.kind, member) != FieldUse::kUnused) in_use.insert(name);
        if (Phase::use(p.kind, member) == FieldUse::kRequired) {
          // Without a required field the phase is refused, naming it.
          nlohmann::json bad = j;
          bad["phases"][0].erase(name);
          const ScenarioLoad l = parse_scenario(bad.dump(), "t.json");
          INFO(to_string(p.kind) << ": " << l.error);
          CHECK(l.error.find(std::string("phases[0].") + name + " is required") !=
                std::string::npos);
        }
      }
    });
    for (auto it = o.begin(); it != o.end(); ++it) written.insert(it.key());
    INFO(to_string(p.kind));
    CHECK(written == in_use);
    const ScenarioLoad back = parse_scenario(j.dump(), "t.json");
    INFO(back.error);
    REQUIRE(back.ok);
    CHECK(scenario_to_json(back.scenario) == j.dump(2) + "\n");
  }
  // Hand-written expectations of the file format (docs/scenarios.md), an independent oracle.
  CHECK(Phase::use(PhaseKind::kWalk, &Phase::duration) == FieldUse::kUnused);
  CHECK(Phase::use(PhaseKind::kWalk, &Phase::step_length) == FieldUse::kOptional);
  CHECK(Phase::use(PhaseKind::kHold, &Phase::height) == FieldUse::kUnused);
  CHECK(Phase::use(PhaseKind::kFall, &Phase::residual_support) == FieldUse::kOptional);
  CHECK(OperatorEvent::use(OperatorAction::kReset, &OperatorEvent::value) == FieldUse::kUnused);
  CHECK(OperatorEvent::use(OperatorAction::kSetMass, &OperatorEvent::value) == FieldUse::kRequired);
  for (int a = 0; a <= 5; ++a) {
    Scenario s;
    s.set_name("t");
    OperatorEvent ev;
    ev.time = 2.5;
    ev.action = static_cast<OperatorAction>(a);
    ev.value = ev.action == OperatorAction::kSetMass ? 80.0 : 0.25;
    s.add_event(ev);
    const nlohmann::json j = nlohmann::json::parse(scenario_to_json(s));
    const nlohmann::json& o = j.at("events").at(0);
    CHECK(o.at("time") == 2.5);
    CHECK(o.at("action") == to_string(ev.action));
    CHECK(o.contains("value") == OperatorEvent::has_value(ev.action));
    if (OperatorEvent::has_value(ev.action)) CHECK(o.at("value") == ev.value);
    CHECK(o.size() == (OperatorEvent::has_value(ev.action) ? 3u : 2u));
    const ScenarioLoad back = parse_scenario(j.dump(), "t.json");
    INFO(back.error);
    REQUIRE(back.ok);
    CHECK(same_bits(back.scenario.events[0].value,
                    OperatorEvent::has_value(ev.action) ? ev.value : OperatorEvent{}.value));
  }
}

TEST_CASE("the recorder fills each column from the source its list names", "[recorder][fields]") {
  // Every source value distinct, so a column filled from the wrong member is caught.
  dualmotor::ActuatorTruth t;
  t.time = 1.5;
  t.x0 = 2.5;
  t.v0 = 3.5;
  t.w1 = 4.5;
  t.w2 = 5.5;
  t.em1_contribution = 6.5;
  t.em2_contribution = 7.5;
  t.tau1 = 8.5;
  t.tau2 = 9.5;
  t.force = 10.5;
  t.brake_angle = 11.5;
  t.brake_torque = 12.5;
  t.brake_stuck = true;
  t.patient_y = 13.5;
  t.patient_yd = 14.5;
  dualmotor::Measurements<double> m;
  m.time = 2'000'000;
  m.force = 15.5;
  dualmotor::Command<double> c;
  c.em1_torque = 16.5;
  c.em1_velocity = 17.5;
  c.em2_torque = 18.5;
  c.brake_angle = 19.5;
  Recorder<double> rec(3);
  REQUIRE(rec.record(m, c, &t, 4));
  m.time = 2'250'000;
  REQUIRE(rec.record(m, c, nullptr, 2));  // hardware: no truth
  // The expected value of each column by name (docs/csv_columns.md), written out by hand.
  const std::vector<std::pair<const char*, double>> with_truth = {{"time", 1.5},
                                                                  {"mode", 4},
                                                                  {"x0", 2.5},
                                                                  {"v0", 3.5},
                                                                  {"w1", 4.5},
                                                                  {"w2", 5.5},
                                                                  {"em1_speed", 6.5},
                                                                  {"em2_speed", 7.5},
                                                                  {"tau1", 8.5},
                                                                  {"tau2", 9.5},
                                                                  {"tau1_cmd", 16.5},
                                                                  {"w1_cmd", 17.5},
                                                                  {"tau2_cmd", 18.5},
                                                                  {"force_true", 10.5},
                                                                  {"force_measured", 15.5},
                                                                  {"brake_angle_cmd", 19.5},
                                                                  {"brake_angle", 11.5},
                                                                  {"brake_torque", 12.5},
                                                                  {"brake_stuck", 1},
                                                                  {"patient_y", 13.5},
                                                                  {"patient_yd", 14.5}};
  REQUIRE(with_truth.size() == kColFixedCount);
  const std::set<std::string> measured = {"time",     "mode",           "tau1_cmd",       "w1_cmd",
                                          "tau2_cmd", "force_measured", "brake_angle_cmd"};
  for (std::size_t col = 0; col < kColFixedCount; ++col) {
    INFO("column " << col);
    CHECK(std::string(rec.column_name(col)) == with_truth[col].first);
    CHECK(rec.value(0, col) == with_truth[col].second);
    const double hw = rec.value(1, col);
    if (col == kColTime) {
      CHECK(hw == 0.25);  // seconds since the first row
    } else if (measured.count(with_truth[col].first) != 0) {
      CHECK(hw == (col == kColMode ? 2.0 : with_truth[col].second));
    } else {
      CHECK(std::isnan(hw));  // truth columns on hardware
    }
    const auto info = Recorder<double>::fixed_column(col);
    CHECK(std::strlen(info.unit) > 0);
    CHECK(std::strlen(info.doc) > 0);
  }
  CHECK(rec.column_name(kColFixedCount) == nullptr);
}

TEST_CASE("every CSV column of a scenario run is in its log and in docs/csv_columns.md",
          "[recorder][fields][docs]") {
  ScenarioLoad l = builtin_scenario("complete_trial");
  REQUIRE(l.ok);
  l.scenario.sim.duration = 0.5;
  l.scenario.event_count = 0;
  SimConfig sc;
  REQUIRE(make_sim_config(l.scenario, prototype_sim_config(), sc));
  ScenarioRunner<double> run(l.scenario, sc, dualmotor::LiftConfig<double>::prototype());
  run.run();
  const Recorder<double>& rec = run.recorder();
  REQUIRE(rec.rows() > 10);
  REQUIRE(rec.columns() == kColFixedCount + kRunColumnCount);
  // The runner's columns hold the controller's status and the last command (read directly).
  const auto& st = run.controller().status();
  const std::size_t last = rec.rows() - 1;
  CHECK(rec.value(last, kColFixedCount + kRunMass) == st.patient_mass);
  CHECK(rec.value(last, kColFixedCount + kRunForceDesired) == st.force_desired);
  CHECK(rec.value(last, kColFixedCount + kRunX0Measured) == st.x0);
  CHECK(rec.value(last, kColMode) == static_cast<int>(st.mode));
  // The CSV header: every listed column, in order, then nothing else.
  std::vector<std::string> expected;
  visit_recorder_columns<double>([&](std::size_t, const char* name, const char*, const char*,
                                     const auto&) { expected.emplace_back(name); });
  visit_runner_columns<double>([&](std::size_t, const char* name, const char*, const char*,
                                   const auto&) { expected.emplace_back(name); });
  const std::string path = std::string(std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp") +
                           "/dualmotor_test_csv_columns_" + std::to_string(::getpid()) + ".csv";
  REQUIRE(write_csv(rec, path));
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  std::vector<std::string> got;
  std::stringstream hs(header);
  for (std::string col; std::getline(hs, col, ',');) got.push_back(col);
  CHECK(got == expected);
  std::size_t rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  CHECK(rows == rec.rows());
  in.close();
  std::remove(path.c_str());
  // The documentation table is the generated one, and names every column.
  const std::string text = csv_columns_markdown();
  for (const std::string& name : expected) {
    CHECK(text.find("| `" + name + "` |") != std::string::npos);
  }
  const std::string doc = dualmotor::test::repo_file("docs/csv_columns.md");
  const char* update = std::getenv("DUALMOTOR_UPDATE_DOCS");
  if (update != nullptr && std::string(update) == "1") {
    std::ofstream(doc, std::ios::binary) << text;
  }
  std::ifstream f(doc, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  INFO("regenerate: DUALMOTOR_UPDATE_DOCS=1 tests/test_scenarios \"[docs]\"");
  CHECK((ss.str() == text));
}
