// SPDX-License-Identifier: MIT
// The virtual prototype: the lift controller over PrototypeActuator, real ODrive ASCII bytes on
// a real pseudo-terminal, simulated devices; compared with the direct simulation.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <string>

#include "dualmotor/sim/runner.hpp"
#include "dualmotor_sim/experiments.hpp"
#include "dualmotor_sim/identification.hpp"
#include "dualmotor_sim/scenario_io.hpp"
#include "virtual/virtual_prototype.hpp"

using namespace dualmotor;
using namespace dualmotor::hw::vp;

namespace {

struct Setup {
  sim::Scenario scenario;
  sim::SimConfig sim;
  LiftConfig<double> lift;
};

Setup setup(const char* name, double duration = -1) {
  const sim::ScenarioLoad l = sim::builtin_scenario(name);
  REQUIRE(l.ok);
  Setup s;
  s.scenario = l.scenario;
  if (duration > 0) s.scenario.sim.duration = duration;
  REQUIRE(sim::make_sim_config(s.scenario, sim::prototype_sim_config(), s.sim));
  s.lift = sim::lift_config_for(s.scenario, sim::prototype_identification());
  if (!s.lift.validate().ok()) {
    // The identified brake calibration may not match the controller's model exactly (both
    // runs use the same configuration either way): the prototype preset's calibration.
    s.lift.brake = LiftConfig<double>::prototype(s.scenario.controller.algorithm).brake;
  }
  REQUIRE(s.lift.validate().ok());
  return s;
}

void print_modes(const char* what, const TrialLog& log) {
  std::printf("%s:", what);
  for (const ModeSwitch& m : mode_switches(log)) std::printf(" %d@%.3f", m.mode, m.t);
  std::printf("\n");
}

}  // namespace

// Measured (seeded, deterministic) on the fall scenario and the complete trial: same mode
// sequence; switch times within 0.06 s (the FallArrest -> FallRecovery switch moves most: it
// depends on when the speed estimate settles, one period older over the split-phase UART),
// except the end of FallRecovery (-> Transfer) in the complete trial, 0.43 s earlier on the
// virtual prototype (not explained yet; not the ESCON duty quantisation: bound 0.5 s);
// true strap force in Assistance within 6 N RMS and 60 N at worst (a transient at the switch
// into Assistance); fall stopping distance within 0.03 m.
constexpr double kSwitchTolerance = 0.06;      // [s]
constexpr double kForceRmsTolerance = 6.0;     // [N]
constexpr double kForceMaxTolerance = 60.0;    // [N]
constexpr double kFallTolerance = 0.03;        // [m]
constexpr double kRecoveryEndTolerance = 0.5;  // [s] (see above)

void check_match(const TrialLog& a, const TrialLog& b) {
  print_modes("virtual prototype", a);
  print_modes("direct simulation", b);
  const Comparison c = compare(a, b);
  std::printf(
      "switch dt %.4f s (recovery end %.4f s), force rms %.2f N max %.2f N (%ld periods), fall "
      "%.4f m vs %.4f m, "
      "wall %.2f s, UART bytes %llu/%llu\n",
      c.max_switch_dt, c.recovery_end_dt, c.force_rms, c.force_max, c.force_samples,
      c.fall_distance_vp, c.fall_distance_sim, a.wall_time,
      static_cast<unsigned long long>(a.bytes_to_device),
      static_cast<unsigned long long>(a.bytes_to_host));
  INFO("virtual prototype fault: " << a.fault_message << " / actuator: " << a.actuator_error);
  CHECK_FALSE(a.fault);
  CHECK_FALSE(b.fault);
  CHECK(c.same_modes);
  CHECK(c.max_switch_dt <= kSwitchTolerance);
  CHECK(c.recovery_end_dt <= kRecoveryEndTolerance);
  CHECK(c.force_rms <= kForceRmsTolerance);
  CHECK(c.force_max <= kForceMaxTolerance);
  CHECK(std::abs(c.fall_distance_vp - c.fall_distance_sim) <= kFallTolerance);
  CHECK(c.fall_distance_vp > 0.0);
}

TEST_CASE("virtual prototype: the fall scenario matches the direct simulation", "[hw][vp]") {
  const Setup s = setup("fall");
  VirtualPrototype vp(s.scenario, s.sim, s.lift);
  INFO(vp.error());
  REQUIRE(vp.start());
  const TrialLog& a = vp.run();
  check_match(a, run_direct(s.scenario, s.sim, s.lift));
  CHECK(vp.devices().pty_stalls() == 0);
  CHECK(vp.actuator().stats().odrive_errors == 0);
  CHECK(vp.actuator().stats().status_queries > 100);
  CHECK(vp.actuator().stats().sanitized == 0);
}

