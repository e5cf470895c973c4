// SPDX-License-Identifier: MIT
// Hostile input to the JSON loaders (issue 13, "Bad input"): numbers beyond the double range,
// duplicate keys, out-of-range enumerations, nesting and size beyond the limits. Each gives a
// clear error that names the file and the field; none throws, none is mapped to another value.
// Also the regressions the fuzzers found (tests/fuzz/).
#include <catch2/catch.hpp>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

#include "dualmotor/sim/runner.hpp"
#include "dualmotor_sim/experiments.hpp"
#include "dualmotor_sim/identification.hpp"
#include "dualmotor_sim/robot_io.hpp"
#include "dualmotor_sim/scenario_io.hpp"

using dualmotor::sim::parse_robot;
using dualmotor::sim::parse_scenario;

namespace {

const char* kScenario = R"({"name": "s", "phases": [{"kind": "hold", "duration": 1}]})";

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string minimal_robot(const std::string& lift_extra) {
  return R"({"schema": "dualmotor.robot/1", "name": "r", "lift": {"actuator": {})" + lift_extra +
         R"(}, "sim": {}})";
}

}  // namespace

TEST_CASE("scenario JSON: the reference file loads", "[bad_input]") {
  const auto r = parse_scenario(kScenario, "s.json");
  CHECK(r.ok);
  CHECK(r.error.empty());
}

TEST_CASE("scenario JSON: numbers beyond the double range name the file and the field",
          "[bad_input]") {
  for (const char* number : {"1e400", "-1e400", "1e309"}) {
    INFO(number);
    const std::string text =
        std::string(R"({"name": "s", "sim": {"duration": )") + number + R"(}, "phases": []})";
    dualmotor::sim::ScenarioLoad r;
    REQUIRE_NOTHROW(r = parse_scenario(text, "big.json"));
    CHECK_FALSE(r.ok);
    CHECK(r.error.rfind("big.json: ", 0) == 0);
    CHECK(contains(r.error, "sim.duration"));
    CHECK(contains(r.error, "outside the double range"));
  }
}

TEST_CASE("scenario JSON: duplicate keys are refused, never resolved silently", "[bad_input]") {
  const auto top = parse_scenario(
      R"({"name": "a", "name": "b", "phases": [{"kind": "hold", "duration": 1}]})", "d.json");
  CHECK_FALSE(top.ok);
  CHECK(contains(top.error, "d.json: name appears twice"));
  const auto inner = parse_scenario(
      R"({"name": "a", "sim": {"duration": 2, "duration": 9}, "phases": []})", "d.json");
  CHECK_FALSE(inner.ok);
  CHECK(contains(inner.error, "sim.duration appears twice"));
  // The same key in two different objects is not a duplicate.
  const auto two = parse_scenario(
      R"({"name": "a", "phases": [{"kind": "hold", "duration": 1},
                                  {"kind": "hold", "duration": 2}]})",
      "ok.json");
  CHECK(two.ok);
}

TEST_CASE("scenario JSON: unknown enumeration names are refused, not mapped", "[bad_input]") {
  const auto kind =
      parse_scenario(R"({"name": "s", "phases": [{"kind": "jump", "duration": 1}]})", "e.json");
  CHECK_FALSE(kind.ok);
  CHECK(contains(kind.error, "phases[0].kind = \"jump\" is not a phase kind"));
  const auto action = parse_scenario(
      R"({"name": "s", "phases": [{"kind": "hold", "duration": 1}],
          "events": [{"time": 0.5, "action": "fly"}]})",
      "e.json");
  CHECK_FALSE(action.ok);
  CHECK(contains(action.error, "events[0].action = \"fly\""));
  const auto algo =
      parse_scenario(R"({"name": "s", "controller": {"algorithm": "f"}, "phases": []})", "e.json");
  CHECK_FALSE(algo.ok);
  CHECK(contains(algo.error, "controller.algorithm = \"f\""));
  // A number where a name is expected is a type error, never an index into the enumeration.
  const auto num =
      parse_scenario(R"({"name": "s", "phases": [{"kind": 0, "duration": 1}]})", "e.json");
  CHECK_FALSE(num.ok);
  CHECK(contains(num.error, "phases[0].kind must be a string"));
}

