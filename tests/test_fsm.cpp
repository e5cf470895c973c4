// SPDX-License-Identifier: MIT
// Mode FSM: the WHOLE (mode, event) matrix against a hand-written expectation (the spec, not a
// copy of kTransitions), every guard failing with the right reason and numbers, the message
// formatter, the limits from the actuator parameters, and docs/fsm.mmd up to date.
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include <dualmotor/control/fsm.hpp>

#include "support/alloc_counter.hpp"

using dualmotor::Event;
using dualmotor::FsmConfig;
using dualmotor::GuardInputs;
using dualmotor::Mode;
using dualmotor::ModeFsm;
using dualmotor::RefusalCode;

// The repository root: derived from this file's path unless the build defines it.
#ifndef DUALMOTOR_SOURCE_DIR
#define DUALMOTOR_SOURCE_DIR ""
#endif

namespace {

std::string source_dir() {
  std::string d = DUALMOTOR_SOURCE_DIR;
  if (!d.empty()) return d;
  std::string f = __FILE__;  // .../tests/test_fsm.cpp
  const auto p = f.rfind("/tests/");
  return p == std::string::npos ? std::string(".") : f.substr(0, p);
}

// Guard inputs with which every guard passes.
template <typename S>
GuardInputs<S> passing() {
  GuardInputs<S> in;
  in.strap_force = S(150);
  in.v0 = S(0);
  in.mass = S(75);
  in.mass_known = true;
  in.value = S(200);  // a valid unloading force AND a valid mass
  in.fault_present = false;
  return in;
}

constexpr int T = 0, A = 1, FA = 2, FR = 3, F = 4;  // modes
constexpr int NA = -1;                              // refused: not allowed in this mode
constexpr int AL = -2;                              // refused: already in this mode

// The specification, written by hand (SPEC §5, brief §4): expected[mode][event].
// Events: Up Down Stop ToAssist ToTransfer SetUnload SetMass Reset FallDet Em2Stop AtRest
//         RecoveryDone FaultRaised
constexpr int kExpected[5][13] = {
    /* Transfer     */ {T, T, T, A, AL, T, T, NA, NA, NA, NA, NA, F},
    /* Assistance   */ {NA, NA, T, AL, T, A, NA, NA, FA, NA, NA, NA, F},
    /* FallArrest   */ {NA, NA, NA, NA, NA, NA, NA, NA, NA, FA, FR, NA, F},
    /* FallRecovery */ {NA, NA, T, NA, NA, NA, NA, NA, NA, NA, NA, T, F},
    /* Fault        */ {NA, NA, F, NA, NA, NA, NA, T, NA, NA, NA, NA, F},
};

std::string msg(const dualmotor::Refusal& r) {
  char buf[256];
  r.format(buf, sizeof buf);
  return buf;
}

}  // namespace

TEMPLATE_TEST_CASE("every (mode, event) pair: accepted to the right mode or refused with reason",
                   "[fsm][table]", float, double) {
  using S = TestType;
  const auto cfg = dualmotor::FsmLimits<S>::for_actuator(dualmotor::prototype_params<S>());
  ModeFsm<S> fsm(FsmConfig<S>{}, cfg);
  const auto in = passing<S>();
  int accepted = 0;
  for (int m = 0; m < dualmotor::kModeCount; ++m) {
    for (int e = 0; e < dualmotor::kEventCount; ++e) {
      fsm.reset(static_cast<Mode>(m));
      dualmotor::test::AllocationGuard g;
      const auto o = fsm.handle(static_cast<Event>(e), in);
      const std::size_t allocs = g.count();
      const int exp = kExpected[m][e];
      CAPTURE(dualmotor::to_string(static_cast<Mode>(m)),
              dualmotor::to_string(static_cast<Event>(e)), msg(o.refusal));
      CHECK(allocs == 0);
      CHECK(o.from == static_cast<Mode>(m));
      if (exp >= 0) {
        CHECK(o.accepted);
        CHECK(o.to == static_cast<Mode>(exp));
        CHECK(fsm.mode() == static_cast<Mode>(exp));
        CHECK(o.refusal.code == RefusalCode::kNone);
        ++accepted;
      } else {
        CHECK_FALSE(o.accepted);
        CHECK(fsm.mode() == static_cast<Mode>(m));
        CHECK(o.refusal.code ==
              (exp == AL ? RefusalCode::kAlreadyInMode : RefusalCode::kNotAllowedInMode));
        CHECK(o.refusal.event == static_cast<Event>(e));
        CHECK(o.refusal.mode == static_cast<Mode>(m));
      }
    }
  }
  // The table has exactly the accepted pairs (no unreachable extra rows).
  CHECK(accepted == static_cast<int>(dualmotor::kTransitionCount));
}