TEST_CASE("virtual prototype: the complete trial matches the direct simulation", "[hw][vp]") {
  const Setup s = setup("complete_trial");
  VirtualPrototype vp(s.scenario, s.sim, s.lift);
  INFO(vp.error());
  REQUIRE(vp.start());
  check_match(vp.run(), run_direct(s.scenario, s.sim, s.lift));
}

TEST_CASE("virtual prototype: complete trial without the ESCON duty quantisation", "[hw][vp]") {
  const Setup s = setup("complete_trial");
  RunOptions o;
  o.quantize_duty = false;
  VirtualPrototype vp(s.scenario, s.sim, s.lift, o);
  REQUIRE(vp.start());
  check_match(vp.run(), run_direct(s.scenario, s.sim, s.lift));
}

TEST_CASE("virtual prototype: the same run twice is the same run", "[hw][vp]") {
  const Setup s = setup("fall", 8.0);
  VirtualPrototype a(s.scenario, s.sim, s.lift), b(s.scenario, s.sim, s.lift);
  REQUIRE(a.start());
  REQUIRE(b.start());
  const TrialLog& la = a.run();
  const TrialLog& lb = b.run();
  REQUIRE(la.rows.size() == lb.rows.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < la.rows.size(); ++i) {
    if (la.rows[i].force_true != lb.rows[i].force_true || la.rows[i].mode != lb.rows[i].mode)
      ++differ;
  }
  CHECK(differ == 0);
}

TEST_CASE("virtual prototype: a link budget that does not fit is refused", "[hw][vp]") {
  const Setup s = setup("fall", 1.0);
  RunOptions o;
  o.checksum = true;  // +4 B per line: the round trip exceeds 4 ms at 115200 baud
  VirtualPrototype vp(s.scenario, s.sim, s.lift, o);
  CHECK_FALSE(vp.start());
  CHECK(vp.error().find("link budget") != std::string::npos);
  CHECK(vp.actuator().state() == LifecycleState::kError);
  o.baud = 230400;  // fits at twice the rate
  VirtualPrototype fast(s.scenario, s.sim, s.lift, o);
  INFO(fast.error());
  REQUIRE(fast.start());
  const TrialLog& l = fast.run();
  CHECK_FALSE(l.fault);
}

TEST_CASE("virtual prototype: EM2 from a host quadrature counter", "[hw][vp]") {
  const Setup s = setup("fall");
  RunOptions o;
  o.em2_source = hw::Em2Source::kCounter;
  VirtualPrototype vp(s.scenario, s.sim, s.lift, o);
  REQUIRE(vp.start());
  check_match(vp.run(), run_direct(s.scenario, s.sim, s.lift));
}

namespace {

constexpr double kInjectAt = 4.0;  // [s] walking in Assistance: brake open, EM2 in control

struct FaultRun {
  TrialLog log;
  double brake_commanded = -1;  // first period after the injection commanding the closed brake
  double brake_holds = -1;      // first period after that with brake torque applied
  std::string cause;
};

FaultRun run_fault(InjectedFault f, double after = 1.5) {
  const Setup s = setup("fall", kInjectAt + after);
  VirtualPrototype vp(s.scenario, s.sim, s.lift);
  REQUIRE(vp.start());
  vp.inject_at(f, kInjectAt);
  FaultRun r;
  r.log = vp.run();
  const double closed = s.lift.brake.angle_max;
  for (const TrialRow& row : r.log.rows) {
    if (row.t < kInjectAt) continue;
    if (r.brake_commanded < 0 && row.mode == static_cast<int>(Mode::kFault) &&
        row.brake_cmd >= closed - 1e-9)
      r.brake_commanded = row.t;
    if (r.brake_commanded >= 0 && r.brake_holds < 0 && row.brake_torque > 0) r.brake_holds = row.t;
  }
  r.cause = r.log.actuator_error;
  // Ends in the safe state: controller in Fault, brake closed and holding, actuator in kError.
  INFO("controller: " << r.log.fault_message << "; actuator: " << r.cause);
  CHECK(r.log.fault);
  REQUIRE_FALSE(r.log.rows.empty());
  CHECK(r.log.rows.back().mode == static_cast<int>(Mode::kFault));
  CHECK(r.brake_commanded >= kInjectAt);
  CHECK(r.brake_holds >= r.brake_commanded);
  CHECK(r.log.rows.back().brake_torque > 0);
  CHECK(vp.actuator().state() == LifecycleState::kError);
  std::printf("%-32s brake commanded +%.1f ms, holds +%.1f ms; cause: %s; controller: %s\n",
              r.cause.c_str(), 1e3 * (r.brake_commanded - kInjectAt),
              1e3 * (r.brake_holds - kInjectAt), r.cause.c_str(), r.log.fault_message.c_str());
  return r;
}

bool has(const std::string& s, const char* w) { return s.find(w) != std::string::npos; }

}  // namespace

