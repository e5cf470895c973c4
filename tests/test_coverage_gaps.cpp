// SPDX-License-Identifier: MIT
// Tests that close branch-coverage gaps of the safety monitor, the FSM and the fall arrest
// (issue 13, "Coverage"; docs/reliability.md lists what remains). The name and message switches
// are reached for every declared value and for one raw value beyond the set: every declared
// value has its own non-empty name (no two alike, none the fallback) and every message names
// its value, while a value outside the set gets the fallback, never another value's name.
#include <catch2/catch.hpp>
#include <cstdint>
#include <set>
#include <string>

#include "dualmotor/control/fall.hpp"
#include "dualmotor/control/fsm.hpp"
#include "dualmotor/control/safety.hpp"

namespace {

// Names of raw values 0..n-1 of E: non-empty, pairwise different, none equal to the name of
// the out-of-range value n (the fallback).
template <typename E, typename F>
void check_names(int n, F&& name) {
  std::set<std::string> seen;
  const std::string fallback = name(static_cast<E>(n));
  CHECK_FALSE(fallback.empty());
  for (int i = 0; i < n; ++i) {
    const std::string s = name(static_cast<E>(i));
    INFO("value " << i << ": " << s);
    CHECK_FALSE(s.empty());
    CHECK(s != fallback);
    CHECK(seen.insert(s).second);
  }
  // A raw value far outside the set is the fallback too.
  CHECK(std::string(name(static_cast<E>(200))) == fallback);
}

// Number of declared values of an enumeration whose names end with a "?"-style fallback:
// counts up from 0 while the name differs from the name of 200 (outside every set).
template <typename E, typename F>
int declared_count(F&& name) {
  const std::string fallback = name(static_cast<E>(200));
  int n = 0;
  while (n < 200 && std::string(name(static_cast<E>(n))) != fallback) ++n;
  return n;
}

}  // namespace

TEST_CASE("safety monitor: every fault cause and field has its own name and message",
          "[coverage][safety]") {
  using dualmotor::FaultCause;
  using dualmotor::MeasurementField;
  auto cause_name = [](FaultCause c) { return dualmotor::to_string(c); };
  auto field_name = [](MeasurementField f) { return dualmotor::to_string(f); };
  const int causes = declared_count<FaultCause>(cause_name);
  const int fields = declared_count<MeasurementField>(field_name);
  CHECK(causes >= 13);  // kNone .. kInvalidConfig at least
  CHECK(fields >= 8);
  check_names<FaultCause>(causes, cause_name);
  check_names<MeasurementField>(fields, field_name);
  // Every cause's message differs from the others' and from the unknown cause's.
  std::set<std::string> messages;
  char unknown[256];
  dualmotor::SafetyFault u;
  u.cause = static_cast<FaultCause>(200);
  u.format(unknown, sizeof unknown);
  CHECK(std::string(unknown) == "unknown fault");
  for (int i = 0; i < causes; ++i) {
    dualmotor::SafetyFault f;
    f.cause = static_cast<FaultCause>(i);
    f.field = MeasurementField::kForce;
    f.value = 12.5f;
    f.limit = 3.0f;
    f.faults = 0x12u;
    char buf[256];
    const int n = f.format(buf, sizeof buf);
    INFO("cause " << i << ": " << buf);
    CHECK(n > 0);
    CHECK(std::string(buf) != unknown);
    CHECK(messages.insert(buf).second);
  }
}

TEST_CASE("FSM: every mode, event, guard and refusal code has its own name and message",
          "[coverage][fsm]") {
  using dualmotor::Event;
  using dualmotor::Guard;
  using dualmotor::Mode;
  using dualmotor::RefusalCode;
  check_names<Mode>(dualmotor::kModeCount, [](Mode m) { return dualmotor::to_string(m); });
  check_names<Event>(dualmotor::kEventCount, [](Event e) { return dualmotor::to_string(e); });
  auto guard_name = [](Guard g) { return dualmotor::to_string(g); };
  check_names<Guard>(declared_count<Guard>(guard_name), guard_name);
  auto code_name = [](RefusalCode c) { return dualmotor::to_string(c); };
  const int codes = declared_count<RefusalCode>(code_name);
  CHECK(codes >= 2);
  check_names<RefusalCode>(codes, code_name);
  std::set<std::string> messages;
  for (int i = 0; i < codes; ++i) {
    dualmotor::Refusal r;
    r.code = static_cast<RefusalCode>(i);
    r.event = Event::kSwitchToAssistance;
    r.mode = Mode::kTransfer;
    r.value = 702.0f;
    r.limit = 579.0f;
    r.lo = 20.0f;
    char buf[256];
    const int n = r.format(buf, sizeof buf);
    INFO("code " << i << ": " << buf);
    CHECK(n > 0);
    CHECK(messages.insert(buf).second);
  }
  dualmotor::Refusal bad;
  bad.code = static_cast<RefusalCode>(200);
  char buf[256];
  CHECK(bad.format(buf, sizeof buf) > 0);
  CHECK(messages.count(buf) == 0);
}

TEST_CASE("fall arrest: every phase and law has its own name", "[coverage][fall]") {
  using dualmotor::ArrestLaw;
  using dualmotor::FallPhase;
  auto phase_name = [](FallPhase p) { return dualmotor::to_string(p); };
  auto law_name = [](ArrestLaw l) { return dualmotor::to_string(l); };
  const int phases = declared_count<FallPhase>(phase_name);
  CHECK(phases >= 3);
  check_names<FallPhase>(phases, phase_name);
  check_names<ArrestLaw>(declared_count<ArrestLaw>(law_name), law_name);
}