TEMPLATE_TEST_CASE("guards refuse with the reason and the numbers", "[fsm][guards]", float,
                   double) {
  using S = TestType;
  const auto cfg = dualmotor::FsmLimits<S>::for_actuator(dualmotor::prototype_params<S>());
  ModeFsm<S> fsm(FsmConfig<S>{}, cfg);
  // 580.5 N, EM2 continuous torque at the strap (printed "580": %.0f rounds half to even).
  const double hs = 18 / 0.04 * 1.29;
  const S nan = std::numeric_limits<S>::quiet_NaN();

  SECTION("Assistance: strap load beyond the HS line's continuous capacity") {
    for (S f : {S(702), S(580.6), nan}) {
      auto in = passing<S>();
      in.strap_force = f;
      fsm.reset(Mode::kTransfer);
      const auto o = fsm.handle(Event::kSwitchToAssistance, in);
      CHECK_FALSE(o.accepted);
      CHECK(fsm.mode() == Mode::kTransfer);
      CHECK(o.refusal.code == RefusalCode::kStrapLoadExceedsHs);
      CHECK(o.refusal.limit == Approx(hs).epsilon(1e-6));
      if (f == S(702)) {
        CHECK(msg(o.refusal) == "strap load 702 N exceeds the HS line's 580 N capacity");
      }
    }
    auto in = passing<S>();
    in.strap_force = S(580.4);
    fsm.reset(Mode::kTransfer);
    CHECK(fsm.handle(Event::kSwitchToAssistance, in).accepted);
  }
  SECTION("Assistance: mass unknown, out of range, too heavy for the brake") {
    // A weaker brake than the prototype's (2.9 N m: 1305 N kinetic) so the brake guard binds
    // below the 272 kg mass limit.
    auto weak = dualmotor::prototype_params<S>();
    weak.brake.max_torque = S(2.9);
    fsm = ModeFsm<S>(FsmConfig<S>{}, dualmotor::FsmLimits<S>::for_actuator(weak));
    auto in = passing<S>();
    in.mass_known = false;
    auto o = fsm.handle(Event::kSwitchToAssistance, in);
    CHECK(o.refusal.code == RefusalCode::kMassUnknown);
    in = passing<S>();
    in.mass = S(5);  // a slack strap weighed: not a patient
    o = fsm.handle(Event::kSwitchToAssistance, in);
    CHECK(o.refusal.code == RefusalCode::kMassOutOfRange);
    CHECK(o.refusal.lo == Approx(20));
    in = passing<S>();
    in.mass = S(140);  // 1373 N > 1305 N kinetic brake force
    o = fsm.handle(Event::kSwitchToAssistance, in);
    CHECK(o.refusal.code == RefusalCode::kMassExceedsBrake);
    CHECK(o.refusal.value == Approx(140 * 9.80665).epsilon(1e-6));
    CHECK(o.refusal.limit == Approx(2.9 * 18 / 0.04).epsilon(1e-6));
    in.mass = S(130);  // 1275 N: accepted
    CHECK(fsm.handle(Event::kSwitchToAssistance, in).accepted);
  }
  SECTION("Assistance: output moving") {
    auto in = passing<S>();
    in.v0 = S(-0.06);
    const auto o = fsm.handle(Event::kSwitchToAssistance, in);
    CHECK(o.refusal.code == RefusalCode::kOutputMoving);
    CHECK(o.refusal.value == Approx(-0.06));
    CHECK(o.refusal.limit == Approx(0.05));
    CHECK(msg(o.refusal) ==
          "output moving at -0.060 m/s, faster than the 0.050 m/s allowed for a mode change");
  }
  SECTION("Transfer from Assistance (and Stop): only if the brake and EM1 hold the load") {
    const double hold = std::min(2700 * 1.2, 13.72 / 66 * 600 / 0.04);  // 3118.2 N (EM1)
    CHECK(double(cfg.hold_capacity) == Approx(hold).epsilon(1e-6));
    for (Event e : {Event::kSwitchToTransfer, Event::kStop}) {
      fsm.reset(Mode::kAssistance);
      auto in = passing<S>();
      in.strap_force = S(3200);
      const auto o = fsm.handle(e, in);
      CHECK(o.refusal.code == RefusalCode::kLoadExceedsHold);
      CHECK(o.refusal.limit == Approx(hold).epsilon(1e-6));
      CHECK(fsm.mode() == Mode::kAssistance);
      in.strap_force = S(700);
      CHECK(fsm.handle(e, in).accepted);
    }
  }
  SECTION("unloading force outside [0, HS capacity], with the range") {
    for (Mode m : {Mode::kTransfer, Mode::kAssistance}) {
      for (S v : {S(-1), S(600), nan}) {
        fsm.reset(m);
        auto in = passing<S>();
        in.value = v;
        const auto o = fsm.handle(Event::kSetUnloadingForce, in);
        CHECK(o.refusal.code == RefusalCode::kUnloadingOutOfRange);
        CHECK(o.refusal.lo == 0.0);
        CHECK(o.refusal.limit == Approx(hs).epsilon(1e-6));
      }
    }
    auto in = passing<S>();
    in.value = S(600);
    fsm.reset(Mode::kAssistance);
    CHECK(msg(fsm.handle(Event::kSetUnloadingForce, in).refusal) ==
          "unloading force 600.0 N outside [0, 580] N");
    in.value = S(0);
    CHECK(fsm.handle(Event::kSetUnloadingForce, in).accepted);
  }
  SECTION("entered patient mass outside [mass_min, mass_max]") {
    const double m_max = 13.72 / 66 * 600 / 0.04 / 9.80665;  // HF capacity, 318 kgf > 272
    CHECK(double(cfg.mass_max) == Approx(std::min(272.0, m_max)));
    for (S v : {S(10), S(300), nan}) {
      auto in = passing<S>();
      in.value = v;
      fsm.reset(Mode::kTransfer);
      CHECK(fsm.handle(Event::kSetPatientMass, in).refusal.code == RefusalCode::kMassOutOfRange);
    }
  }
  SECTION("Reset out of Fault only once the cause is gone") {
    fsm.reset(Mode::kFault);
    auto in = passing<S>();
    in.fault_present = true;
    in.fault_value = S(0.3);
    in.fault_limit = S(0.25);
    const auto o = fsm.handle(Event::kReset, in);
    CHECK(o.refusal.code == RefusalCode::kFaultPersists);
    CHECK(o.refusal.value == Approx(0.3));
    CHECK(fsm.mode() == Mode::kFault);
    in.fault_present = false;
    CHECK(fsm.handle(Event::kReset, in).accepted);
    CHECK(fsm.mode() == Mode::kTransfer);
  }
}

