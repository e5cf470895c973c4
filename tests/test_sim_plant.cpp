// SPDX-License-Identifier: MIT
// The simulated plant against physical invariants and closed forms: energy conservation and its
// convergence order, dissipation, the brake never adding energy, stick/slip with the HS model's
// acceleration, the HF lift speed, the 3.2 kgf backdriving calibration, step-size convergence,
// determinism.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <vector>

#include <dualmotor/sim/sim.hpp>

#include "support/alloc_counter.hpp"
#include "support/random.hpp"

using dualmotor::Command;
using dualmotor::kGravity;
using namespace dualmotor::sim;

namespace {

constexpr double kG = kGravity<double>;

// Frictionless, undamped, no contact, drivers unpowered: a conservative system.
PlantConfig conservative_config(double dt, bool brake_closed) {
  PlantConfig c = prototype_plant_config();
  c.friction1.enabled = false;
  c.friction2.enabled = false;
  c.actuator.b0 = 0.0;
  c.actuator.em1.damping = 0.0;
  c.actuator.em2.damping = 0.0;
  c.strap.damping = 0.0;
  c.patient.contact_enabled = false;
  c.patient.initial_mode = PatientMode::kFree;
  c.patient.mass = 70.0;
  c.initial_tension = 1.3 * 70.0 * kG;  // stretched beyond equilibrium: the strap oscillates
  c.brake.initial_angle = brake_closed ? c.brake.full_angle : 0.0;
  c.dt = dt;
  return c;
}

PlantCommand brake_only(double angle) {
  PlantCommand cmd;
  cmd.em1_velocity_mode = false;
  cmd.brake_angle = angle;
  return cmd;
}

// Kinetic energy of actuator and patient, from the mass matrix and the patient's state.
double kinetic(const Plant& p) {
  const Plant::Vec2 w(p.w1(), p.w2());
  const double m = p.config().patient.mass;
  return 0.5 * w.dot(p.mass_matrix() * w) + 0.5 * m * p.patient().yd() * p.patient().yd();
}

// Largest |E(t) - E(0)| over `duration` of a conservative run; `swing` gets the largest change
// of kinetic energy (the energy exchanged with the potentials).
double energy_drift(double dt, bool brake_closed, double duration, bool* all_stuck = nullptr,
                    double* swing = nullptr) {
  const PlantConfig c = conservative_config(dt, brake_closed);
  Plant p(c);
  p.set_power(PlantPower{false, false, true});
  p.set_command(brake_only(c.brake.initial_angle));
  p.set_motor_state(0.0, 0.0, 40.0, brake_closed ? 0.0 : -60.0);
  const double e0 = p.energy();
  const double k0 = kinetic(p);
  double worst = 0.0, kswing = 0.0;
  bool stuck = true;
  const long n = std::lround(duration / dt);
  dualmotor::test::AllocationGuard guard;
  for (long k = 0; k < n; ++k) {
    p.step();
    worst = std::max(worst, std::abs(p.energy() - e0));
    kswing = std::max(kswing, std::abs(kinetic(p) - k0));
    stuck = stuck && p.stuck() && p.w2() == 0.0;
  }
  CHECK(guard.count() == 0);
  if (all_stuck != nullptr) *all_stuck = stuck;
  if (swing != nullptr) *swing = kswing;
  return worst;
}

}  // namespace

TEST_CASE("conservative plant: energy is conserved to first order in dt (semi-implicit Euler)",
          "[sim][plant][energy]") {
  for (const bool closed : {false, true}) {
    bool stuck = false;
    double swing = 0.0;
    const double e1 = energy_drift(1e-4, closed, 0.5, &stuck, &swing);
    const double e2 = energy_drift(5e-5, closed, 0.5);
    const double e3 = energy_drift(2.5e-5, closed, 0.5);
    INFO("brake " << (closed ? "closed (stuck, HF)" : "open (slipping at 0 torque)") << ": max|dE| "
                  << e1 << " J, " << e2 << " J, " << e3 << " J for dt = 1e-4, 5e-5, 2.5e-5");
    // First-order method: halving dt halves the energy error (ratio 2, +-15 %).
    CHECK(e1 / e2 == Approx(2.0).epsilon(0.15));
    CHECK(e2 / e3 == Approx(2.0).epsilon(0.15));
    // And the error is small against the energy exchanged between kinetic and potential forms.
    INFO("kinetic energy swing " << swing << " J");
    CHECK(e1 < 1e-3 * swing);
    if (closed) CHECK(stuck);  // the brake held w2 == 0 exactly throughout
  }
}

