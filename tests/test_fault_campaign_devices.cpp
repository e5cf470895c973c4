// SPDX-License-Identifier: MIT
// The fault campaign of issue 13, device half: faults injected as bytes, pulses and samples at
// the hardware adapters of the virtual prototype (real ODrive ASCII bytes over a pty to the
// emulator, simulated ESCON/servo/HX711/counters), through the real PrototypeActuator,
// ControlLoop and LiftController. Each case is a row of the table below (part A's FaultCase):
// end state, latched cause with value and limit, time from the injection to the safe command,
// height lost and peak deceleration; a failing case prints "expected ... / got ...".
//
// Timing references (independent of the runs): control period T = 4 ms; the ODrive driver
// tolerates one missing reply (retry), so silence is declared in the 2nd silent period and the
// safe command goes out in the 3rd (<= 3.5 T after the cut); any other reply error is
// declared at once (<= 2 T: the reply to period k is read in period k+1); the axis error is
// polled every status_every = 10 periods (<= 11 T + 1 T); E-stop, ESCON ready and the duty
// readback are read at the start of every period (<= 1 T). Fault values are the FaultFlag bits
// of Measurements::faults in the first faulty period (kDeviceFault: value = bits, limit 0).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "dualmotor/sim/runner.hpp"
#include "dualmotor_sim/experiments.hpp"
#include "dualmotor_sim/identification.hpp"
#include "dualmotor_sim/robot_io.hpp"
#include "dualmotor_sim/scenario_io.hpp"
#include "support/fault_case.hpp"
#include "support/repo_file.hpp"
#include "virtual/virtual_prototype.hpp"

using namespace dualmotor;
using namespace dualmotor::hw::vp;
using dualmotor::test::FaultCase;
using dualmotor::test::FaultExpectation;
using dualmotor::test::FaultOutcome;
using dualmotor::test::FaultTrace;
using dualmotor::test::kNoLimit;
using dualmotor::test::within;

