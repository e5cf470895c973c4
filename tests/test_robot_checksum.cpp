// SPDX-License-Identifier: MIT
// Robot files' checksums (issue 13, case 25): every shipped robot carries the CRC-32 of its lift
// configuration and it verifies; any single field edit without re-stamping is refused (every
// leaf of the lift config, edits drawn from a fixed seed) with a message naming the field, the
// value found and the value expected; re-stamping restores it; round trips keep it; a missing
// or malformed checksum is refused unless explicitly allowed; the host's number is the one the
// firmware computes over the same configuration stored as floats.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "dualmotor/control/config_checksum.hpp"
#include "dualmotor/core/fields.hpp"
#include "dualmotor_sim/robot_io.hpp"
#include "support/repo_file.hpp"

using namespace dualmotor;
using namespace dualmotor::sim;
using dualmotor::test::repo_file;

namespace {

// The command that re-stamps the shipped robots (printed when one is stale).
constexpr const char* kRestamp =
    "re-stamp the shipped robots after an intentional lift config change: "
    "build/<dir>/src/dualmotor robot --stamp robots/*.json";

std::vector<std::string> shipped_robots() {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(repo_file("robots"))) {
    if (e.is_regular_file() && e.path().extension() == ".json") out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Number of leaves of `x`'s field lists.
template <typename T>
int count_leaves(const T& x) {
  int n = 0;
  T::visit_fields([&](const char*, auto mp, const char*, const char*) {
    using M = std::decay_t<decltype(x.*mp)>;
    if constexpr (has_fields_v<M>) {
      n += count_leaves(x.*mp);
    } else {
      ++n;
    }
  });
  return n;
}

// Edits leaf number `target` of `x` (depth-first order) by an amount a float can see; `path`
// gets its name. Doubles: x (1 + e), e in [1 %, 20 %] from `rng` (0 -> e, inf -> 1e3);
// integers + 1; booleans flipped; enumerations 0 <-> 1 (every enumeration has both).
template <typename T>
void edit_leaf(T& x, int target, int& k, std::mt19937_64& rng, std::string& path,
               const std::string& prefix) {
  T::visit_fields([&](const char* name, auto mp, const char*, const char*) {
    auto& v = x.*mp;
    using M = std::decay_t<decltype(v)>;
    const std::string p = prefix + "." + name;
    if constexpr (has_fields_v<M>) {
      edit_leaf(v, target, k, rng, path, p);
    } else {
      if (k++ != target) return;
      path = p;
      if constexpr (std::is_same_v<M, bool>) {
        v = !v;
      } else if constexpr (std::is_enum_v<M>) {
        v = static_cast<M>(static_cast<int>(v) == 0 ? 1 : 0);
      } else if constexpr (std::is_integral_v<M>) {
        v = static_cast<M>(v + 1);
      } else {
        const double e = std::uniform_real_distribution<double>(0.01, 0.2)(rng);
        v = v == 0.0 ? e : (std::isinf(v) ? 1e3 : v * (1.0 + e));
      }
    }
  });
}

// Every leaf of a double config copied into a float config (the firmware's stored form).
template <typename D, typename F>
void to_float(const D& d, F& f) {
  std::vector<double> leaves;
  auto collect = [&](const auto& self, const auto& x) -> void {
    using X = std::decay_t<decltype(x)>;
    X::visit_fields([&](const char*, auto mp, const char*, const char*) {
      using M = std::decay_t<decltype(x.*mp)>;
      if constexpr (has_fields_v<M>) {
        self(self, x.*mp);
      } else if constexpr (std::is_floating_point_v<M>) {
        leaves.push_back(x.*mp);
      }
    });
  };
  collect(collect, d);
  std::size_t i = 0;
  auto assign = [&](const auto& self, auto& x, const auto& dx) -> void {
    using X = std::decay_t<decltype(x)>;
    using DX = std::decay_t<decltype(dx)>;
    X::visit_fields([&](const char* name, auto mp, const char*, const char*) {
      using M = std::decay_t<decltype(x.*mp)>;
      if constexpr (has_fields_v<M>) {
        // The same member of the double struct, by name.
        DX::visit_fields([&](const char* dn, auto dmp, const char*, const char*) {
          using DM = std::decay_t<decltype(dx.*dmp)>;
          if constexpr (has_fields_v<DM>) {
            if (std::string(dn) == name) self(self, x.*mp, dx.*dmp);
          }
        });
      } else if constexpr (std::is_floating_point_v<M>) {
        x.*mp = static_cast<M>(leaves[i++]);
      } else {
        DX::visit_fields([&](const char* dn, auto dmp, const char*, const char*) {
          using DM = std::decay_t<decltype(dx.*dmp)>;
          if constexpr (std::is_same_v<DM, M>) {
            if (std::string(dn) == name) x.*mp = dx.*dmp;
          }
        });
      }
    });
  };
  assign(assign, f, d);
  REQUIRE(i == leaves.size());
}

std::string with_checksum(std::string text, std::uint32_t c) {
  const std::string key = "\"checksum\": \"";
  const auto p = text.find(key);
  REQUIRE(p != std::string::npos);
  text.replace(p + key.size(), 10, checksum_text(c));
  return text;
}

}  // namespace

TEST_CASE("every shipped robot carries its lift configuration's checksum, and it verifies",
          "[robot][checksum]") {
  const std::vector<std::string> files = shipped_robots();
  REQUIRE(files.size() >= 3);
  for (const std::string& f : files) {
    const RobotLoad l = load_robot_file(f);
    INFO(f << ": " << l.error << "\n" << kRestamp);
    CHECK(l.ok);
    CHECK(l.stamped);
    CHECK(l.stamp == l.checksum);
    CHECK(l.checksum == config_checksum(l.robot.lift));
    CHECK(l.warning.empty());
  }
}

TEST_CASE("the robot file's checksum is the firmware's: the lift config stored as floats",
          "[robot][checksum]") {
  for (const std::string& f : shipped_robots()) {
    const RobotLoad l = load_robot_file(f);
    REQUIRE(l.ok);
    LiftConfig<float> stored = LiftConfig<float>::prototype();
    to_float(l.robot.lift, stored);
    INFO(f);
    CHECK(config_checksum(stored) == l.checksum);
    // and the firmware's own check (LiftController(cfg, checksum)) accepts it.
    Validation v;
    check_config_checksum(stored, l.stamp, v);
    CHECK(v.ok());
  }
}

TEST_CASE("any single lift field edited without re-stamping is refused, naming both values",
          "[robot][checksum]") {
  std::mt19937_64 rng(2513);
  int edits = 0;
  for (const std::string& f : shipped_robots()) {
    const RobotLoad l = load_robot_file(f);
    REQUIRE(l.ok);
    const std::string stamp = checksum_text(l.stamp);
    const int leaves = count_leaves(l.robot.lift);
    REQUIRE(leaves > 100);
    for (int target = 0; target < leaves; ++target) {
      Robot r = l.robot;
      int k = 0;
      std::string path;
      edit_leaf(r.lift, target, k, rng, path, "lift");
      // The edited robot as a file that still carries the old stamp.
      const std::string text = with_checksum(robot_to_json(r), l.stamp);
      const RobotLoad bad = parse_robot(text, "edited.json");
      const std::string expected = checksum_text(robot_checksum(r));
      INFO(f << ": " << path << " edited; " << bad.error);
      REQUIRE(expected != stamp);
      CHECK_FALSE(bad.ok);
      CHECK_THAT(bad.error,
                 Catch::Contains("edited.json: checksum = \"" + stamp +
                                 "\" (found in the file) but expected \"" + expected + "\""));
      CHECK_THAT(bad.error, Catch::Contains("dualmotor robot --stamp edited.json"));
      // ... refused with an explicit allowance for unstamped files too; re-stamped, it loads
      // (when the edit itself is valid) with the new checksum.
      CHECK_FALSE(parse_robot(text, "edited.json", true, ChecksumRule::kAllowMissing).ok);
      const RobotLoad unchecked = parse_robot(text, "edited.json", true, ChecksumRule::kIgnore);
      if (unchecked.ok) {
        const RobotStamp s = stamp_robot_text(text, "edited.json");
        REQUIRE(s.ok);
        CHECK(s.changed);
        CHECK(checksum_text(s.checksum) == expected);
        CHECK(parse_robot(s.text, "restamped.json").ok);
        CHECK(s.text == robot_to_json(r));  // only the checksum's 8 digits changed
      }
      ++edits;
    }
  }
  CHECK(edits >= 3 * 140);
}

TEST_CASE("checksum round trips, stamping and a missing or malformed checksum",
          "[robot][checksum]") {
  const Robot proto = prototype_robot();
  const std::string text = robot_to_json(proto);
  const RobotLoad a = parse_robot(text, "p.json");
  REQUIRE(a.ok);
  CHECK(a.stamp == robot_checksum(proto));
  CHECK(robot_to_json(a.robot) == text);
  // Stamping a stamped file changes nothing.
  const RobotStamp same = stamp_robot_text(text, "p.json");
  REQUIRE(same.ok);
  CHECK_FALSE(same.changed);
  CHECK(same.text == text);
  // Without a checksum: refused, with the value to stamp and the command.
  const std::string key = ",\n  \"checksum\": \"" + checksum_text(a.stamp) + "\"";
  const auto p = text.find(key);
  REQUIRE(p != std::string::npos);
  const std::string unstamped = std::string(text).erase(p, key.size());
  const RobotLoad m = parse_robot(unstamped, "u.json");
  CHECK_FALSE(m.ok);
  CHECK_THAT(m.error, Catch::Contains("u.json: checksum is missing (expected \"" +
                                      checksum_text(a.stamp) + "\""));
  CHECK_THAT(m.error, Catch::Contains("dualmotor robot --stamp u.json"));
  // ... accepted only when explicitly allowed, with a warning.
  const RobotLoad w = parse_robot(unstamped, "u.json", true, ChecksumRule::kAllowMissing);
  REQUIRE(w.ok);
  CHECK_THAT(w.warning, Catch::Contains("u.json: checksum is missing"));
  // Stamping appends it as the last member: the saver's own text.
  const RobotStamp s = stamp_robot_text(unstamped, "u.json");
  REQUIRE(s.ok);
  CHECK(s.changed);
  CHECK(s.text == text);
  // A minimal hand-written robot (no trailing newline, other formatting) stamps and loads.
  const std::string mini =
      R"({"schema": "dualmotor.robot/1", "name": "m", "lift": {"actuator": {}}, "sim": {}})";
  const RobotStamp sm = stamp_robot_text(mini, "m.json");
  REQUIRE(sm.ok);
  CHECK(parse_robot(sm.text, "m.json").ok);
  CHECK(sm.text.rfind(R"(, "sim": {})", std::string::npos) != std::string::npos);
  // Malformed values name the field and the format.
  for (const char* v : {"\"0x1234\"", "\"1234567890\"", "\"0xg0000000\"", "305419896", "null"}) {
    std::string t = text;
    const auto q = t.find("\"checksum\": \"");
    t.replace(q + 12, 12, v);
    const RobotLoad b = parse_robot(t, "b.json", true, ChecksumRule::kAllowMissing);
    INFO(v << ": " << b.error);
    CHECK_FALSE(b.ok);
    CHECK_THAT(b.error, Catch::Contains("b.json: checksum must be a string \"0x\" + 8 hex digits"));
    // Re-stamping repairs it.
    const RobotStamp fix = stamp_robot_text(t, "b.json");
    REQUIRE(fix.ok);
    CHECK(fix.text == text);
  }
  // Upper-case hex digits are the same number.
  std::string upper = text;
  const auto q = upper.find("\"checksum\": \"0x");
  for (std::size_t i = q + 15; i < q + 23; ++i)
    upper[i] = static_cast<char>(std::toupper(upper[i]));
  CHECK(parse_robot(upper, "U.json").ok);
  // A robot that does not load is not stamped.
  const RobotStamp bad = stamp_robot_text(
      R"({"schema": "dualmotor.robot/1", "name": "m", "lift": {"actuator": {"R1": -1}}, "sim": {}})",
      "bad.json");
  CHECK_FALSE(bad.ok);
  CHECK_THAT(bad.error, Catch::Contains("bad.json: not stamped"));
}