TEST_CASE("dissipative plant without input: energy never increases beyond O(dt) round-off",
          "[sim][plant][energy]") {
  // Full friction, strap damping, floor contact; drivers unpowered (no input work), brake open.
  // The patient falls, backdrives the EM2 line, lands on the contact and comes to rest.
  auto run = [](double dt, double& max_rise, double& e_start, double& e_end) {
    PlantConfig c = prototype_plant_config();
    c.patient.initial_mode = PatientMode::kFree;
    c.patient.initial_height = 0.8;
    c.patient.contact_height = 0.5;
    c.brake.initial_angle = 0.0;
    c.dt = dt;
    REQUIRE(c.friction2.lugre.passivity_condition());
    REQUIRE(c.friction1.lugre.passivity_condition());
    Plant p(c);
    p.set_power(PlantPower{false, false, true});
    p.set_command(brake_only(0.0));
    e_start = p.energy();
    double prev = e_start;
    max_rise = 0.0;
    const long n = std::lround(3.0 / dt);
    for (long k = 0; k < n; ++k) {
      p.step();
      const double e = p.energy();
      max_rise = std::max(max_rise, e - prev);
      prev = e;
    }
    CHECK(p.input_work() == 0.0);
    e_end = prev;
  };
  double r1 = 0, r2 = 0, s1 = 0, s2 = 0, f1 = 0, f2 = 0;
  run(1e-4, r1, s1, f1);
  run(5e-5, r2, s2, f2);
  INFO("largest one-step energy rise " << r1 << " J (dt 1e-4), " << r2 << " J (dt 5e-5); energy "
                                       << s1 << " J -> " << f1 << " J");
  // Lost: the 0.3 m drop of 70 kg ends (nearly) at rest on the contact.
  CHECK(f1 < s1 - 0.9 * 70.0 * kG * 0.3);
  // Any one-step rise is a discretisation effect: it shrinks with dt (at least first order).
  CHECK(r2 <= 0.6 * r1 + 1e-12);
  CHECK(r1 < 1e-3 * (s1 - f1));
}

