// SPDX-License-Identifier: MIT
// EM1's spring-applied holding brake in the plant (PlantConfig::em1_brake) against closed forms
// and invariants: the slip deceleration `M11 dw1/dt = -kinetic torque` with EM2 held, the
// energy it dissipates (1/2 M11 w1^2), holding exactly up to its torque and slipping beyond,
// never injecting energy (random states, fixed seed), and no effect while EM1's driver is on.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "dualmotor/sim/plant.hpp"
#include "dualmotor/sim/sim_params.hpp"

using namespace dualmotor;
using namespace dualmotor::sim;

namespace {

constexpr double kG = kGravity<double>;

PlantConfig lossless() {
  PlantConfig c = prototype_plant_config();
  c.friction1.enabled = false;
  c.friction2.enabled = false;
  c.actuator.b0 = 0.0;
  c.actuator.em1.damping = 0.0;
  c.actuator.em2.damping = 0.0;
  c.em1_brake.enabled = true;
  c.em1_brake.holding_torque = 0.4;
  c.em1_brake.kinetic_ratio = 0.8;
  c.em1_brake.engage_time = 0.05;
  return c;
}

PlantCommand closed_brake(const PlantConfig& c) {
  PlantCommand cmd;
  cmd.em1_velocity_mode = false;
  cmd.brake_angle = c.brake.full_angle;
  return cmd;
}

}  // namespace

TEST_CASE("EM1 holding brake: closed-form slip deceleration and the energy it dissipates",
          "[sim][plant][brake]") {
  // Strap slack (the harness is held at 1 m, the drum pays out), EM2 held by the closed servo
  // brake, both drivers off: only the holding brake acts on w1. With w2 = 0 the line's inertia
  // at EM1 is M11, so w1 stays at w0 for engage_time, then rises linearly at kinetic / M11 to 0
  // at t* = te + |w0| M11 / kinetic, and holds there; the brake's work is -1/2 M11 w0^2.
  PlantConfig c = lossless();
  c.patient.initial_mode = PatientMode::kImposed;
  c.trajectory.clear();
  c.trajectory.add(0.0, 1.0);
  c.trajectory.add(100.0, 1.0);
  c.initial_tension = 0.0;
  Plant p(c);
  p.set_power(PlantPower{false, false, true});
  p.set_command(closed_brake(c));
  const double w0 = -400.0;
  p.set_motor_state(0.0, 0.0, w0, 0.0);
  const double m11 = p.mass_matrix()(0, 0);
  const double kin = c.em1_brake.kinetic_ratio * c.em1_brake.holding_torque;
  const double te = c.em1_brake.engage_time;
  const double tstop = te + std::abs(w0) * m11 / kin;
  INFO("M11 " << m11 << " kg m^2, stop predicted at " << tstop << " s");
  REQUIRE(tstop < 1.0);
  double worst = 0.0;
  bool stuck_after = true, em2_held = true;
  while (p.time() < 1.5) {
    p.step();
    const double t = p.time();
    em2_held = em2_held && p.stuck();
    if (t < te - 0.5 * c.dt) {
      worst = std::max(worst, std::abs(p.w1() - w0));
      CHECK(p.em1_brake_torque() == 0.0);
    } else if (t < tstop - 2 * c.dt) {
      const double expected = w0 + kin / m11 * (t - te + c.dt);  // engaged from the step at te
      worst = std::max(worst, std::abs(p.w1() - expected));
      CHECK(p.em1_brake_torque() == Approx(kin).epsilon(1e-12));
    } else if (t > tstop + 2 * c.dt) {
      stuck_after = stuck_after && p.em1_brake_stuck() && p.w1() == 0.0;
    }
  }
  CHECK(worst < 1e-6 * std::abs(w0));
  CHECK(stuck_after);
  CHECK(em2_held);
  // Dissipated, never injected: the work is the initial kinetic energy of the EM1 line within
  // the discretisation (one step of slip, relative dt / (t* - te)).
  const double ke0 = 0.5 * m11 * w0 * w0;
  CHECK(p.em1_brake_work() < 0.0);
  CHECK(-p.em1_brake_work() == Approx(ke0).epsilon(2 * c.dt / (tstop - te)));
}