namespace {

constexpr double kT = 0.004;       // control period [s]
constexpr double kInjectAt = 4.0;  // fall scenario: walking in Assistance, brake open [s]

struct Setup {
  sim::Scenario scenario;
  sim::SimConfig sim;
  LiftConfig<double> lift;
};

Setup setup(const char* name, double duration) {
  const sim::ScenarioLoad l = sim::builtin_scenario(name);
  REQUIRE(l.ok);
  Setup s;
  s.scenario = l.scenario;
  s.scenario.sim.duration = duration;
  REQUIRE(sim::make_sim_config(s.scenario, sim::prototype_sim_config(), s.sim));
  s.lift = sim::lift_config_for(s.scenario, sim::prototype_identification());
  if (!s.lift.validate().ok()) {
    s.lift.brake = LiftConfig<double>::prototype(s.scenario.controller.algorithm).brake;
  }
  REQUIRE(s.lift.validate().ok());
  return s;
}

// robots/prototype_nc_brakes.json is the prototype with a spring-applied EM2 brake and EM1's
// holding brake: its brake settings go onto the scenario's prototype set-up (the file is
// checked to differ from the prototype in nothing else, so this is that robot).
const sim::Robot& nc_brakes_robot() {
  static const sim::Robot r = [] {
    const sim::RobotLoad l =
        sim::load_robot_file(dualmotor::test::repo_file("robots/prototype_nc_brakes.json"));
    INFO(l.error);
    REQUIRE(l.ok);
    sim::Robot expected = sim::prototype_robot();
    expected.name = l.robot.name;
    expected.notes = l.robot.notes;
    expected.lift.actuator.brake.normally_closed = l.robot.lift.actuator.brake.normally_closed;
    expected.sim.plant.actuator.brake.normally_closed =
        l.robot.sim.plant.actuator.brake.normally_closed;
    expected.sim.plant.brake.normally_closed = l.robot.sim.plant.brake.normally_closed;
    expected.sim.plant.em1_brake = l.robot.sim.plant.em1_brake;
    std::string diff;
    INFO("prototype_nc_brakes.json differs from the prototype in " << diff);
    REQUIRE(sim::same_robot(l.robot, expected, &diff));
    REQUIRE(l.robot.sim.plant.brake.normally_closed);
    REQUIRE(l.robot.lift.actuator.brake.normally_closed);
    REQUIRE(l.robot.sim.plant.em1_brake.enabled);
    return l.robot;
  }();
  return r;
}

void apply_nc_brakes(Setup& s) {
  const sim::Robot& r = nc_brakes_robot();
  s.sim.plant.brake.normally_closed = r.sim.plant.brake.normally_closed;
  s.sim.plant.actuator.brake.normally_closed = r.sim.plant.actuator.brake.normally_closed;
  s.lift.actuator.brake.normally_closed = r.lift.actuator.brake.normally_closed;
  s.sim.plant.em1_brake = r.sim.plant.em1_brake;
}

// A device run: where, what, and how long after the injection time.
struct DeviceRun {
  const char* scenario = "fall";
  double at = kInjectAt;  // [s]
  double after = 1.5;     // run length after `at` [s]
  InjectedFault fault = InjectedFault::kNone;
  InjectOptions opt{};
  RunOptions run{};
  InjectedFault second = InjectedFault::kNone;  // a second injection (case 19)
  double second_at = 0;
  InjectOptions second_opt{};
  bool normally_closed = false;       // spring-applied brake (sim and controller model)
  bool nc_brakes = false;             // robots/prototype_nc_brakes.json's brakes (see below)
  std::function<void(Setup&)> tweak;  // scenario edits
};

struct Ran {
  FaultOutcome out;
  TrialLog log;
  double t_inject = -1;
};

using Extra = std::function<void(VirtualPrototype&, const Setup&, const Ran&)>;

struct DeviceCase {
  FaultCase c;
  DeviceRun r;
  Extra extra;  // case-specific assertions (may be empty)
};

Ran run(const DeviceRun& d, const Extra& extra, const char* name) {
  Setup s = setup(d.scenario, d.at + d.after);
  if (d.tweak) {
    d.tweak(s);
    REQUIRE(sim::make_sim_config(s.scenario, sim::prototype_sim_config(), s.sim));
  }
  if (d.normally_closed) {
    s.sim.plant.brake.normally_closed = true;
    s.lift.actuator.brake.normally_closed = true;
  }
  if (d.nc_brakes) apply_nc_brakes(s);
  VirtualPrototype vp(s.scenario, s.sim, s.lift, d.run);
  INFO(name << ": " << vp.error());
  REQUIRE(vp.start());
  vp.inject_at(d.fault, d.at, d.opt);
  if (d.second != InjectedFault::kNone) vp.also_inject_at(d.second, d.second_at, d.second_opt);
  Ran r;
  r.log = vp.run();
  r.t_inject = vp.fault_injected_time();
  FaultTrace trace;
  bool injected = false;
  for (const TrialRow& row : r.log.rows) {
    if (!injected && r.t_inject >= 0 && row.t >= r.t_inject - 1e-9) {
      trace.inject(r.t_inject);
      injected = true;
    }
    Command<double> c;
    c.em1_mode = static_cast<Em1Mode>(row.em1_mode);
    c.em1_velocity = row.em1_velocity;
    c.em2_torque = row.em2_torque;
    c.brake_angle = row.brake_cmd;
    trace.period(row.t, dualmotor::test::is_safe_command(c, s.lift), row.finite, row.x0, row.v0);
  }
  r.out = trace.outcome(vp.controller().status());
  if (!r.log.actuator_error.empty()) r.out.note = "actuator: " + r.log.actuator_error;
  if (extra) extra(vp, s, r);
  return r;
}

void check_case(const DeviceCase& dc) {
  const Ran r = run(dc.r, dc.extra, dc.c.name);
  INFO(dualmotor::test::describe(dc.c, r.out));
  std::printf("%s\n", dualmotor::test::describe(dc.c, r.out).c_str());
  const std::string err = dualmotor::test::check(dc.c, r.out);
  dualmotor::test::emit_row(dc.c, r.out, err.empty());
  if (!err.empty()) FAIL(err);
}

// The ODrive's FaultFlag bits as the controller's latched value.
constexpr double bits(std::uint32_t b) { return static_cast<double>(b); }

FaultExpectation device_fault(std::uint32_t expected_bits, double max_time) {
  FaultExpectation e;
  e.end_mode = Mode::kFault;
  e.cause = FaultCause::kDeviceFault;
  e.value = within(bits(expected_bits), bits(expected_bits));
  e.limit = within(0.0, 0.0);
  e.max_time_to_safe = max_time;
  e.safe_held_to_end = true;
  return e;
}

// Strap position and speed, EM1 / EM2 true speeds every `step` seconds after the injection.
void print_series(const char* tag, const Ran& r, double step) {
  double next = r.t_inject;
  for (const TrialRow& row : r.log.rows) {
    if (row.t + 1e-9 < next) continue;
    std::printf(
        "%s: t %+.2f s  x0 %.4f m  v0 %+.4f m/s  patient %.3f m  w1 %+.1f rad/s  brake %.1f N m\n",
        tag, row.t - r.t_inject, row.x0, row.v0, row.patient_y, row.w1, row.brake_torque);
    next += step;
  }
}

// Safe command held and the brake holding at the end; the actuator latched its cause.
void safe_at_end(const TrialLog& log, const char* cause_word) {
  REQUIRE_FALSE(log.rows.empty());
  CHECK(log.rows.back().brake_torque > 0);
  CHECK(log.actuator_error.find(cause_word) != std::string::npos);
}

}  // namespace

// ---- case 8: an encoder frozen -------------------------------------------------------------

TEST_CASE("fault campaign devices: 08 encoder frozen (the ODrive reports no response)",
          "[fault][campaign][hw][vp]") {
  DeviceCase dc{
      {"08 encoder frozen (ODrive: no response)",
       "EM2 encoder stops answering mid-walk: ODrive ENCODER_FAILED, `f` reads 0 0",
       device_fault(kFaultEm2Driver, 12 * kT)},
      {},
      [](VirtualPrototype& vp, const Setup&, const Ran& r) {
        safe_at_end(r.log, "axis error");
        CHECK(vp.devices().odrive().axis(0).encoder_error == hw::emu::kEmuEncoderErrorNoResponse);
      }};
  dc.r.fault = InjectedFault::kEncoderFrozen;
  check_case(dc);
}

// ---- case 11: UART cut, ordering against the ODrive watchdog --------------------------------