TEST_CASE("refusal messages are complete and never overflow", "[fsm][format]") {
  dualmotor::Refusal r;
  r.code = RefusalCode::kNotAllowedInMode;
  r.event = Event::kSwitchToAssistance;
  r.mode = Mode::kFallArrest;
  CHECK(msg(r) == "SwitchToAssistance is not accepted in FallArrest mode");
  r.code = RefusalCode::kAlreadyInMode;
  r.event = Event::kSwitchToTransfer;
  r.mode = Mode::kTransfer;
  CHECK(msg(r) == "SwitchToTransfer refused: already in Transfer mode");
  for (int c = 0; c <= static_cast<int>(RefusalCode::kFaultPersists); ++c) {
    r.code = static_cast<RefusalCode>(c);
    r.value = 1e300;
    r.limit = -1e300;
    char small[8];
    std::memset(small, 'x', sizeof small);
    const int n = r.format(small, sizeof small);
    CHECK(n > 0);
    CHECK(std::memchr(small, '\0', sizeof small) != nullptr);
    CHECK(std::string(dualmotor::to_string(r.code)) != "?");
  }
}

TEST_CASE("docs/fsm.mmd is generated from the table and up to date", "[fsm][docs]") {
  char buf[8192];
  const int n = dualmotor::write_mermaid(buf, sizeof buf);
  REQUIRE(n > 0);
  REQUIRE(static_cast<std::size_t>(n) < sizeof buf);
  // Truncation is reported through the return value, like snprintf.
  char tiny[32];
  CHECK(dualmotor::write_mermaid(tiny, sizeof tiny) == n);
  CHECK(std::strlen(tiny) == sizeof tiny - 1);
  // One edge per row.
  std::istringstream lines(buf);
  std::string line;
  std::size_t edges = 0;
  while (std::getline(lines, line)) {
    if (line.find(" --> ") != std::string::npos && line.find("[*]") == std::string::npos) ++edges;
  }
  CHECK(edges == dualmotor::kTransitionCount);

  const std::string path = source_dir() + "/docs/fsm.mmd";
  if (std::getenv("DUALMOTOR_UPDATE_DOCS") != nullptr) {
    std::ofstream(path) << buf;
  }
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  INFO("regenerate with: DUALMOTOR_UPDATE_DOCS=1 test_fsm \"[docs]\"  (" << path << ")");
  CHECK(ss.str() == std::string(buf));
}
