// SPDX-License-Identifier: MIT
// SimulatedActuator<S> behind the Actuator<S> interface (float and double): allocation-free
// control loops, control-period sub-stepping, fault injection, power loss for both brake
// types, NaN and frozen sensors, non-finite commands; the brake servo's delay and rate limit,
// the non-linear servo-angle map, EM2's current-loop bandwidth, the driver voltage limit;
// the recorder and its CSV output.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>

#include <dualmotor/sim/recorder_io.hpp>
#include <dualmotor/sim/sim.hpp>

#include "support/alloc_counter.hpp"

using dualmotor::Actuator;
using dualmotor::Command;
using dualmotor::Em1Mode;
using dualmotor::IoStatus;
using dualmotor::Measurements;
using namespace dualmotor::sim;

TEMPLATE_TEST_CASE("control loop through the Actuator interface allocates nothing",
                   "[sim][actuator][rt]", float, double) {
  using S = TestType;
  SimulatedActuator<S> sim(prototype_sim_config(1));
  Actuator<S>& act = sim;
  Recorder<S> rec(300, 2);
  Measurements<S> m;
  Command<S> cmd;
  cmd.brake_angle = S(2.4);
  dualmotor::test::AllocationGuard guard;
  for (int k = 0; k < 250; ++k) {
    CHECK(act.read(m) == IoStatus::kOk);
    cmd.em1_velocity = S(100) * S(std::sin(0.02 * k));
    cmd.em2_torque = S(0.1);
    CHECK(act.write(cmd) == IoStatus::kOk);
    sim.advance(S(0.004));
    const S extra[2] = {m.force, S(k)};
    rec.record(sim, 0, extra, 2);
  }
  CHECK(guard.count() == 0);
  CHECK(act.faults() == 0u);
  CHECK(sim.time() == Approx(1.0).margin(1e-12));  // 250 periods of 40 physics steps
  CHECK(sim.plant().steps() == 10000);
  CHECK(rec.rows() == 250);
  CHECK(std::isfinite(static_cast<double>(m.force)));
}

TEST_CASE("float and double actuators drive the same double-precision physics", "[sim][actuator]") {
  SimulatedActuator<float> f(prototype_sim_config(1));
  SimulatedActuator<double> d(prototype_sim_config(1));
  Command<float> cf;
  Command<double> cd;
  cf.brake_angle = 2.25f;
  cd.brake_angle = 2.25;
  for (int k = 0; k < 200; ++k) {
    cf.em1_velocity = (k % 50 < 25) ? 250.0f : -125.5f;  // exactly representable in both
    cd.em1_velocity = (k % 50 < 25) ? 250.0 : -125.5;
    f.write(cf);
    d.write(cd);
    f.advance(0.004f);
    d.advance(0.004);
  }
  CHECK(f.plant().x0() == d.plant().x0());
  CHECK(f.plant().strap_tension() == d.plant().strap_tension());
}

TEST_CASE("brake servo: transport delay, then the rate limit; travel clamped",
          "[sim][actuator][brake]") {
  BrakeServoConfig cfg;  // delay 20 ms, 8 rad/s
  BrakeServo servo(cfg);
  const double dt = 1e-4;
  servo.command(0.0, 2.0);
  double angle_at_delay = -1, angle_later = -1;
  for (long k = 0; k < 5000; ++k) {
    const double t = k * dt;
    servo.step(t, dt, true);
    if (k == 199) angle_at_delay = servo.angle();     // t = 19.9 ms: not yet moving
    if (k == 200 + 999) angle_later = servo.angle();  // 1000 steps of motion
  }
  CHECK(angle_at_delay == 0.0);
  // Closed form: the servo moves at 8 rad/s once the command is due: 1000 dt * 8 rad/s.
  CHECK(angle_later == Approx(1000 * dt * cfg.rate_limit).epsilon(1e-9));
  CHECK(servo.angle() == Approx(2.0).epsilon(1e-12));
  servo.command(0.5, 99.0);  // beyond the travel
  for (long k = 5000; k < 20000; ++k) servo.step(k * dt, dt, true);
  CHECK(servo.angle() == Approx(cfg.angle_max));
  // Unpowered: a hobby servo goes limp (does not move), the caliper opens (normally open).
  servo.command(1.5, 0.0);
  for (long k = 20000; k < 30000; ++k) servo.step(k * dt, dt, false);
  CHECK(servo.angle() == Approx(cfg.angle_max));
  CHECK(servo.kinetic_capacity(false) == 0.0);
  BrakeServoConfig nc = cfg;
  nc.normally_closed = true;
  CHECK(BrakeServo(nc).kinetic_capacity(false) == nc.max_torque);
}