TEST_CASE("fault campaign devices: 11 UART cut, braked before the ODrive watchdog disarms EM2",
          "[fault][campaign][hw][vp]") {
  DeviceCase dc{
      {"11 UART cut mid-assistance", "ODrive UART cut while walking in Assistance",
       device_fault(kFaultCommLost, 3.5 * kT)},
      {},
      [](VirtualPrototype& vp, const Setup& s, const Ran& r) {
        safe_at_end(r.log, "stopped answering");
        const auto& axis = vp.devices().odrive().axis(0);
        REQUIRE((axis.error & hw::odrive::kAxisErrorWatchdogExpired) != 0u);
        const Tick cut = vp.fault_injected_at();
        // The exact expiry: the last feed that got through plus the timeout.
        const double t_expiry =
            r.t_inject + to_seconds<double>(axis.last_feed + to_ticks(axis.watchdog_timeout) - cut);
        const double t_seen = r.t_inject + to_seconds<double>(vp.devices().em2_disarmed_at() - cut);
        const double closed = s.lift.brake.angle_max;
        double commanded = -1, holds = -1;
        for (const TrialRow& row : r.log.rows) {
          if (row.t < r.t_inject) continue;
          if (commanded < 0 && row.brake_cmd >= closed - 1e-9) commanded = row.t;
          if (commanded >= 0 && holds < 0 && row.brake_torque > 0) holds = row.t;
        }
        std::printf(
            "11: cut %.4f s, brake commanded +%.1f ms, holds +%.1f ms, watchdog "
            "expiry +%.1f ms (disarm seen +%.1f ms)\n",
            r.t_inject, 1e3 * (commanded - r.t_inject), 1e3 * (holds - r.t_inject),
            1e3 * (t_expiry - r.t_inject), 1e3 * (t_seen - r.t_inject));
        REQUIRE(commanded > 0);
        REQUIRE(holds > 0);
        CHECK(commanded < t_expiry);
        CHECK(holds < t_expiry);
        CHECK(t_seen >= t_expiry - 1e-9);
      }};
  dc.r.fault = InjectedFault::kUnplugged;
  check_case(dc);
}

// ---- case 12: malformed ODrive replies ---------------------------------------------------

TEST_CASE("fault campaign devices: 12 malformed ODrive replies", "[fault][campaign][hw][vp]") {
  struct M {
    const char* name;
    const char* injected;
    std::string bytes;
    double max_time;
  };
  // Every reply error but the missing line end is declared at once; a reply without a line
  // end is a missing reply the first time (tolerated once) and the error the next.
  const std::vector<M> ms = {
      {"12a malformed reply: truncated f", "every `f` reply truncated to one field", "0.123400\r\n",
       2 * kT},
      {"12b malformed reply: no line end", "every `f` reply without its line end",
       "0.123400 0.567800", 3.5 * kT},
      {"12c malformed reply: unknown command", "every `f` answered `unknown command`",
       "unknown command\r\n", 2 * kT},
      {"12d malformed reply: stray byte", "a stray byte (0x7f) inside every `f` reply",
       "0.123400 0.5678\x7f"
       "00\r\n",
       2 * kT},
      {"12e malformed reply: nan", "every `f` reply reads `nan`", "nan 0.567800\r\n", 2 * kT},
      {"12f malformed reply: 1e39", "every `f` reply reads `1e39`", "1e39 0.567800\r\n", 2 * kT},
      {"12g malformed reply: over-long line", "every `f` reply a 300-character line",
       std::string(300, '1') + "\r\n", 2 * kT},
      {"12h malformed reply: NUL", "a NUL inside every `f` reply",
       std::string("0.1234") + '\0' + "00 0.567800\r\n", 2 * kT},
  };
  for (const M& m : ms) {
    DeviceCase dc{
        {m.name, m.injected, device_fault(kFaultCommLost, m.max_time)},
        {},
        [](VirtualPrototype& vp, const Setup&, const Ran& r) {
          safe_at_end(r.log, "ODrive");
          // N in a row: the actuator gives up after comm_error_periods failed periods.
          CHECK(vp.actuator().stats().odrive_errors >= vp.actuator().config().comm_error_periods);
          // Never 0.0: the commands stayed finite and EM2's angle never jumped to 0.
          for (const TrialRow& row : r.log.rows) CHECK(row.finite);
        }};
    dc.r.fault = InjectedFault::kMalformed;
    dc.r.opt.bytes = m.bytes;
    INFO(m.name);
    check_case(dc);
  }
}

// ---- case 13: bad checksums (dropped silently) ----------------------------------------------

TEST_CASE("fault campaign devices: 13 bad checksum, retried once, then safe",
          "[fault][campaign][hw][vp]") {
  DeviceCase dc{{"13 bad checksum (lines dropped)",
                 "every command line corrupted on the wire (checksums on, 230400 baud): the "
                 "ODrive drops them silently",
                 device_fault(kFaultCommLost, 3.5 * kT)},
                {},
                [](VirtualPrototype& vp, const Setup&, const Ran& r) {
                  safe_at_end(r.log, "stopped answering");
                  // Retry at most once: one tolerated missing reply, then the fault.
                  CHECK(vp.actuator().stats().odrive_retries == 1);
                  CHECK(vp.actuator().odrive().axis(0).retries == 1);
                }};
  dc.r.run.checksum = true;
  dc.r.run.baud = 230400;
  dc.r.fault = InjectedFault::kBadChecksum;
  check_case(dc);
}

// ---- case 14: ODrive axis errors mid-motion -----------------------------------------------