TEST_CASE("EM1 holding brake: holds exactly up to its torque, slips beyond it",
          "[sim][plant][brake]") {
  // 272 kg hanging at rest (strap at the weight), EM2 held: the torque EM1's shaft must resist
  // is r/R1 m g. A brake 2 % stronger holds (w1 == 0 every step, x0 constant); one 2 % weaker
  // slips (kinetic = static here, so the threshold is the torque itself).
  for (const double f : {1.02, 0.98}) {
    PlantConfig c = lossless();
    c.patient.mass = 272.0;
    c.patient.contact_enabled = false;
    c.initial_tension = -1.0;
    c.em1_brake.engage_time = 0.0;
    c.em1_brake.kinetic_ratio = 1.0;
    const double need = c.actuator.r / c.actuator.R1 * c.patient.mass * kG;
    c.em1_brake.holding_torque = f * need;
    Plant p(c);
    p.set_power(PlantPower{false, false, true});
    p.set_command(closed_brake(c));
    const double x_start = p.x0();
    bool held = true;
    for (int k = 0; k < 5000; ++k) {
      p.step();
      held = held && p.em1_brake_stuck() && p.w1() == 0.0;
    }
    INFO("holding torque " << f << " x " << need << " N m; x0 moved " << x_start - p.x0() << " m");
    if (f > 1.0) {
      CHECK(held);
      CHECK(p.x0() == x_start);
      CHECK(p.em1_brake_torque() == Approx(need).epsilon(0.01));  // the reaction, r/R1 T
    } else {
      CHECK_FALSE(held);
      CHECK(p.w1() < 0.0);  // paying out
      CHECK(x_start - p.x0() > 1e-3);
      CHECK(std::abs(p.em1_brake_torque()) == Approx(f * need).epsilon(1e-12));
    }
  }
}

TEST_CASE("EM1 holding brake: never injects energy (random states, both brakes)",
          "[sim][plant][brake][energy]") {
  // Random speeds, loads, capacities and servo angles (fixed seed): every step, the impulses'
  // kinetic energy change is <= 0 and the EM1 brake torque opposes w1 (l1 w1 <= 0); a lossless
  // plant's total energy never rises above its start by more than the integrator's drift.
  std::mt19937_64 rng(1313);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int cases = 0;
  for (int n = 0; n < 200; ++n) {
    PlantConfig c = lossless();
    c.patient.mass = 40.0 + 240.0 * u(rng);
    c.patient.contact_enabled = false;
    c.initial_tension = c.patient.mass * kG * (0.5 + u(rng));
    c.em1_brake.holding_torque = 0.05 + 0.5 * u(rng);
    c.em1_brake.kinetic_ratio = 0.5 + 0.5 * u(rng);
    c.em1_brake.engage_time = 0.0;
    c.brake.initial_angle = c.brake.contact_angle + u(rng) * (c.brake.full_angle - 0.6);
    Plant p(c);
    p.set_power(PlantPower{false, false, true});
    PlantCommand cmd = closed_brake(c);
    cmd.brake_angle = c.brake.initial_angle;
    p.set_command(cmd);
    p.set_motor_state(0.0, 0.0, 600.0 * (2 * u(rng) - 1), 40.0 * (2 * u(rng) - 1));
    const double e0 = p.energy();
    double rise = 0.0, worst_impulse = -1e300, worst_power = -1e300;
    for (int k = 0; k < 3000; ++k) {
      p.step();
      worst_impulse = std::max(worst_impulse, p.last_brake_energy_change());
      worst_power = std::max(worst_power, p.em1_brake_torque() * p.w1());
      rise = std::max(rise, p.energy() - e0);
    }
    CHECK(worst_impulse <= 1e-12);
    CHECK(worst_power <= 0.0);
    CHECK(rise <= 2e-3 * e0);  // semi-implicit Euler's bounded drift at dt = 1e-4
    ++cases;
  }
  CHECK(cases == 200);
}

TEST_CASE("EM1 holding brake: released while EM1's driver is on (the plant is unchanged)",
          "[sim][plant][brake]") {
  // The same random command sequence with the brake fitted and not fitted, EM1's driver on:
  // bit-identical states. Then the driver off: the fitted brake engages after engage_time.
  PlantConfig off = prototype_plant_config();
  PlantConfig on = off;
  on.em1_brake.enabled = true;
  Plant a(off), b(on);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 20000; ++k) {
    if (k % 40 == 0) {
      PlantCommand cmd;
      cmd.em1_velocity_mode = true;
      cmd.em1_velocity = 300.0 * u(rng);
      cmd.em2_torque = 0.5 * u(rng);
      cmd.brake_angle = 1.2 + u(rng);
      a.set_command(cmd);
      b.set_command(cmd);
    }
    a.step();
    b.step();
  }
  CHECK(a.w1() == b.w1());
  CHECK(a.theta1() == b.theta1());
  CHECK(a.theta2() == b.theta2());
  CHECK(a.x0() == b.x0());
  CHECK(b.em1_brake_torque() == 0.0);
  b.set_power(PlantPower{false, true, true});
  const double t_off = b.time();
  double engaged = -1.0;
  for (int k = 0; k < 2000 && engaged < 0; ++k) {
    b.step();
    if (b.em1_brake_torque() != 0.0) engaged = b.time() - t_off;
  }
  CHECK(engaged == Approx(on.em1_brake.engage_time).margin(1.5 * on.dt));
}