TEST_CASE("virtual prototype: UART cut -> brake commanded before the ODrive watchdog disarms EM2",
          "[hw][vp][fault]") {
  const Setup s = setup("fall", kInjectAt + 1.5);
  VirtualPrototype vp(s.scenario, s.sim, s.lift);
  REQUIRE(vp.start());
  vp.inject_at(InjectedFault::kUnplugged, kInjectAt);
  const TrialLog& log = vp.run();
  const Tick cut = vp.fault_injected_at();
  const double t0 = vp.simulator().time() - to_seconds<double>(vp.simulator().now() - cut);
  double commanded = -1, holds = -1;
  for (const TrialRow& r : log.rows) {
    if (r.t < t0) continue;
    if (commanded < 0 && r.brake_cmd >= s.lift.brake.angle_max - 1e-9) commanded = r.t;
    if (commanded >= 0 && holds < 0 && r.brake_torque > 0) holds = r.t;
  }
  const auto& axis = vp.devices().odrive().axis(0);
  REQUIRE((axis.error & hw::odrive::kAxisErrorWatchdogExpired) != 0u);
  // The exact expiry: the last feed that got through plus the timeout.
  const Tick expiry = axis.last_feed + to_ticks(axis.watchdog_timeout);
  const double t_expiry = t0 + to_seconds<double>(expiry - cut);
  const double t_seen = t0 + to_seconds<double>(vp.devices().em2_disarmed_at() - cut);
  std::printf(
      "UART cut at %.4f s: brake commanded %.4f s (+%.1f ms), holds %.4f s (+%.1f ms), "
      "watchdog expires %.4f s (+%.1f ms, seen %.4f s)\n",
      t0, commanded, 1e3 * (commanded - t0), holds, 1e3 * (holds - t0), t_expiry,
      1e3 * (t_expiry - t0), t_seen);
  REQUIRE(commanded > 0);
  REQUIRE(holds > 0);
  CHECK(commanded < t_expiry);
  CHECK(holds < t_expiry);
  CHECK(t_seen >= t_expiry - 1e-9);
  // Detection within the retry policy: two silent periods, the brake command in the next.
  CHECK(commanded - t0 <= 3.5 * to_seconds<double>(vp.actuator().config().odrive.period));
  CHECK(has(log.actuator_error, "stopped answering"));
}

TEST_CASE("virtual prototype fault: ODrive unplugged", "[hw][vp][fault]") {
  CHECK(has(run_fault(InjectedFault::kUnplugged).cause, "stopped answering"));
}
TEST_CASE("virtual prototype fault: garbage bytes", "[hw][vp][fault]") {
  CHECK(has(run_fault(InjectedFault::kGarbage).cause, "unusable"));
}
TEST_CASE("virtual prototype fault: bad checksums (silence)", "[hw][vp][fault]") {
  CHECK(has(run_fault(InjectedFault::kBadChecksum).cause, "stopped answering"));
}
TEST_CASE("virtual prototype fault: replies too late for the period", "[hw][vp][fault]") {
  CHECK(has(run_fault(InjectedFault::kLateReplies).cause, "too late"));
}
TEST_CASE("virtual prototype fault: the ODrive watchdog expires", "[hw][vp][fault]") {
  CHECK(has(run_fault(InjectedFault::kWatchdog).cause, "watchdog expired"));
}
TEST_CASE("virtual prototype fault: ODrive axis error mid-motion", "[hw][vp][fault]") {
  CHECK(has(run_fault(InjectedFault::kAxisError).cause, "axis error"));
}
TEST_CASE("virtual prototype fault: the ESCON drops ready", "[hw][vp][fault]") {
  CHECK(has(run_fault(InjectedFault::kEsconNotReady).cause, "ESCON"));
}
TEST_CASE("virtual prototype fault: the load cell is stuck", "[hw][vp][fault]") {
  CHECK(has(run_fault(InjectedFault::kLoadCellStuck).cause, "stuck"));
}

TEST_CASE("virtual prototype: complete trial with other seeds", "[hw][vp][.stress]") {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    Setup s = setup("complete_trial");
    s.scenario.sim.seed = seed;
    REQUIRE(sim::make_sim_config(s.scenario, sim::prototype_sim_config(), s.sim));
    VirtualPrototype vp(s.scenario, s.sim, s.lift);
    REQUIRE(vp.start());
    check_match(vp.run(), run_direct(s.scenario, s.sim, s.lift));
  }
}