namespace {

// Servo angle giving kinetic brake torque `tau` (bisection on the monotone true map).
double angle_for_torque(const BrakeServoConfig& b, double tau) {
  double lo = b.contact_angle, hi = b.full_angle;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (b.torque_at(mid) < tau ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// A patient hanging free on the strap at equilibrium, EM1 holding zero speed, EM2 unpowered,
// the brake at `angle` from the start (no servo motion).
PlantConfig hanging_config(double mass, double angle, bool friction) {
  PlantConfig c = prototype_plant_config();
  c.friction1.enabled = friction;
  c.friction2.enabled = friction;
  c.patient.initial_mode = PatientMode::kFree;
  c.patient.mass = mass;
  c.patient.initial_height = 1.0;
  c.patient.contact_enabled = false;
  c.initial_tension = -1.0;  // m g
  c.brake.initial_angle = angle;
  return c;
}

PlantCommand hold_em1(double angle) {
  PlantCommand cmd;
  cmd.em1_velocity_mode = true;
  cmd.em1_velocity = 0.0;
  cmd.brake_angle = angle;
  return cmd;
}

}  // namespace

namespace {

// A 90 kg patient falls with the brake open; random brake angles and EM2 torques follow at
// 250 Hz while EM1 runs random speeds: every step the brake torque opposes the new w2 and the
// kinetic energy change caused by the brake impulse is <= 0.
void check_brake_never_adds_energy(int periods, unsigned seed) {
  dualmotor::test::Rng rng(seed);
  PlantConfig c = hanging_config(90.0, 0.0, true);
  c.patient.contact_enabled = true;
  c.patient.contact_height = 0.2;
  Plant p(c);
  long stuck_steps = 0, slip_steps = 0, violations = 0;
  double worst_work = -1e300, worst_energy = -1e300;
  dualmotor::test::AllocationGuard guard;
  for (int period = 0; period < periods; ++period) {
    if (period > 0 && period % 1500 == 0) p.reset();  // a new fall every 6 s
    PlantCommand cmd;
    cmd.em1_velocity_mode = true;
    cmd.em1_velocity = rng.uniform(-400, 400);
    cmd.em2_torque = rng.uniform(-1.5, 1.5);
    cmd.brake_angle = rng.uniform(0.0, 2.6);
    p.set_command(cmd);
    for (int k = 0; k < 40; ++k) {
      p.step();
      const double power = p.brake_torque_signed() * p.w2();
      worst_work = std::max(worst_work, p.last_brake_work());
      worst_energy = std::max(worst_energy, p.last_brake_energy_change());
      if (power > 0.0 || p.last_brake_work() > 0.0 || p.last_brake_energy_change() > 1e-12) {
        ++violations;
      }
      (p.stuck() ? stuck_steps : slip_steps)++;
    }
  }
  CHECK(guard.count() == 0);
  INFO("seed " << seed << ": stuck steps " << stuck_steps << ", slipping steps " << slip_steps
               << ", worst work " << worst_work << " J, worst energy change " << worst_energy
               << " J");
  CHECK(violations == 0);
  CHECK(stuck_steps > periods);  // both regimes were exercised
  CHECK(slip_steps > periods);
}

}  // namespace

TEST_CASE("the brake never adds energy, stuck or slipping", "[sim][plant][brake]") {
  check_brake_never_adds_energy(1500, 11);
}

TEST_CASE("the brake never adds energy: long randomised run", "[sim][plant][brake][.stress]") {
  const int periods = dualmotor::test::random_cases(1500);
  for (unsigned seed = 1; seed <= 4; ++seed) check_brake_never_adds_energy(periods, seed);
}

TEST_CASE("stick: a load below the static capacity stays stuck, w2 exactly 0, no chattering",
          "[sim][plant][brake]") {
  const double mass = 70.0;
  const PlantConfig base = prototype_plant_config();
  const double beta = base.actuator.r / base.actuator.R2;
  const double required = beta * mass * kG;  // holding torque on EM2's shaft
  // Static capacity 5 % above the requirement, so the kinetic one (/1.15) is below it.
  const double angle = angle_for_torque(base.brake, 1.05 * required / base.brake.static_ratio);
  const PlantConfig c = hanging_config(mass, angle, true);
  Plant p(c);
  p.set_command(hold_em1(angle));
  REQUIRE(p.servo().config().torque_at(angle) < required);
  long nonzero = 0;
  const long n = std::lround(10.0 / c.dt);  // a 10 s hold
  dualmotor::test::AllocationGuard guard;
  for (long k = 0; k < n; ++k) {
    p.step();
    if (p.w2() != 0.0 || !p.stuck()) ++nonzero;
  }
  CHECK(guard.count() == 0);
  INFO("required " << required << " N m, static capacity " << p.servo().static_capacity(true)
                   << " N m, reaction " << p.brake_torque() << " N m");
  CHECK(nonzero == 0);
  CHECK(p.mode_switches() == 0);
  CHECK(p.theta2() == 0.0);
  // The reaction is the holding torque of the static balance F r / R2 (F = m g).
  CHECK(p.brake_torque() == Approx(required).epsilon(0.005));
}

TEST_CASE(
    "slip: above the static capacity the brake slips at the kinetic torque and the output "
    "accelerates as the HS model predicts",
    "[sim][plant][brake]") {
  for (const double mass : {70.0, 120.0}) {
    const PlantConfig base = prototype_plant_config();
    const double beta = base.actuator.r / base.actuator.R2;
    const double required = beta * mass * kG;
    const double tau_k = 0.8 * required;  // static capacity 0.92 required: cannot hold
    const double angle = angle_for_torque(base.brake, tau_k);
    PlantConfig c = hanging_config(mass, angle, false);
    c.actuator.b0 = 0.0;
    Plant p(c);
    p.set_power(PlantPower{true, false, true});
    p.set_command(hold_em1(angle));
    // HS model (paper eq. HS with EM1 still): (m + m_out + I2 R2^2/r^2) a = (R2/r) tau_B - m g.
    const double m_hs = mass + c.actuator.output_mass + c.actuator.em2.inertia / (beta * beta);
    const double a_hs = (tau_k / beta - mass * kG) / m_hs;
    double v_a = 0.0, v_b = 0.0;
    long stuck_late = 0;
    for (long k = 1; k <= 8000; ++k) {
      p.step();
      // The strap's first swings may stop the drum side briefly (a physical stick-slip of the
      // light drum against the spring); after 0.3 s the strap has settled and it must slide.
      if (p.stuck() && k > 3000) ++stuck_late;
      if (k == 3000) v_a = p.patient().yd();
      if (k == 8000) v_b = p.patient().yd();
      if (!p.stuck()) {
        REQUIRE(p.brake_torque() == Approx(c.brake.torque_at(angle)).epsilon(1e-12));
      }
    }
    const double a_meas = (v_b - v_a) / (5000 * c.dt);
    INFO("mass " << mass << " kg: HS model a = " << a_hs << " m/s^2, simulated " << a_meas
                 << "; stick/slip switches " << p.mode_switches());
    CHECK(stuck_late == 0);
    CHECK(p.w2() < 0.0);  // lowering
    CHECK(a_meas == Approx(a_hs).epsilon(0.01));
  }
}

TEST_CASE("HF lift with the brake stuck: steady speed = EM1 set-point * r / R1",
          "[sim][plant][hf]") {
  // 272 kg at 0.04 m/s is the paper's transfer requirement (w1 = 0.04 R1 / r = 600 rad/s).
  for (const double mass : {70.0, 150.0, 272.0}) {
    for (const double w_set : {600.0, -200.0}) {
      const PlantConfig base = prototype_plant_config();
      const PlantConfig c = hanging_config(mass, base.brake.full_angle, true);
      Plant p(c);
      PlantCommand cmd = hold_em1(base.brake.full_angle);
      cmd.em1_velocity = w_set;
      p.set_command(cmd);
      double v_sum = 0.0, y0 = 0.0;
      long nonzero = 0;
      const long n = 40000, tail = 10000;  // 4 s, the last 1 s averaged
      for (long k = 1; k <= n; ++k) {
        p.step();
        if (p.w2() != 0.0) ++nonzero;
        if (k == n - tail) y0 = p.patient().y();
        if (k > n - tail) v_sum += p.v0();
      }
      const double expected = w_set * c.actuator.r / c.actuator.R1;
      INFO("mass " << mass << " kg, w_set " << w_set << " rad/s: expected " << expected
                   << " m/s, mean v0 " << v_sum / tail);
      CHECK(nonzero == 0);
      CHECK(v_sum / tail == Approx(expected).epsilon(1e-3));
      // The patient follows at the same mean speed (strap oscillation averages out).
      CHECK((p.patient().y() - y0) / (tail * c.dt) == Approx(expected).epsilon(0.02));
    }
  }
}

TEST_CASE("calibration: backdriving the EM2 line needs 3.2 kgf at the strap (paper)",
          "[sim][plant][friction]") {
  // Brake open, EM2 unpowered, EM1 holding; the harness is pulled down at 2 mm/s from a slack
  // strap, so the tension ramps (k v = 80 N/s) until the line breaks away.
  PlantConfig c = prototype_plant_config();
  c.patient.initial_mode = PatientMode::kImposed;
  c.trajectory.clear();
  c.trajectory.add(0.0, 1.0, -0.002);
  c.trajectory.add(100.0, 0.8, -0.002);
  c.initial_tension = 0.0;
  c.brake.initial_angle = 0.0;
  Plant p(c);
  p.set_power(PlantPower{true, false, true});
  p.set_command(hold_em1(0.0));
  double peak = 0.0;
  for (long k = 0; k < 20000; ++k) {
    p.step();
    peak = std::max(peak, p.tension());
  }
  INFO("breakaway tension " << peak << " N = " << peak / kG << " kgf (paper: 3.2 kgf)");
  CHECK(peak / kG == Approx(3.2).epsilon(0.05));
  CHECK(p.x0() < 1.0 - 1e-3);  // and the strap did pay out
}

namespace {

struct ShortRun {
  double x0 = 0.0;
  double peak = 0.0;
  double y = 0.0;
};

// A 2 s fall-arrest: assisted standing at 1.2 m with 200 N of EM2 unloading, the legs give
// way at 0.3 s, at 0.5 s the brake is commanded closed (servo delay and rate limit) and EM1
// drives down; full friction, stick/slip, strap dynamics.
ShortRun short_fall_run(double dt) {
  PlantConfig c = prototype_plant_config();
  c.patient.initial_mode = PatientMode::kImposed;
  c.patient.fall_time = 0.3;
  c.trajectory.clear();
  c.trajectory.add(0.0, 1.2, 0.0);
  c.initial_tension = 200.0;
  c.brake.initial_angle = 0.0;
  c.dt = dt;
  Plant p(c);
  PlantCommand cmd = hold_em1(0.0);
  cmd.em2_torque = 200.0 * c.actuator.r / c.actuator.R2;
  p.set_command(cmd);
  ShortRun out;
  const long n = std::lround(2.0 / dt);
  for (long k = 0; k < n; ++k) {
    if (k == std::lround(0.5 / dt)) {
      cmd.brake_angle = c.brake.full_angle;
      cmd.em1_velocity = -600.0;
      cmd.em2_torque = 0.0;
      p.set_command(cmd);
    }
    p.step();
    out.peak = std::max(out.peak, p.tension());
  }
  out.x0 = p.x0();
  out.y = p.patient().y();
  return out;
}

}  // namespace

TEST_CASE("halving the physics step changes a short scenario by less than the stated tolerance",
          "[sim][plant][convergence]") {
  const ShortRun a = short_fall_run(1e-4);
  const ShortRun b = short_fall_run(5e-5);
  const ShortRun c = short_fall_run(2.5e-5);
  INFO("final x0 " << a.x0 << ", " << b.x0 << ", " << c.x0 << " m; peak force " << a.peak << ", "
                   << b.peak << ", " << c.peak << " N");
  CHECK(a.peak > 800.0);  // a real arrest happened (70 kg decelerated)
  // Stated tolerance (docs/simulator.md): 0.5 mm on the strap position, 1 % on the peak force.
  CHECK(std::abs(a.x0 - b.x0) < 0.5e-3);
  CHECK(std::abs(a.peak - b.peak) < 0.01 * b.peak);
  // And the differences shrink (convergence, not coincidence).
  CHECK(std::abs(b.x0 - c.x0) < std::abs(a.x0 - b.x0) + 1e-9);
}

TEST_CASE("same seed -> bit-identical run; another seed -> other noise, same physics",
          "[sim][plant][determinism]") {
  auto run = [](std::uint64_t seed, std::vector<double>& force, std::vector<double>& truth) {
    SimulatedActuator<double> sim(prototype_sim_config(seed));
    Command<double> cmd;
    cmd.brake_angle = 2.4;
    dualmotor::Measurements<double> m;
    for (int k = 0; k < 500; ++k) {
      cmd.em1_velocity = 200.0 * std::sin(0.01 * k);
      sim.write(cmd);
      sim.advance(0.004);
      sim.read(m);
      force.push_back(m.force);
      truth.push_back(sim.plant().x0());
      truth.push_back(sim.plant().strap_tension());
    }
  };
  std::vector<double> f1, f2, f3, t1, t2, t3;
  f1.reserve(500);
  run(42, f1, t1);
  run(42, f2, t2);
  run(43, f3, t3);
  REQUIRE(f1.size() == f2.size());
  CHECK(std::memcmp(f1.data(), f2.data(), f1.size() * sizeof(double)) == 0);
  CHECK(std::memcmp(t1.data(), t2.data(), t1.size() * sizeof(double)) == 0);
  CHECK(std::memcmp(t1.data(), t3.data(), t1.size() * sizeof(double)) == 0);  // open loop
  long differ = 0;
  for (std::size_t i = 0; i < f1.size(); ++i) differ += (f1[i] != f3[i]) ? 1 : 0;
  CHECK(differ > 400);
}