TEST_CASE("fault campaign devices: 14 ODrive axis error mid-motion", "[fault][campaign][hw][vp]") {
  struct A {
    const char* name;
    const char* injected;
    std::uint32_t bits;
  };
  const std::vector<A> as = {
      {"14a axis error: over-voltage", "ODrive DC_BUS_OVER_VOLTAGE (0x4) mid-motion",
       hw::emu::kEmuAxisErrorDcBusOverVoltage},
      {"14b axis error: over-speed", "ODrive CONTROLLER_FAILED (over-speed, 0x200) mid-motion",
       hw::emu::kEmuAxisErrorControllerFailed},
      {"14c axis error: gate driver", "ODrive MOTOR_FAILED (gate driver fault, 0x40) mid-motion",
       hw::emu::kEmuAxisErrorMotorFailed},
  };
  for (const A& a : as) {
    const std::uint32_t b = a.bits;
    DeviceCase dc{{a.name, a.injected, device_fault(kFaultEm2Driver, 12 * kT)},
                  {},
                  [b](VirtualPrototype& vp, const Setup&, const Ran& r) {
                    safe_at_end(r.log, "axis error");
                    // No automatic clearing: no `sc` after the one of activate(), error still set.
                    CHECK(vp.devices().odrive().clear_errors_received() == 1);
                    CHECK((vp.devices().odrive().axis(0).error & b) == b);
                    // EM1 holds: every command after the fault is velocity 0.
                    for (const TrialRow& row : r.log.rows) {
                      if (row.mode != static_cast<int>(Mode::kFault)) continue;
                      CHECK(row.em1_mode == static_cast<int>(Em1Mode::kVelocity));
                      CHECK(row.em1_velocity == 0.0);
                    }
                  }};
    dc.r.fault = InjectedFault::kAxisErrorBits;
    dc.r.opt.axis_error = a.bits;
    INFO(a.name);
    check_case(dc);
  }
}

// ---- case 15: ESCON fault while a fall is being braked ------------------------------------

// The issue expects the brake alone to arrest (within the 0.40 m fall budget, counted from the
// detection, docs/fall_arrest.md). On this drivetrain it cannot: the brake acts on EM2, and with
// EM1's bridge off the HF line is back-drivable, so the strap pays out through EM1. The case
// is asserted as the known hazard it is: the expectation fails on the height lost, and the
// strap is still paying out through EM1 (not EM2) at the end.
TEST_CASE("fault campaign devices: 15 ESCON fault during a fall arrest is a known hazard",
          "[fault][campaign][hw][vp]") {
  FaultExpectation e = device_fault(kFaultEm1Driver, 1.5 * kT);
  e.max_height_lost = 0.40;
  e.hazard = "EM1 off: the HF line back-drives, the brake on EM2 cannot arrest alone";
  const FaultCase c{"15 ESCON fault during fall arrest",
                    "ESCON drops ready at fall detection (EM1 force 0 from then on)", e};
  DeviceRun d;
  d.at = 5.0;
  d.after = 4.0;
  d.fault = InjectedFault::kEsconNotReady;
  d.opt.on_mode = static_cast<int>(Mode::kFallArrest);
  const Ran r = run(d, nullptr, c.name);
  print_series("15", r, 0.5);
  std::printf("%s\n", dualmotor::test::describe(c, r.out).c_str());
  const std::string err = dualmotor::test::check(c, r.out);
  dualmotor::test::emit_row(c, r.out, err.empty());
  INFO(err);
  CHECK(err.find("height lost") != std::string::npos);
  // Everything else holds: safe command at once and held, the brake bites.
  CHECK(r.out.reached_safe);
  CHECK(r.out.safe_held);
  CHECK(r.out.time_to_safe <= 1.5 * kT);
  REQUIRE_FALSE(r.log.rows.empty());
  CHECK(r.log.rows.back().brake_torque > 0);
  // The same fall with EM1 working, measured the same way (strap position from the first
  // FallArrest period to its lowest): within the budget. The difference is EM1's doing.
  DeviceRun base = d;
  base.fault = InjectedFault::kNone;
  const Ran b = run(base, nullptr, "15 baseline");
  double x_detect = 0, x_low = 0;
  bool seen = false;
  for (const TrialRow& row : b.log.rows) {
    if (!seen && row.mode == static_cast<int>(Mode::kFallArrest)) {
      seen = true;
      x_detect = x_low = row.x0;
    }
    if (seen) x_low = std::min(x_low, row.x0);
  }
  REQUIRE(seen);
  std::printf(
      "15: strap lost from the detection: %.3f m with EM1 working, %.3f m with the "
      "ESCON faulted\n",
      x_detect - x_low, r.out.height_lost);
  CHECK(x_detect - x_low < e.max_height_lost);
  CHECK(r.out.height_lost > x_detect - x_low + 0.1);
}

