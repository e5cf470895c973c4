// SPDX-License-Identifier: MIT
// Lift controller and safety monitor: every fault cause (NaN in each field, out-of-range, bad
// dt, stale encoder, stale load cell, clock, each fault bit) -> safe command + the right cause,
// latched until a reset that is refused while the cause persists; transfer jog and weighing;
// refusals reported in the status; the brake-first mode changes; the output stage; and the
// complete trial (weigh -> assistance -> fall -> arrest -> recovery -> transfer) on the test
// plant of tests/support/lift_plant.hpp.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include <dualmotor/control/lift_controller.hpp>

#include "support/alloc_counter.hpp"
#include "support/lift_plant.hpp"

using dualmotor::Command;
using dualmotor::FaultCause;
using dualmotor::LiftConfig;
using dualmotor::LiftController;
using dualmotor::MeasurementField;
using dualmotor::Measurements;
using dualmotor::Mode;
using dualmotor::OperatorInput;
using dualmotor::Request;
using dualmotor::test::AllocationGuard;

namespace {

// A consistent, healthy measurement stream at 250 Hz (lift standing still, 300 N on the strap).
template <typename S>
struct Stream {
  dualmotor::Tick t = 0;  // [us]
  Measurements<S> next() {
    t += 4000;
    Measurements<S> m;
    m.time = t;
    m.encoder_stamp = t;
    m.force = S(300);
    m.force_stamp = t - 2000;
    return m;
  }
};

template <typename S>
void check_safe(const Command<S>& c, const LiftConfig<S>& cfg) {
  CHECK(c.em1_mode == dualmotor::Em1Mode::kVelocity);
  CHECK(c.em1_velocity == S(0));
  CHECK(c.em2_torque == S(0));
  CHECK(c.brake_angle == cfg.brake.angle_max);
  CHECK(c.brake_torque == cfg.brake.max_torque());
}

std::string text(const dualmotor::SafetyFault& f) {
  char buf[200];
  f.format(buf, sizeof buf);
  return buf;
}

// Runs the controller on a healthy stream for `n` periods.
template <typename S>
Command<S> run_ok(LiftController<S>& lc, Stream<S>& s, int n,
                  const OperatorInput<S>& op = OperatorInput<S>{}) {
  Command<S> c;
  AllocationGuard g;
  for (int k = 0; k < n; ++k) c = lc.step(s.next(), k == 0 ? op : OperatorInput<S>{}, S(0.004));
  CHECK(g.count() == 0);
  return c;
}

}  // namespace