TEST_CASE("brake map: monotone, preloaded, slightly progressive, so a linear fit is imperfect",
          "[sim][actuator][brake]") {
  const BrakeServoConfig cfg = prototype_plant_config().brake;
  CHECK(cfg.torque_at(cfg.contact_angle) == 0.0);
  CHECK(cfg.torque_at(cfg.full_angle) == Approx(cfg.max_torque));
  CHECK(cfg.torque_at(cfg.angle_max) == Approx(cfg.max_torque));
  double prev = -1;
  for (int i = 0; i <= 1000; ++i) {
    const double a = cfg.angle_min + (cfg.angle_max - cfg.angle_min) * i / 1000.0;
    const double t = cfg.torque_at(a);
    CHECK(t >= prev);
    prev = t;
  }
  // Least-squares line through 20 calibration points in the working range: the residual is
  // non-zero (the controller's linear calibration is an approximation), but small.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const int n = 20;
  for (int i = 0; i < n; ++i) {
    const double a =
        cfg.contact_angle + 0.1 + (cfg.full_angle - cfg.contact_angle - 0.1) * i / (n - 1);
    const double t = cfg.torque_at(a);
    sx += a;
    sy += t;
    sxx += a * a;
    sxy += a * t;
  }
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  const double icpt = (sy - slope * sx) / n;
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    const double a =
        cfg.contact_angle + 0.1 + (cfg.full_angle - cfg.contact_angle - 0.1) * i / (n - 1);
    worst = std::max(worst, std::abs(cfg.torque_at(a) - (slope * a + icpt)));
  }
  INFO("linear fit " << slope << " N m/rad, " << icpt << " N m; worst residual " << worst);
  CHECK(worst > 0.01 * cfg.max_torque);
  CHECK(worst < 0.1 * cfg.max_torque);
}

TEST_CASE("EM2 current loop: first-order step response at its bandwidth; voltage limit",
          "[sim][actuator][drivers]") {
  const auto motor = prototype_plant_config().actuator.em2;
  TorqueLoopConfig cfg{1885.0, 1.0};
  TorqueLoop loop(cfg, motor);
  const double dt = 1e-4;
  double tau = 0;
  for (int k = 0; k < 5; ++k) tau = loop.step(1.0, 0.0, dt);  // 0.5 ms
  // Closed form of the exact discretisation: 1 - exp(-bw t).
  CHECK(tau == Approx(1.0 - std::exp(-1885.0 * 5 * dt)).epsilon(1e-12));
  // Voltage limit at speed w: tau <= kt (V - kt w) / R (MotorParams' torque-speed line).
  double lo = 0, hi = 0;
  const double w = 300.0;
  torque_limits(motor, motor.usable_peak_torque(), w, lo, hi);
  CHECK(hi == Approx(motor.torque_constant * (motor.supply_voltage - motor.torque_constant * w) /
                     motor.resistance));
  CHECK(motor.max_speed_at(hi) == Approx(w));
  TorqueLoop fast(cfg, motor);
  for (int k = 0; k < 100; ++k) tau = fast.step(10.0, w, dt);
  CHECK(tau == Approx(hi));
}