// The same fall and injection with EM1's holding brake (robots/prototype_nc_brakes.json): the
// ESCON's fault releases its brake output, the brake engages 20 ms later and stops EM1, so the
// HF line no longer back-drives and the EM2 brake arrests. What the holding brake buys.
TEST_CASE("fault campaign devices: 15 ESCON fault during a fall arrest, EM1 holding brake",
          "[fault][campaign][hw][vp]") {
  FaultExpectation e = device_fault(kFaultEm1Driver, 1.5 * kT);
  e.max_height_lost = 0.40;
  DeviceCase dc{{"15b ESCON fault during fall arrest, EM1 holding brake",
                 "ESCON drops ready at fall detection; EM1 holding brake fitted "
                 "(prototype_nc_brakes)",
                 e},
                {},
                [](VirtualPrototype&, const Setup&, const Ran& r) {
                  print_series("15b", r, 0.5);
                  REQUIRE_FALSE(r.log.rows.empty());
                  // Held at the end by both brakes: EM1 stopped, nothing pays out.
                  CHECK(r.log.rows.back().w1 == 0.0);
                  CHECK(std::abs(r.log.rows.back().v0) < 1e-6);
                }};
  dc.r.at = 5.0;
  dc.r.after = 4.0;
  dc.r.fault = InjectedFault::kEsconNotReady;
  dc.r.opt.on_mode = static_cast<int>(Mode::kFallArrest);
  dc.r.nc_brakes = true;
  check_case(dc);
}

// ---- case 16: ESCON set value stuck at 0 % / 100 % ------------------------------------------

TEST_CASE("fault campaign devices: 16 ESCON set value stuck at 0 % or 100 % duty",
          "[fault][campaign][hw][vp]") {
  for (const float duty : {0.0f, 1.0f}) {
    const char* name =
        duty == 0.0f ? "16a ESCON set value stuck at 0 %" : "16b ESCON set value stuck at 100 %";
    DeviceCase dc{{name,
                   duty == 0.0f ? "ESCON PWM line shorted low mid-walk (read back at the drive)"
                                : "ESCON PWM line shorted high mid-walk (read back at the drive)",
                   device_fault(kFaultEm1Driver, 1.5 * kT)},
                  {},
                  [](VirtualPrototype& vp, const Setup&, const Ran& r) {
                    safe_at_end(r.log, "set-value line stuck");
                    const double max = static_cast<double>(vp.actuator().config().escon.max);
                    // Full speed is never commanded: no EM1 command reaches the ESCON's +-max
                    // (the duty stays inside 10..90 %), from the injection on every command is
                    // 0, and the ESCON is disabled in the period of the detection.
                    double w1_before = 0, w1_after = 0;
                    for (const TrialRow& row : r.log.rows) {
                      CHECK(std::abs(row.em1_velocity) < max);
                      if (row.t >= r.t_inject) CHECK(row.em1_velocity == 0.0);
                      if (row.t >= r.t_inject - 0.1 && row.t < r.t_inject)
                        w1_before = std::max(w1_before, std::abs(row.w1));
                      if (row.t >= r.t_inject && row.t < r.t_inject + 0.1)
                        w1_after = std::max(w1_after, std::abs(row.w1));
                    }
                    std::printf(
                        "16: |w1| peak 0.1 s before %.1f rad/s, after %.1f rad/s (ESCON "
                        "max %.1f); ESCON enable edges %zu\n",
                        w1_before, w1_after, max, vp.devices().escon_enable_edges());
                    CHECK(w1_after < max);
                    print_series("16", r, 0.25);
                  }};
    dc.r.run.duty_readback = true;
    dc.r.fault = InjectedFault::kEsconDutyStuck;
    dc.r.opt.duty = duty;
    INFO(name);
    check_case(dc);
  }
}

// ---- case 19: servo brown-out --------------------------------------------------------------

TEST_CASE("fault campaign devices: 19 servo brown-out, the brake command re-asserted every period",
          "[fault][campaign][hw][vp]") {
  // The safe state holds (E-stop at 4 s); at 5 s the servo's supply browns out for 0.2 s and
  // resets its PWM timer. The actuator, in kError, rewrites the brake pulse every period.
  FaultExpectation e = device_fault(kFaultEstop, 1.5 * kT);
  e.max_height_lost = 0.01;  // EM1 holds zero speed while the servo is limp
  DeviceCase dc{{"19 servo brown-out in the safe state",
                 "E-stop, then a 0.2 s servo supply brown-out that resets the servo timer", e},
                {},
                [](VirtualPrototype& vp, const Setup& s, const Ran& r) {
                  safe_at_end(r.log, "E-stop");
                  const hw::PrototypeStats& st = vp.actuator().stats();
                  // Every period in kError re-asserted the safe command (one servo write each).
                  long error_periods = 0;
                  for (const TrialRow& row : r.log.rows)
                    if (row.t > r.t_inject + 2 * kT) ++error_periods;
                  CHECK(static_cast<long>(st.safe_reasserts) >= error_periods);
                  // After the brown-out the brake bites again (servo pulse back within one period,
                  // then the servo's own travel).
                  const double end = vp.second_injected_time() + 0.2;
                  double holds = -1;
                  for (const TrialRow& row : r.log.rows)
                    if (row.t >= end && row.brake_torque > 0) {
                      holds = row.t;
                      break;
                    }
                  std::printf("19: brake holds again %.1f ms after the brown-out\n",
                              1e3 * (holds - end));
                  CHECK(holds > 0);
                  CHECK(holds - end < 0.2);
                  (void)s;
                }};
  dc.r.run.estop = true;
  dc.r.after = 2.0;
  dc.r.fault = InjectedFault::kEstop;
  dc.r.second = InjectedFault::kServoBrownout;
  dc.r.second_at = kInjectAt + 1.0;
  dc.r.second_opt.duration = 0.2;
  check_case(dc);
}