TEMPLATE_TEST_CASE("each fault cause gives the safe command and the right cause, latched",
                   "[safety]", float, double) {
  using S = TestType;
  auto cfg = LiftConfig<S>::prototype();
  // One non-finite load-cell sample faults at once here (dropping up to N in a row is case 01
  // of tests/test_fault_campaign.cpp).
  cfg.safety.force_nonfinite_samples = 1;
  REQUIRE(cfg.validate().ok());
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();

  struct Case {
    const char* name;
    FaultCause cause;
    MeasurementField field;
    void (*corrupt)(Measurements<S>&, S&);
  };
  const Case cases[] = {
      {"theta1 NaN", FaultCause::kNonFinite, MeasurementField::kTheta1,
       [](Measurements<S>& m, S&) { m.theta1 = std::numeric_limits<S>::quiet_NaN(); }},
      {"theta2 inf", FaultCause::kNonFinite, MeasurementField::kTheta2,
       [](Measurements<S>& m, S&) { m.theta2 = std::numeric_limits<S>::infinity(); }},
      {"w1 NaN", FaultCause::kNonFinite, MeasurementField::kW1,
       [](Measurements<S>& m, S&) { m.w1 = std::numeric_limits<S>::quiet_NaN(); }},
      {"w2 NaN", FaultCause::kNonFinite, MeasurementField::kW2,
       [](Measurements<S>& m, S&) { m.w2 = std::numeric_limits<S>::quiet_NaN(); }},
      {"encoder stamp missing", FaultCause::kClock, MeasurementField::kEncoderStamp,
       [](Measurements<S>& m, S&) { m.encoder_stamp = dualmotor::kNoStamp; }},
      {"force NaN", FaultCause::kNonFinite, MeasurementField::kForce,
       [](Measurements<S>& m, S&) { m.force = std::numeric_limits<S>::quiet_NaN(); }},
      {"force stamp missing", FaultCause::kLoadCellStale, MeasurementField::kForceStamp,
       [](Measurements<S>& m, S&) { m.force_stamp = dualmotor::kNoStamp; }},
      {"force stamp in the future", FaultCause::kClock, MeasurementField::kForceStamp,
       [](Measurements<S>& m, S&) { m.force_stamp = m.time + 10000; }},
      {"dt NaN", FaultCause::kNonFinite, MeasurementField::kDt,
       [](Measurements<S>&, S& dt) { dt = std::numeric_limits<S>::quiet_NaN(); }},
      {"dt too short", FaultCause::kDtOutOfRange, MeasurementField::kDt,
       [](Measurements<S>&, S& dt) { dt = S(5e-5); }},
      {"dt too long", FaultCause::kDtOutOfRange, MeasurementField::kDt,
       [](Measurements<S>&, S& dt) { dt = S(0.05); }},
      {"dt negative", FaultCause::kDtOutOfRange, MeasurementField::kDt,
       [](Measurements<S>&, S& dt) { dt = S(-0.004); }},
      {"EM1 overspeed", FaultCause::kEm1Overspeed, MeasurementField::kW1,
       [](Measurements<S>& m, S&) { m.w1 = S(-1200); }},  // 1.5 x 794.7 = 1192 rad/s
      {"EM2 overspeed", FaultCause::kEm2Overspeed, MeasurementField::kW2,
       [](Measurements<S>& m, S&) { m.w2 = S(580); }},  // 1.5 x 384.6 = 576.9 rad/s
      {"force below -margin", FaultCause::kForceLow, MeasurementField::kForce,
       [](Measurements<S>& m, S&) { m.force = S(-51); }},
      {"force above max", FaultCause::kForceHigh, MeasurementField::kForce,
       [](Measurements<S>& m, S&) { m.force = S(4000); }},  // 1.25 x 3118 = 3898 N
      {"time backwards", FaultCause::kClock, MeasurementField::kTime,
       [](Measurements<S>& m, S&) { m.time = m.time - 100000; }},
      {"time jumps 5 s ahead (then back)", FaultCause::kClock, MeasurementField::kTime,
       [](Measurements<S>& m, S&) { m.time = m.time + 5000000; }},
      {"time 2^62 us", FaultCause::kClock, MeasurementField::kTime,
       [](Measurements<S>& m, S&) { m.time = dualmotor::Tick(1) << 62; }},
      {"encoder stamp in the future", FaultCause::kClock, MeasurementField::kEncoderStamp,
       [](Measurements<S>& m, S&) { m.encoder_stamp = m.time + 10000; }},
  };
  (void)nan;
  (void)inf;
  for (const Case& cs : cases) {
    LiftController<S> lc(cfg);
    Stream<S> s;
    run_ok(lc, s, 10);
    REQUIRE(lc.status().mode == Mode::kTransfer);
    auto m = s.next();
    S dt = S(0.004);
    cs.corrupt(m, dt);
    Command<S> c;
    {
      AllocationGuard g;
      c = lc.step(m, OperatorInput<S>{}, dt);
      CHECK(g.count() == 0);
    }
    CAPTURE(cs.name, text(lc.status().fault));
    CHECK(lc.status().mode == Mode::kFault);
    CHECK(lc.status().fault.cause == cs.cause);
    CHECK(lc.status().fault.field == cs.field);
    check_safe(c, cfg);
    // Latched: healthy data afterwards keeps the fault until an operator reset.
    c = run_ok(lc, s, 20);
    CHECK(lc.status().mode == Mode::kFault);
    CHECK(lc.status().fault.cause == cs.cause);
    check_safe(c, cfg);
    OperatorInput<S> reset;
    reset.request = Request::kReset;
    run_ok(lc, s, 2, reset);
    CHECK(lc.status().mode == Mode::kTransfer);
    CHECK_FALSE(lc.status().fault.active());
  }
}