TEST_CASE("fault injection: driver faults, power loss (both brake types), sensors, NaN commands",
          "[sim][actuator][faults]") {
  auto hanging = [](bool normally_closed) {
    SimConfig c = prototype_sim_config(1);
    c.plant.brake.normally_closed = normally_closed;
    c.plant.brake.initial_angle = 0.0;
    return c;
  };
  SECTION("EM2 driver fault: reported, and that driver's torque drops to 0") {
    SimulatedActuator<double> sim(hanging(false));
    Command<double> cmd;
    cmd.em2_torque = 1.0;
    sim.write(cmd);
    sim.advance(0.01);
    CHECK(sim.plant().tau2() > 0.5);
    sim.inject_faults(dualmotor::kFaultEm2Driver);
    sim.advance(0.004);
    CHECK(sim.plant().tau2() == 0.0);
    CHECK((sim.faults() & dualmotor::kFaultEm2Driver) != 0u);
    sim.clear_faults(dualmotor::kFaultEm2Driver);
    CHECK(sim.faults() == 0u);
  }
  SECTION("power loss: a normally-open brake lets the patient fall, a normally-closed holds") {
    for (const bool nc : {false, true}) {
      SimulatedActuator<double> sim(hanging(nc));
      Command<double> cmd;
      cmd.brake_angle = 2.4;  // closed
      sim.write(cmd);
      sim.advance(0.5);
      REQUIRE(sim.plant().stuck());
      sim.set_power(false);
      CHECK((sim.faults() & dualmotor::kFaultPowerLoss) != 0u);
      sim.advance(0.5);
      INFO((nc ? "normally closed" : "normally open")
           << ": patient speed " << sim.plant().patient().yd());
      if (nc) {
        // The spring-applied brake holds EM2's line (w2 = 0) ...
        CHECK(sim.plant().stuck());
        CHECK(sim.plant().w2() == 0.0);
        CHECK(sim.plant().tau1() == 0.0);
        // ... but with EM1's driver off the HF line is backdrivable (EM1 friction ~ 4 mN m +
        // 10 % of the load torque < F r / R1): the patient is lowered slowly, not dropped.
        // A product needs a holding brake (or a non-backdrivable stage) on EM1 too.
        CHECK(sim.plant().patient().yd() < 0.0);
        CHECK(sim.plant().patient().yd() > -0.5);
      } else {
        CHECK(sim.plant().brake_capacity() == 0.0);
        CHECK(sim.plant().patient().y() < 0.6);  // fell from 1.0 m onto the floor contact
      }
    }
  }
  SECTION("frozen sensor: stamps stop; NaN sensor: NaN readings") {
    SimulatedActuator<double> sim(hanging(false));
    Measurements<double> m;
    sim.advance(0.1);
    sim.freeze_sensor(SensorId::kLoadCell, true);
    sim.read(m);
    const dualmotor::Tick stamp = m.force_stamp;
    sim.advance(0.2);
    sim.read(m);
    CHECK(m.force_stamp == stamp);
    CHECK(m.time - m.force_stamp > 190000);
    sim.nan_sensor(SensorId::kEncoder2, true);
    sim.read(m);
    CHECK(std::isnan(m.w2));
    CHECK(std::isnan(m.theta2));
    CHECK(std::isfinite(m.w1));
  }
  SECTION("non-finite commands are counted and replaced by 0; the physics stays finite") {
    SimConfig c = hanging(false);
    c.plant.brake.initial_angle = 2.4;  // held: EM2 stays below its no-load speed
    SimulatedActuator<double> sim(c);
    Command<double> cmd;
    cmd.em2_torque = std::numeric_limits<double>::quiet_NaN();
    cmd.em1_mode = Em1Mode::kTorque;
    cmd.em1_torque = std::numeric_limits<double>::infinity();
    cmd.brake_angle = 2.4;
    sim.write(cmd);
    sim.advance(0.1);
    CHECK(sim.plant().nonfinite_commands() == 2);
    CHECK(std::isfinite(sim.plant().x0()));
    INFO("tau2 " << sim.plant().tau2() << " w2 " << sim.plant().w2());
    CHECK(sim.plant().tau2() == 0.0);
  }
}

TEST_CASE("recorder: reserved capacity, dropped rows counted, CSV round trip",
          "[sim][actuator][recorder]") {
  SimulatedActuator<double> sim(prototype_sim_config(2));
  Recorder<double> rec(10, 1);
  rec.set_extra_name(0, "controller_signal");
  double x0_at_9 = 0.0;
  for (int k = 0; k < 12; ++k) {
    sim.advance(0.004);
    const double x = 0.5 * k;
    rec.record(sim, 3, &x, 1);
    if (k == 9) x0_at_9 = sim.plant().x0();
  }
  CHECK(rec.rows() == 10);
  CHECK(rec.dropped() == 2);
  CHECK(rec.value(9, kColTime) == Approx(0.04));
  CHECK(rec.value(9, kColMode) == 3.0);
  CHECK(rec.value(9, kColFixedCount) == 4.5);
  CHECK(rec.value(9, kColX0) == x0_at_9);
  const std::string path = "test_sim_actuator_recorder.csv";
  REQUIRE(write_csv(rec, path));
  std::ifstream in(path);
  std::string header, line;
  std::getline(in, header);
  int lines = 0;
  while (std::getline(in, line)) ++lines;
  CHECK(lines == 10);
  CHECK(header.rfind("time,mode,x0,v0,", 0) == 0);
  CHECK(header.find("controller_signal") != std::string::npos);
  std::remove(path.c_str());
}