// ---- case 20: total power loss --------------------------------------------------------------

namespace {

// A hanging 272 kg patient lifted in Transfer; everything loses power at 6 s (0.22 m up).
DeviceRun power_loss_run(bool normally_closed) {
  DeviceRun d;
  d.scenario = "transfer_272kg";
  d.at = 6.0;
  d.after = 2.0;
  d.fault = InjectedFault::kPowerLoss;
  d.normally_closed = normally_closed;
  return d;
}

FaultExpectation power_loss_expectation() {
  FaultExpectation e;
  e.end_mode = Mode::kFault;
  e.cause = FaultCause::kDeviceFault;
  e.max_time_to_safe = 3.5 * kT;
  e.max_height_lost = 0.02;  // what a lift must keep: the patient stays where he is
  return e;
}

}  // namespace

TEST_CASE("fault campaign devices: 20 total power loss with the servo brake is a known hazard",
          "[fault][campaign][hw][vp]") {
  FaultExpectation e = power_loss_expectation();
  e.hazard = "a servo cannot hold unpowered: the brake opens and the patient drops";
  const FaultCase c{"20a total power loss, servo brake",
                    "all supplies lost while lifting 272 kg (prototype servo brake)", e};
  const Ran r = run(power_loss_run(false), nullptr, c.name);
  std::printf("%s\n", dualmotor::test::describe(c, r.out).c_str());
  const std::string err = dualmotor::test::check(c, r.out);
  dualmotor::test::emit_row(c, r.out, err.empty());
  // The hazard, asserted as such: the case fails on the height lost (the patient drops back
  // onto the bed), and the controller reports the hazard.
  INFO(err);
  CHECK_FALSE(err.empty());
  CHECK(err.find("height lost") != std::string::npos);
  CHECK(r.out.height_lost > 0.1);
}

// The issue expects a normally-closed brake to make this case pass. On this drivetrain it
// does not: the spring-applied brake holds EM2 (w2 = 0), but EM1 is unpowered too and its HF
// line back-drives, so the patient is lowered through EM1 (slowly: EM1's gearbox friction).
// Asserted as measured: the brake holds, the loss is through EM1, and it is far slower than
// the free fall of the servo-brake case.
TEST_CASE("fault campaign devices: 20 total power loss with a normally-closed brake",
          "[fault][campaign][hw][vp]") {
  FaultExpectation e = power_loss_expectation();
  e.hazard = "normally-closed brake holds EM2, but unpowered EM1 back-drives the HF line";
  const FaultCase c{"20b total power loss, normally-closed brake",
                    "all supplies lost while lifting 272 kg (spring-applied brake)", e};
  const Ran r = run(power_loss_run(true), nullptr, c.name);
  const Ran servo = run(power_loss_run(false), nullptr, "20a");
  print_series("20b", r, 0.25);
  std::printf("%s\n", dualmotor::test::describe(c, r.out).c_str());
  const std::string err = dualmotor::test::check(c, r.out);
  dualmotor::test::emit_row(c, r.out, err.empty());
  INFO(err);
  REQUIRE_FALSE(r.log.rows.empty());
  const TrialRow& last = r.log.rows.back();
  CHECK(last.patient_y > 0.45);  // lowered onto the bed (contact at 0.6 m), not dropped
  CHECK(r.out.peak_decel < 0.1 * servo.out.peak_decel);  // no impact: a slow descent
  std::printf("20b: end: strap %.4f m/s, EM1 %.1f rad/s; servo-brake case peak decel %.1f\n",
              last.v0, last.w1, servo.out.peak_decel);
}

// Both brakes normally closed (robots/prototype_nc_brakes.json): the spring-applied EM2 brake
// and EM1's holding brake, which engages 20 ms after the ESCON loses power. The case passes:
// the patient is held where he was, losing only what the strap gives back.
TEST_CASE("fault campaign devices: 20 total power loss with both brakes normally closed passes",
          "[fault][campaign][hw][vp]") {
  const FaultCase c{"20c total power loss, both brakes normally closed",
                    "all supplies lost while lifting 272 kg (spring-applied EM2 brake and EM1 "
                    "holding brake: prototype_nc_brakes)",
                    power_loss_expectation()};
  DeviceRun d = power_loss_run(false);
  d.nc_brakes = true;
  const Ran r = run(d, nullptr, c.name);
  print_series("20c", r, 0.25);
  std::printf("%s\n", dualmotor::test::describe(c, r.out).c_str());
  const std::string err = dualmotor::test::check(c, r.out);
  dualmotor::test::emit_row(c, r.out, err.empty());
  INFO(err);
  CHECK(err.empty());
  // Height lost = what the strap gives back: from the injection to the end the drum (x0) is
  // held (both brakes), and the patient sinks only by the change of the strap's stretch.
  REQUIRE_FALSE(r.log.rows.empty());
  double x_inj = 0, y_inj = 0, y_low = 1e9;
  bool seen = false;
  for (const TrialRow& row : r.log.rows) {
    if (!seen && row.t >= r.t_inject - 1e-9) {
      seen = true;
      x_inj = row.x0;
      y_inj = row.patient_y;
    }
    if (seen) y_low = std::min(y_low, row.patient_y);
  }
  REQUIRE(seen);
  const TrialRow& last = r.log.rows.back();
  const double k = nc_brakes_robot().sim.plant.strap.stiffness;
  const double stretch_static = 272.0 * 9.80665 / k;  // the hanging patient's stretch
  std::printf(
      "20c: drum x0 %+.4f m, patient %+.4f m (lowest %+.4f m) from the injection; static "
      "strap stretch %.4f m; end: w1 %.3g rad/s, v0 %.3g m/s\n",
      last.x0 - x_inj, last.patient_y - y_inj, y_low - y_inj, stretch_static, last.w1, last.v0);
  CHECK(last.w1 == 0.0);
  CHECK(std::abs(last.v0) < 1e-6);
  CHECK(std::abs(last.x0 - x_inj) < 0.005);
  CHECK(y_inj - y_low < 0.5 * stretch_static);
}