TEMPLATE_TEST_CASE("each fault bit gives kDeviceFault with that bit", "[safety]", float, double) {
  using S = TestType;
  const auto cfg = LiftConfig<S>::prototype();
  for (std::uint32_t bit = 1; bit <= dualmotor::kFaultEncoder; bit <<= 1) {
    LiftController<S> lc(cfg);
    Stream<S> s;
    run_ok(lc, s, 5);
    auto m = s.next();
    m.faults = bit;
    const auto c = lc.step(m, OperatorInput<S>{}, S(0.004));
    CAPTURE(bit);
    CHECK(lc.status().mode == Mode::kFault);
    CHECK(lc.status().fault.cause == FaultCause::kDeviceFault);
    CHECK(lc.status().fault.faults == bit);
    check_safe(c, cfg);
    CHECK(lc.status().power_loss_hazard == (bit == dualmotor::kFaultPowerLoss));
  }
  // A normally closed brake removes the power-loss hazard (the command is the same).
  auto nc = cfg;
  nc.actuator.brake.normally_closed = true;
  LiftController<S> lc(nc);
  Stream<S> s;
  auto m = s.next();
  m.faults = dualmotor::kFaultPowerLoss;
  const auto c = lc.step(m, OperatorInput<S>{}, S(0.004));
  CHECK_FALSE(lc.status().power_loss_hazard);
  CHECK(lc.status().brake_holds_without_power);
  check_safe(c, nc);
}

TEMPLATE_TEST_CASE("stale encoder and stale load cell", "[safety]", float, double) {
  using S = TestType;
  const auto cfg = LiftConfig<S>::prototype();
  SECTION("encoder stamp repeated: faults at the 5th repeat, not before") {
    LiftController<S> lc(cfg);
    Stream<S> s;
    run_ok(lc, s, 5);
    auto m0 = s.next();
    const dualmotor::Tick frozen = m0.encoder_stamp;
    lc.step(m0, OperatorInput<S>{}, S(0.004));  // the last fresh stamp
    for (int k = 1; k <= 5; ++k) {
      auto m = s.next();
      m.encoder_stamp = frozen;
      lc.step(m, OperatorInput<S>{}, S(0.004));
      CAPTURE(k);
      CHECK((lc.status().mode == Mode::kFault) == (k >= 5));
    }
    CHECK(lc.status().fault.cause == FaultCause::kEncoderStale);
    // Reset refused while the stamp stays frozen; accepted once it advances again.
    OperatorInput<S> reset;
    reset.request = Request::kReset;
    auto m = s.next();
    m.encoder_stamp = frozen;
    lc.step(m, reset, S(0.004));
    CHECK(lc.status().mode == Mode::kFault);
    CHECK(lc.status().refusal.code == dualmotor::RefusalCode::kFaultPersists);
    CHECK_FALSE(lc.status().request_accepted);
    lc.step(s.next(), OperatorInput<S>{}, S(0.004));
    lc.step(s.next(), reset, S(0.004));
    CHECK(lc.status().request_accepted);
    CHECK(lc.status().mode == Mode::kTransfer);
  }
  SECTION("load cell older than 0.25 s (10 Hz is fine)") {
    LiftController<S> lc(cfg);
    Stream<S> s;
    // A 10 Hz load cell: stamp updates every 0.1 s. No fault for 2 s.
    dualmotor::Tick last = 0;
    for (int k = 0; k < 500; ++k) {
      auto m = s.next();
      if (s.t - last >= 100000) last = s.t;
      m.force_stamp = last;
      lc.step(m, OperatorInput<S>{}, S(0.004));
    }
    CHECK(lc.status().mode == Mode::kTransfer);
    // Then it stops: the first period with age > 0.25 s faults.
    int k = 0;
    while (lc.status().mode != Mode::kFault && k < 200) {
      auto m = s.next();
      m.force_stamp = last;
      lc.step(m, OperatorInput<S>{}, S(0.004));
      ++k;
    }
    CHECK(lc.status().fault.cause == FaultCause::kLoadCellStale);
    CHECK(lc.status().fault.value > 0.25);
    CHECK(lc.status().fault.value < 0.25 + 0.004 + 1e-4);
    OperatorInput<S> reset;
    reset.request = Request::kReset;
    auto m = s.next();
    m.force_stamp = last;
    lc.step(m, reset, S(0.004));
    CHECK(lc.status().mode == Mode::kFault);
    CHECK(lc.status().refusal.code == dualmotor::RefusalCode::kFaultPersists);
    run_ok(lc, s, 2, reset);
    CHECK(lc.status().mode == Mode::kTransfer);
  }
}