TEST_CASE("JSON loaders: nesting depth and size are limited", "[bad_input]") {
  std::string deep = R"({"name": "s", "note": )";
  for (int i = 0; i < 40; ++i) deep += "[";
  for (int i = 0; i < 40; ++i) deep += "]";
  deep += "}";
  const auto s = parse_scenario(deep, "deep.json");
  CHECK_FALSE(s.ok);
  CHECK(contains(s.error, "deep.json: nesting deeper than 32 levels"));
  const auto r = parse_robot(deep, "deep.json");
  CHECK_FALSE(r.ok);
  CHECK(contains(r.error, "deep.json: nesting deeper than 32 levels"));
  // Brackets inside strings do not count.
  std::string quoted = R"({"name": "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[", "phases": []})";
  CHECK_FALSE(contains(parse_scenario(quoted, "q.json").error, "nesting"));

  const std::string huge = R"({"name": "s", "description": ")" + std::string(2u << 20, 'x') + "\"}";
  const auto h = parse_scenario(huge, "huge.json");
  CHECK_FALSE(h.ok);
  CHECK(contains(h.error, "huge.json: the file has"));
  CHECK(contains(h.error, "at most 1048576"));
  // A file that large is refused before it is read whole.
  const std::string path = "test_bad_input_huge.json";
  {
    std::ofstream f(path, std::ios::binary);
    f << huge;
  }
  const auto hf = dualmotor::sim::load_scenario_file(path);
  CHECK_FALSE(hf.ok);
  CHECK(contains(hf.error, path + ": the file is larger than 1048576 bytes"));
  const auto hr = dualmotor::sim::load_robot_file(path);
  CHECK_FALSE(hr.ok);
  CHECK(contains(hr.error, path + ": the file is larger than 1048576 bytes"));
  std::remove(path.c_str());
}

TEST_CASE("robot JSON: out-of-range numbers, duplicates and enumerations", "[bad_input]") {
  // (unstamped: accepted only when allowed explicitly, docs/robots.md "Checksum")
  const auto ok =
      parse_robot(minimal_robot(""), "r.json", true, dualmotor::sim::ChecksumRule::kAllowMissing);
  REQUIRE(ok.ok);
  const auto big = parse_robot(minimal_robot(R"(, "transfer_speed": 1e400)"), "r.json");
  CHECK_FALSE(big.ok);
  CHECK(contains(big.error, "r.json: lift.transfer_speed is outside the double range"));
  const auto dup =
      parse_robot(minimal_robot(R"(, "transfer_speed": 0.01, "transfer_speed": 0.02)"), "r.json");
  CHECK_FALSE(dup.ok);
  CHECK(contains(dup.error, "lift.transfer_speed appears twice"));
  const auto en = parse_robot(minimal_robot(R"(, "detector_kind": "psychic")"), "r.json");
  CHECK_FALSE(en.ok);
  CHECK(contains(en.error, "lift.detector_kind = \"psychic\" is not one of"));
  const auto en_num = parse_robot(minimal_robot(R"(, "detector_kind": 1)"), "r.json");
  CHECK_FALSE(en_num.ok);
  CHECK(contains(en_num.error, "lift.detector_kind must be one of"));
  // A value that validates field by field but whose range is absurd is refused by validate().
  const auto cap = parse_robot(
      R"({"schema": "dualmotor.robot/1", "name": "r",
          "lift": {"actuator": {"brake": {"max_torque": 1e308}}}, "sim": {}})",
      "r.json");
  CHECK_FALSE(cap.ok);
  CHECK(contains(cap.error, "lift.actuator.brake.max_torque = 1e+308 is outside the valid range"));
}

TEST_CASE(
    "scenario JSON: within-range scenarios that need tens of GB or hours are refused up "
    "front with the estimate",
    "[bad_input]") {
  // Every field is within its range: one hour at the fastest control and physics rates.
  const auto big = parse_scenario(
      R"({"name": "long", "sim": {"duration": 3600, "control_rate": 20000, "physics_rate": 1e6},
          "phases": [{"kind": "hold", "duration": 3600}]})",
      "long.json");
  CHECK_FALSE(big.ok);
  CHECK(contains(big.error,
                 "long.json: sim.duration = 3600 s at sim.control_rate = 20000 Hz: "
                 "the log would need"));
  CHECK(contains(big.error, "GB"));
  CHECK(contains(big.error, "3.6e+09 physics steps"));
  // The estimate is the log's real size: rows x columns x 8 bytes, so half the limit passes.
  const double row = static_cast<double>(
      (dualmotor::sim::kColFixedCount + dualmotor::sim::kRunColumnCount) * sizeof(double));
  const double ok_seconds = 0.5 * dualmotor::sim::kMaxLogBytes / row / 1000.0;
  dualmotor::sim::Scenario s = parse_scenario(kScenario, "s.json").scenario;
  s.sim.control_rate = 1000.0;
  s.sim.physics_rate = 1000.0;
  s.sim.duration = ok_seconds;
  CHECK(dualmotor::sim::scenario_cost_error(s).empty());
  s.sim.duration = 2.0 * ok_seconds + 1.0;
  CHECK(contains(dualmotor::sim::scenario_cost_error(s), "the log would need"));
  // run_trial refuses it too (any caller, e.g. Python), before allocating the log.
  dualmotor::sim::TrialOptions opt;
  const dualmotor::sim::Identification id{};
  CHECK_THROWS_AS(dualmotor::sim::run_trial(s, id, opt), std::invalid_argument);
}