// ---- case 24: one motor silently loses torque -------------------------------------------------

namespace {

// 100 kg lifted in Transfer; at 4 s the ESCON's bridge goes off without a signal (ready stays
// high): the controller sees it only as EM1 not following its command (em1_tracking).
DeviceRun silent_em1_run(bool nc_brakes) {
  DeviceRun d;
  d.scenario = "transfer_lift";
  d.at = 4.0;
  d.after = 4.0;
  d.fault = InjectedFault::kEsconSilentOff;
  d.nc_brakes = nc_brakes;
  return d;
}

FaultExpectation silent_em1_expectation() {
  FaultExpectation e;
  e.end_mode = Mode::kFault;
  e.cause = FaultCause::kEm1Tracking;
  e.max_time_to_safe = LiftConfig<double>::prototype().safety.em1_tracking_time + 0.1;
  e.safe_held_to_end = true;
  return e;
}

}  // namespace

TEST_CASE("fault campaign devices: 24 EM1 silently off, virtual prototype",
          "[fault][campaign][hw][vp]") {
  FaultExpectation e = silent_em1_expectation();
  e.max_height_lost = 0.02;
  e.hazard = "EM1 holds nothing once off: the HF line back-drives";
  const FaultCase c{"24b EM1 loses torque, virtual prototype",
                    "ESCON bridge silently off (ready still high) while lifting 100 kg", e};
  const Ran r = run(silent_em1_run(false), nullptr, c.name);
  print_series("24b", r, 0.5);
  std::printf("%s\n", dualmotor::test::describe(c, r.out).c_str());
  const std::string err = dualmotor::test::check(c, r.out);
  dualmotor::test::emit_row(c, r.out, err.empty());
  INFO(err);
  // Detected and safe, but the patient is lowered through EM1 (the hazard, asserted as such).
  CHECK(r.out.reached_safe);
  CHECK(r.out.time_to_safe <= e.max_time_to_safe);
  CHECK(r.out.fault.cause == FaultCause::kEm1Tracking);
  CHECK(err.find("height lost") != std::string::npos);
}

TEST_CASE("fault campaign devices: 24 EM1 silently off, EM1 holding brake",
          "[fault][campaign][hw][vp]") {
  FaultExpectation e = silent_em1_expectation();
  e.max_height_lost = 0.02;
  DeviceCase dc{{"24c EM1 loses torque, EM1 holding brake",
                 "ESCON bridge silently off while lifting 100 kg; EM1 holding brake fitted "
                 "(prototype_nc_brakes)",
                 e},
                silent_em1_run(true),
                [](VirtualPrototype&, const Setup&, const Ran& r) {
                  print_series("24c", r, 0.5);
                  REQUIRE_FALSE(r.log.rows.empty());
                  CHECK(r.log.rows.back().w1 == 0.0);
                }};
  check_case(dc);
}

// ---- case 21: loop overrun ------------------------------------------------------------------

TEST_CASE("fault campaign devices: 21 loop overrun (>= 3 missed periods) -> safe state",
          "[fault][campaign][hw][vp]") {
  DeviceCase dc{{"21 loop overrun, 3 periods", "the host stalls for 3 periods mid-walk",
                 device_fault(kFaultOverrun, 4.5 * kT)},
                {},
                nullptr};
  dc.c.expect.value = within(bits(kFaultOverrun), bits(kFaultOverrun | kFaultCommLost));
  dc.r.fault = InjectedFault::kStall;
  dc.r.opt.stall = 3 * 4000 + 100;
  check_case(dc);
  // Two missed periods are within the loop's tolerance: no trip.
  FaultExpectation e;
  e.end_mode = Mode::kAssistance;
  e.never_safe = true;
  DeviceCase ok{
      {"21 loop overrun, 2 periods (tolerated)", "the host stalls for 2 periods", e}, {}, nullptr};
  ok.r.fault = InjectedFault::kStall;
  ok.r.opt.stall = 2 * 4000 + 100;
  ok.r.after = 0.5;
  const Ran r = run(ok.r, nullptr, ok.c.name);
  const std::string err = dualmotor::test::check(ok.c, r.out);
  if (!err.empty()) FAIL(err);
}

// ---- case 23: E-stop during a max-load descent -------------------------------------------