TEMPLATE_TEST_CASE("transfer: jog and latched Up/Down, brake closed, EM2 off", "[lift][transfer]",
                   float, double) {
  using S = TestType;
  const auto cfg = LiftConfig<S>::prototype();
  LiftController<S> lc(cfg);
  Stream<S> s;
  OperatorInput<S> op;
  op.jog = S(0.5);
  auto c = lc.step(s.next(), op, S(0.004));
  // 0.5 x 0.04 m/s at the strap = 0.02 m/s; EM1 speed = v R1 / r = 300 rad/s.
  CHECK(double(c.em1_velocity) == Approx(300).epsilon(1e-5));
  CHECK(c.em2_torque == S(0));
  CHECK(c.brake_angle == cfg.brake.angle_max);
  op.jog = S(3);  // limited and reported
  c = lc.step(s.next(), op, S(0.004));
  CHECK(double(c.em1_velocity) == Approx(600).epsilon(1e-5));
  CHECK((lc.status().saturation & dualmotor::kSatJog) != 0u);
  op.jog = std::numeric_limits<S>::quiet_NaN();
  c = lc.step(s.next(), op, S(0.004));
  CHECK(c.em1_velocity == S(0));
  OperatorInput<S> down;
  down.request = Request::kDown;
  c = lc.step(s.next(), down, S(0.004));
  CHECK(double(c.em1_velocity) == Approx(-600).epsilon(1e-5));
  c = run_ok(lc, s, 10);
  CHECK(double(c.em1_velocity) == Approx(-600).epsilon(1e-5));  // latched
  OperatorInput<S> stop;
  stop.request = Request::kStop;
  c = lc.step(s.next(), stop, S(0.004));
  CHECK(c.em1_velocity == S(0));
}

TEMPLATE_TEST_CASE("weighing in Transfer, and refusals reported in the status", "[lift][weighing]",
                   float, double) {
  using S = TestType;
  const auto cfg = LiftConfig<S>::prototype();
  LiftController<S> lc(cfg);
  Stream<S> s;
  OperatorInput<S> assist;
  assist.request = Request::kSwitchToAssistance;
  lc.step(s.next(), assist, S(0.004));
  CHECK(lc.status().refusal.code == dualmotor::RefusalCode::kMassUnknown);
  CHECK(lc.status().mode == Mode::kTransfer);
  // The patient hangs still: 702 N. After settle + 8 samples the mass is 702 / g.
  auto feed = [&](int n, S force) {
    for (int k = 0; k < n; ++k) {
      auto m = s.next();
      m.force = force;
      m.force_stamp = m.time;  // fresh every period
      lc.step(m, OperatorInput<S>{}, S(0.004));
    }
  };
  feed(200, S(702));
  REQUIRE(lc.status().mass_valid);
  CHECK(double(lc.status().patient_mass) == Approx(702 / 9.80665).epsilon(1e-5));
  CHECK(lc.status().mass_source == dualmotor::MassSource::kWeighed);
  auto m = s.next();
  m.force = S(702);
  m.force_stamp = m.time;
  lc.step(m, assist, S(0.004));
  CHECK(lc.status().refusal.code == dualmotor::RefusalCode::kStrapLoadExceedsHs);
  char buf[128];
  lc.status().refusal.format(buf, sizeof buf);
  CHECK(std::string(buf) == "strap load 702 N exceeds the HS line's 580 N capacity");
  // The patient stands (strap load drops to 250 N): a lower weighing does not lower the mass.
  feed(200, S(250));
  CHECK(double(lc.status().patient_mass) == Approx(702 / 9.80665).epsilon(1e-5));
  m = s.next();
  m.force = S(250);
  m.force_stamp = m.time;
  lc.step(m, assist, S(0.004));
  CHECK(lc.status().request_accepted);
  CHECK(lc.status().mode == Mode::kAssistance);
}

TEST_CASE("configure rejects an invalid config and keeps the old one", "[lift][config]") {
  auto cfg = LiftConfig<double>::prototype();
  LiftController<double> lc(cfg);
  auto bad = cfg;
  bad.transfer_speed = 0.5;  // EM1 cannot: 794.7 rad/s x 0.04 / 600 = 0.053 m/s
  auto v = lc.configure(bad);
  CHECK_FALSE(v.ok());
  CHECK(lc.config().transfer_speed == 0.04);
  bad = cfg;
  bad.unloading_force = 700;
  CHECK_FALSE(lc.configure(bad).ok());
  bad = cfg;
  bad.brake.angle_open = 2.0;
  CHECK_FALSE(lc.configure(bad).ok());
  auto good = cfg;
  good.transfer_speed = 0.03;
  CHECK(lc.configure(good).ok());
  CHECK(lc.config().transfer_speed == 0.03);
  // An invalid config at construction: unconfigured, Fault, reported; the command is the safe
  // command of the GIVEN robot, never the prototype's. Here even its brake calibration is
  // invalid (angle_open beyond contact): EM1 holds, EM2 off, the servo at the end of its travel.
  LiftController<double> lc2(bad);
  Stream<double> s;
  auto c = lc2.step(s.next(), OperatorInput<double>{}, 0.004);
  CHECK_FALSE(lc2.status().config_valid);
  CHECK(lc2.status().mode == Mode::kFault);
  CHECK(lc2.status().fault.cause == FaultCause::kInvalidConfig);
  CHECK(c.em1_mode == dualmotor::Em1Mode::kVelocity);
  CHECK(c.em1_velocity == 0.0);
  CHECK(c.em2_torque == 0.0);
  CHECK(c.brake_angle == bad.brake.servo.angle_range);
  CHECK(c.brake_torque == 0.0);
  // Another robot whose calibration is valid (its caliper closes at 2.0 rad) but whose config
  // is not: its own closed angle, not the prototype's 2.4 rad.
  auto other = cfg;
  other.brake.angle_max = 2.0;
  other.brake.k = other.actuator.brake.max_torque / (2.0 - other.brake.angle_contact);
  other.transfer_speed = 0.5;
  LiftController<double> lc3(other);
  for (int k = 0; k < 10; ++k) {
    c = lc3.step(s.next(), OperatorInput<double>{}, 0.004);
    CHECK(c.brake_angle == 2.0);
    CHECK(c.brake_torque == Approx(other.brake.max_torque()));
    CHECK(c.em1_velocity == 0.0);
    CHECK(c.em2_torque == 0.0);
  }
  CHECK(lc3.status().mode == Mode::kFault);
  CHECK_FALSE(lc3.issues().ok());
}

namespace {

// Runs the controller against the test plant; returns the command of the last period.
struct Trial {
  dualmotor::test::LiftPlant plant;
  LiftController<double> lc;
  Command<double> cmd;
  Trial(const LiftConfig<double>& cfg, double mass)
      : plant(cfg.actuator, cfg.brake, mass), lc(cfg) {
    plant.servo = cfg.brake.angle_max;
    cmd.brake_angle = cfg.brake.angle_max;
  }
  void period(const OperatorInput<double>& op = OperatorInput<double>{}) {
    cmd = lc.step(plant.measure(), op, 0.004);
    plant.advance(cmd, 0.004);
  }
};

}  // namespace