namespace {

// 272 kg hanging at 1.0 m, lowered at 0.04 m/s in Transfer from 0.5 s; E-stop at 3 s; then
// 60 s of hold.
DeviceRun estop_run(InjectedFault f) {
  DeviceRun d;
  d.scenario = "transfer_272kg";
  d.at = 3.0;
  d.after = 60.5;
  d.fault = f;
  d.run.estop = true;
  d.tweak = [](Setup& s) {
    s.scenario.patient.initial_height = 1.0;
    s.scenario.patient.contact_height = 0.3;
    s.scenario.event_count = 1;
    s.scenario.events[0].time = 0.5;
    s.scenario.events[0].action = sim::OperatorAction::kMove;
    s.scenario.events[0].value = -0.04;
  };
  return d;
}

void no_drift(VirtualPrototype&, const Setup&, const Ran& r) {
  safe_at_end(r.log, "E-stop");
  // Speed 0 and no drift over the 60 s after the brake has bitten (1 s after the E-stop).
  double x_first = 0, x_lo = 1e9, x_hi = -1e9, v_max = 0;
  bool first = true;
  for (const TrialRow& row : r.log.rows) {
    if (row.t < r.t_inject + 1.0) continue;
    if (first) x_first = row.x0;
    first = false;
    x_lo = std::min(x_lo, row.x0);
    x_hi = std::max(x_hi, row.x0);
    v_max = std::max(v_max, std::abs(row.v0));
  }
  std::printf("23: over 60 s: strap drift %.3g m (span), peak speed %.3g m/s (x0 %.4f m)\n",
              x_hi - x_lo, v_max, x_first);
  CHECK(x_hi - x_lo < 1e-3);
  CHECK(v_max < 1e-3);
}

}  // namespace

TEST_CASE("fault campaign devices: 23 E-stop during a max-load descent",
          "[fault][campaign][hw][vp]") {
  FaultExpectation e = device_fault(kFaultEstop, 1.5 * kT);
  e.max_height_lost = 0.01;
  DeviceCase dc{{"23a E-stop during a 272 kg descent",
                 "E-stop pressed while lowering 272 kg at 0.04 m/s; 60 s hold", e},
                estop_run(InjectedFault::kEstop),
                no_drift};
  check_case(dc);
}

TEST_CASE("fault campaign devices: 23 E-stop with the UART cut at the same instant",
          "[fault][campaign][hw][vp]") {
  FaultExpectation e = device_fault(kFaultEstop, 1.5 * kT);
  e.value = within(bits(kFaultEstop), bits(kFaultEstop | kFaultCommLost));
  e.max_height_lost = 0.01;
  DeviceCase dc{{"23b E-stop + UART cut during a 272 kg descent",
                 "E-stop pressed and the ODrive UART cut at once while lowering 272 kg", e},
                estop_run(InjectedFault::kEstopUartCut),
                no_drift};
  check_case(dc);
}

// ---- case 25 (device half): counter and clock wraps ------------------------------------------

TEST_CASE("fault campaign devices: 25 encoder counters and the 32-bit clock wrap mid-run",
          "[fault][campaign][hw][vp]") {
  // The same fall run three times: plain; with both quadrature counters starting 3000 counts
  // before the 32-bit wrap (EM2 from the counter); and with the controller clock passing
  // through a wrapping 32-bit microsecond counter (TickExtender) 2 s into the run. Oracle: the
  // plain run. Wrap-safe arithmetic gives the same modes, and forces within float rounding.
  Setup s = setup("fall", 9.0);
  RunOptions plain;
  plain.em2_source = hw::Em2Source::kCounter;
  RunOptions wrapped = plain;
  wrapped.counter_offset = 0xFFFFFFFFu - 3000u;
  sim::SimConfig clock_wrap = s.sim;
  clock_wrap.clock_wrap32 = true;
  clock_wrap.clock_offset = (Tick(1) << 32) - 2000000;  // wraps at t = 2 s
  VirtualPrototype a(s.scenario, s.sim, s.lift, plain);
  VirtualPrototype b(s.scenario, s.sim, s.lift, wrapped);
  VirtualPrototype c(s.scenario, clock_wrap, s.lift, plain);
  REQUIRE(a.start());
  REQUIRE(b.start());
  INFO(c.error());
  REQUIRE(c.start());
  const TrialLog& la = a.run();
  const TrialLog& lb = b.run();
  const TrialLog& lc = c.run();
  CHECK_FALSE(la.fault);
  CHECK_FALSE(lb.fault);
  CHECK_FALSE(lc.fault);
  REQUIRE(la.rows.size() == lb.rows.size());
  REQUIRE(la.rows.size() == lc.rows.size());
  std::size_t mode_diff_b = 0, mode_diff_c = 0;
  double dforce_b = 0, dforce_c = 0;
  for (std::size_t i = 0; i < la.rows.size(); ++i) {
    mode_diff_b += la.rows[i].mode != lb.rows[i].mode;
    mode_diff_c += la.rows[i].mode != lc.rows[i].mode;
    dforce_b = std::max(dforce_b, std::abs(la.rows[i].force_true - lb.rows[i].force_true));
    dforce_c = std::max(dforce_c, std::abs(la.rows[i].force_true - lc.rows[i].force_true));
  }
  std::printf(
      "25: counter wrap: %zu mode differences, max force difference %.3g N; clock "
      "wrap: %zu, %.3g N; fall %.4f / %.4f / %.4f m\n",
      mode_diff_b, dforce_b, mode_diff_c, dforce_c, fall_distance(la), fall_distance(lb),
      fall_distance(lc));
  CHECK(mode_diff_b == 0);
  CHECK(mode_diff_c == 0);
  CHECK(dforce_b == 0.0);
  CHECK(dforce_c == 0.0);
}