TEST_CASE("complete trial on the plant: weigh, assist, fall, arrest, recover, transfer",
          "[lift][trial]") {
  for (const auto algo : {dualmotor::ForceAlgorithm::kOpenLoop, dualmotor::ForceAlgorithm::kDob}) {
    const auto cfg = LiftConfig<double>::prototype(algo);
    REQUIRE(cfg.validate().ok());
    Trial tr(cfg, 68.0);
    tr.plant.support = false;  // hanging in the harness: weighing
    std::vector<Mode> modes;
    modes.reserve(16);
    modes.push_back(tr.lc.status().mode);
    auto track = [&] {
      if (tr.lc.status().mode != modes.back()) modes.push_back(tr.lc.status().mode);
    };
    AllocationGuard g;
    for (int k = 0; k < 400; ++k) tr.period();  // 1.6 s
    REQUIRE(tr.lc.status().mass_valid);
    const double m_w = tr.lc.status().patient_mass;
    // The patient stands: the floor takes most of the weight.
    tr.plant.support = true;
    tr.plant.support_x = tr.plant.x0 + 0.025;
    for (int k = 0; k < 100; ++k) tr.period();
    OperatorInput<double> assist;
    assist.request = Request::kSwitchToAssistance;
    tr.period(assist);
    const bool accepted = tr.lc.status().request_accepted;
    track();
    // Assist for 3 s: the force settles at the 200 N unloading.
    double err_sum = 0;
    int err_n = 0;
    for (int k = 0; k < 750; ++k) {
      tr.period();
      track();
      if (k > 375) {
        err_sum += std::abs(tr.plant.tension - 200.0);
        ++err_n;
      }
    }
    const double x_before = tr.plant.x0;
    // Legs give way.
    tr.plant.support = false;
    double x_min = 1e9;
    for (int k = 0; k < 2500 && tr.lc.status().mode != Mode::kFallRecovery; ++k) {
      tr.period();
      track();
      x_min = std::min(x_min, tr.plant.x0);
    }
    const double x_det = tr.lc.status().detection.height;  // controller's x0 frame
    for (int k = 0; k < 5000 && tr.lc.status().mode == Mode::kFallRecovery; ++k) {
      tr.period();
      track();
    }
    const std::size_t allocs = g.count();
    const auto& st = tr.lc.status();
    INFO("algorithm " << int(algo) << ": weighed " << m_w << " kg, mean |F - 200| "
                      << err_sum / std::max(1, err_n) << " N, detected at " << st.detection.speed
                      << " m/s, fall " << (x_before - x_min)
                      << " m below the standing height, recovered to x0 " << st.x0 << " (target "
                      << x_det << ")");
    if (std::getenv("DUALMOTOR_VERBOSE") != nullptr) {
      std::printf(
          "trial algo %d: mass %.2f kg, |F-200| %.2f N, v_det %.3f, x_fall %.3f m, "
          "x0 end %.4f target %.4f\n",
          int(algo), m_w, err_sum / std::max(1, err_n), st.detection.speed, x_before - x_min, st.x0,
          x_det);
    }
    CHECK(allocs == 0);
    CHECK(m_w == Approx(68.0).epsilon(0.01));
    CHECK(accepted);
    REQUIRE(modes.size() == 5);
    CHECK(modes[0] == Mode::kTransfer);
    CHECK(modes[1] == Mode::kAssistance);
    CHECK(modes[2] == Mode::kFallArrest);
    CHECK(modes[3] == Mode::kFallRecovery);
    CHECK(modes[4] == Mode::kTransfer);
    CHECK(err_sum / std::max(1, err_n) < 10.0);  // 5 % of 200 N
    CHECK(st.detection.speed <= -0.90);
    CHECK(std::abs(st.x0 - x_det) <= cfg.recovery_tolerance + 1e-9);
    CHECK(std::abs(tr.plant.v0) < 0.01);
    CHECK(tr.plant.stuck);
    CHECK(tr.cmd.brake_angle == cfg.brake.angle_max);
  }
}

TEST_CASE("Assistance -> Transfer: the brake closes before EM2 lets go", "[lift][transfer]") {
  const auto cfg = LiftConfig<double>::prototype(dualmotor::ForceAlgorithm::kOpenLoop);
  Trial tr(cfg, 80.0);
  OperatorInput<double> mass;
  mass.request = Request::kSetPatientMass;
  mass.value = 80;
  tr.plant.support = true;
  tr.plant.support_x = 0.03;
  tr.period(mass);
  for (int k = 0; k < 100; ++k) tr.period();
  OperatorInput<double> assist;
  assist.request = Request::kSwitchToAssistance;
  tr.period(assist);
  REQUIRE(tr.lc.status().mode == Mode::kAssistance);
  for (int k = 0; k < 500; ++k) tr.period();
  const double tau_assist = tr.cmd.em2_torque;
  CHECK(tau_assist == Approx(200 * 0.04 / 18).epsilon(0.05));
  OperatorInput<double> to_transfer;
  to_transfer.request = Request::kSwitchToTransfer;
  tr.period(to_transfer);
  REQUIRE(tr.lc.status().mode == Mode::kTransfer);
  // While the servo travels open -> max (1.83 rad at 8.055 rad/s = 0.23 s) EM2 keeps its torque.
  int k = 0;
  double t_closed = -1, t_zero = -1;
  const double x_start = tr.plant.x0;
  double x_dev = 0;
  for (; k < 300; ++k) {
    tr.period();
    x_dev = std::max(x_dev, std::abs(tr.plant.x0 - x_start));
    if (t_closed < 0 && tr.lc.status().brake_angle_estimate >= cfg.brake.angle_max) t_closed = k;
    if (t_closed < 0) CHECK(tr.cmd.em2_torque == Approx(tau_assist).epsilon(1e-9));
    if (t_zero < 0 && tr.cmd.em2_torque == 0.0) t_zero = k;
  }
  const double travel = (cfg.brake.angle_max - cfg.brake.angle_open) / cfg.brake.servo.max_speed;
  CHECK(t_closed * 0.004 == Approx(travel).margin(0.008));
  // Then 0.05 s settle + 0.2 s ramp.
  CHECK((t_zero - t_closed) * 0.004 == Approx(0.25).margin(0.009));
  CHECK_FALSE(tr.lc.status().engaging);
  CHECK(x_dev < 0.01);  // the patient did not drop
}
