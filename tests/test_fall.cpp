// SPDX-License-Identifier: MIT
// Fall prevention: the brake law against the paper's Table "fall", the fall detector under
// noise and in a real fall, EM2's speed loop against its closed form, and the whole arrest
// sequence on a stick/slip test plant (tests/support/lift_plant.hpp).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <dualmotor/control/fall.hpp>

#include "support/alloc_counter.hpp"
#include "support/lift_plant.hpp"
#include "support/random.hpp"

using dualmotor::BrakeCalibration;
using dualmotor::BrakeLaw;
using dualmotor::BrakeLawConfig;
using dualmotor::FallArrest;
using dualmotor::FallArrestConfig;
using dualmotor::FallArrestInput;
using dualmotor::FallDetector;
using dualmotor::FallDetectorConfig;
using dualmotor::FallPhase;
using dualmotor::test::AllocationGuard;
using dualmotor::test::Rng;

namespace {
struct PaperRow {
  double mass, a, force, distance;  // Table "fall", theoretical columns
};
// Paper Table "fall", theoretical a, x, F for the 1 and 2 m/s^2 tests.
constexpr PaperRow kPaper[] = {
    {68, 2, 803.1, 0.20}, {68, 1, 735.1, 0.41}, {90, 2, 1062, 0.20},
    {90, 1, 972.2, 0.41}, {113, 2, 1334, 0.20}, {113, 1, 1221, 0.41},
};
}  // namespace

TEST_CASE("the paper's theoretical forces used g = 9.81", "[fall][paper]") {
  // 68 kg rows, printed with one decimal: g = 9.81 reproduces both, standard gravity does not.
  CHECK(std::abs(dualmotor::fall_arrest_force(68.0, 9.81, 2.0) - 803.1) < 0.05);
  CHECK(std::abs(dualmotor::fall_arrest_force(68.0, 9.81, 1.0) - 735.1) < 0.05);
  CHECK(std::abs(dualmotor::fall_arrest_force(68.0, 9.80665, 1.0) - 735.1) > 0.2);
  CHECK(std::abs(dualmotor::fall_arrest_force(68.0, 9.80665, 2.0) - 803.1) > 0.2);
}

TEMPLATE_TEST_CASE("brake law reproduces the paper's Table fall (theory)", "[fall][paper]", float,
                   double) {
  using S = TestType;
  auto p = dualmotor::prototype_params<S>();
  p.g = S(9.81);
  p.brake.max_torque = S(100);  // no saturation here: the law itself
  for (const PaperRow& row : kPaper) {
    BrakeLawConfig<S> c;
    c.a_d = S(row.a);
    const BrakeLaw<S> law(c, p);
    const auto o = law.torque(S(row.mass));
    const double F = double(o.force_desired);
    CAPTURE(row.mass, row.a, row.force, F);
    // The paper prints >= 1000 N truncated to whole newtons (1062.9 -> 1062, 1334.5 -> 1334) and
    // smaller values to 0.1 N. 972.2 is the exception: m (g + a) = 972.9 for 90 kg at 1 m/s^2
    // with any g near 9.81 (972.2 would need g = 9.802): a misprint in the paper, 0.7 N off.
    if (row.force >= 1000) {
      CHECK(std::floor(F + 1e-3) == row.force);
    } else if (row.mass == 90) {
      CHECK(std::abs(F - 972.9) < 0.05);
      CHECK(std::abs(F - row.force) < 0.75);
    } else {
      CHECK(std::abs(F - row.force) < 0.05);
    }
    // tau_B = (r/R2) F exactly, and the torque holds that force at the strap.
    CHECK(double(o.torque) ==
          Approx(0.04 / 18.0 * F).epsilon(std::is_same_v<S, float> ? 1e-6 : 1e-12));
    CHECK(double(o.force) == Approx(F).epsilon(std::is_same_v<S, float> ? 1e-6 : 1e-12));
    CHECK_FALSE(o.saturated);
    // Theoretical stopping distance from 0.90 m/s, printed to 0.01 m.
    const double x = dualmotor::fall_stopping_distance(0.90, row.a);
    CHECK(std::abs(x - row.distance) <= 0.005 + 1e-12);
  }
}

TEMPLATE_TEST_CASE("brake law saturates at brake.max_torque and fails closed", "[fall]", float,
                   double) {
  using S = TestType;
  auto p = dualmotor::prototype_params<S>();
  p.brake.max_torque = S(2.9);  // a weaker brake than the prototype's: 2.9 N m -> 1305 N
  BrakeLawConfig<S> c;
  c.a_d = S(1);
  const BrakeLaw<S> law(c, p);
  // 1305 N / (g + 1) = 120.7 kg: below it proportional, above it saturated.
  const double m_sat = 2.9 * 18 / 0.04 / (9.80665 + 1);
  CHECK_FALSE(law.torque(S(m_sat * 0.99)).saturated);
  const auto o = law.torque(S(m_sat * 1.01));
  CHECK(o.saturated);
  CHECK(double(o.torque) == Approx(2.9));
  CHECK(double(o.force) == Approx(1305.0));
  for (S bad :
       {S(0), S(-5), std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity()}) {
    const auto b = law.torque(bad);
    CHECK(b.invalid);
    CHECK(double(b.torque) == Approx(2.9));
  }
  c.max_force = true;
  const BrakeLaw<S> maxlaw(c, p);
  CHECK(double(maxlaw.torque(S(50)).torque) == Approx(2.9));
}

TEMPLATE_TEST_CASE("fall detector: noise below the threshold never triggers", "[fall][detector]",
                   float, double) {
  using S = TestType;
  // Mean downward speed 0.75 m/s (a fast sit-down) with Gaussian noise sd 0.04 m/s: single
  // samples cross -0.90 m/s (3.75 sd) about 1e-4 of the time; the debounce must reject them.
  FallDetector<S> det{FallDetectorConfig<S>{}};
  Rng rng(11);
  const double dt = 0.004;
  const int n = static_cast<int>(300.0 / dt);  // 300 s
  int crossings = 0;
  AllocationGuard g;
  for (int k = 0; k < n; ++k) {
    const double v = rng.normal(-0.75, 0.04);
    if (v <= -0.90) ++crossings;
    det.step(S(v), S(0), dualmotor::to_ticks(k * dt), S(dt));
  }
  CHECK(g.count() == 0);
  INFO("single-sample threshold crossings: " << crossings);
  CHECK(crossings > 3);  // the noise does reach the threshold: the test is not vacuous
  CHECK_FALSE(det.detected());

  // The same noise without debounce (1 period, no time) does trigger: the debounce is what
  // rejects it.
  FallDetectorConfig<S> raw;
  raw.min_periods = 1;
  raw.debounce_time = S(0);
  FallDetector<S> det_raw(raw);
  Rng rng2(11);
  for (int k = 0; k < n && !det_raw.detected(); ++k) {
    det_raw.step(S(rng2.normal(-0.75, 0.04)), S(0), dualmotor::to_ticks(k * dt), S(dt));
  }
  CHECK(det_raw.detected());
}

TEMPLATE_TEST_CASE("fall detector: a real fall is detected within the debounce bound",
                   "[fall][detector]", float, double) {
  using S = TestType;
  for (const double dt : {0.004, 0.001}) {
    FallDetectorConfig<S> c;
    FallDetector<S> det(c);
    Rng rng(12);
    const double a = 7.0;  // net downward acceleration of a 90 kg patient with 200 N unloading
    double t_cross = -1;   // when the TRUE speed crosses -0.90 m/s
    double t_det = -1;
    AllocationGuard g;
    for (int k = 0; k < 2000; ++k) {
      const double t = k * dt;
      const double v_true = -a * t;
      if (t_cross < 0 && v_true <= -0.90) t_cross = t;
      const double v = v_true + rng.normal(0, 0.02);
      if (det.step(S(v), S(-0.5 * a * t * t), dualmotor::to_ticks(t), S(dt))) {
        t_det = t;
        break;
      }
    }
    CHECK(g.count() == 0);
    REQUIRE(t_det > 0);
    const double bound_periods =
        std::max(double(c.min_periods), std::ceil(double(c.debounce_time) / dt - 1e-9));
    const double delay = t_det - t_cross;
    INFO("dt " << dt << ": detected " << delay * 1e3 << " ms after the true crossing, speed "
               << double(det.detection().speed));
    // Noise of 0.02 m/s is 2.9 ms of fall at 7 m/s^2: allow two noise sd either side.
    CHECK(delay <= bound_periods * dt + 2 * 0.02 / a + 1e-9);
    CHECK(delay >= -2 * 0.02 / a);
    CHECK(double(det.detection().speed) <= -0.90);
    CHECK(double(det.detection().height) == Approx(-0.5 * a * t_det * t_det).margin(1e-5));
    CHECK(dualmotor::to_seconds<double>(det.detection().time) == Approx(t_det));
  }
}

TEMPLATE_TEST_CASE("fall detector: hold band, reset on recovery, NaN, latch and reset",
                   "[fall][detector]", float, double) {
  using S = TestType;
  FallDetectorConfig<S> c;
  c.min_periods = 3;
  c.debounce_time = S(0);
  c.hysteresis = S(0.05);
  FallDetector<S> d(c);
  const S dt = S(0.004);
  d.step(S(-0.95), S(0), S(0), dt);  // counts 1
  d.step(S(-0.88), S(0), S(0), dt);  // in the hold band: holds
  CHECK(d.count() == 1);
  d.step(S(-0.95), S(0), S(0), dt);  // 2
  CHECK_FALSE(d.detected());
  d.step(S(-0.80), S(0), S(0), dt);  // above the release: resets
  CHECK(d.count() == 0);
  d.step(S(-0.95), S(0), S(0), dt);
  d.step(std::numeric_limits<S>::quiet_NaN(), S(0), S(0), dt);  // NaN resets (not a fall)
  CHECK(d.count() == 0);
  for (int k = 0; k < 3; ++k) d.step(S(-1.0), S(0.3), S(1), dt);
  CHECK(d.detected());
  d.step(S(0), S(0), S(2), dt);  // latched
  CHECK(d.detected());
  d.reset();
  CHECK_FALSE(d.detected());
  CHECK(FallDetectorConfig<S>{}.validate().ok());
  FallDetectorConfig<S> bad;
  bad.hysteresis = S(1.0);
  CHECK_FALSE(bad.validate().ok());
}

TEMPLATE_TEST_CASE("fall arrest: EM2 loop tau2 = k (v_ref - v0), v_ref ramps from v_det to 0",
                   "[fall][arrest]", float, double) {
  using S = TestType;
  const auto p = dualmotor::prototype_params<S>();
  const auto cal = BrakeCalibration<S>::for_brake(p.brake);
  for (const bool ff : {false, true}) {
    FallArrestConfig<S> cfg{};
    cfg.k = S(2);
    cfg.law.a_d = S(1);
    cfg.max_braking_time = S(10);
    cfg.em2_feedforward = ff;
    FallArrest<S> fa(cfg, p, cal);
    fa.start(S(-0.95), S(68));
    const double dt = 0.004;
    FallArrestInput<S> in;
    in.v0 = S(-0.6);  // held constant: the closed form is then a line
    in.w2 = S(300);   // spinning: stays in Braking
    in.w1 = S(-700);
    std::vector<dualmotor::FallArrestOutput<S>> out(300);
    {
      AllocationGuard g;
      for (auto& o : out) o = fa.step(in, S(dt));
      CHECK(g.count() == 0);
    }
    const double tb = 0.04 / 18 * 68 * (9.80665 + 1);  // the law's torque, 1.634 N m
    const double target = double(cal.angle_contact) + tb / double(cal.k);
    for (int k = 1; k <= 300; ++k) {
      const auto& o = out[k - 1];
      const double t = k * dt;
      const double v_ref = std::min(0.0, -0.95 + 1.0 * t);  // oracle: the ramp from v_det
      // Feedforward oracle: the servo's estimated angle moves from angle_open at 8.055 rad/s.
      const double ang = std::min(target, double(cal.angle_open) + 8.055 * t);
      const double tb_est =
          ang > double(cal.angle_contact) ? double(cal.k) * (ang - double(cal.angle_contact)) : 0.0;
      const double tau_ff = ff ? std::max(0.0, tb - tb_est) : 0.0;
      const double req = tau_ff + 2.0 * (v_ref - (-0.6));
      const double tau = std::max(-2.18, std::min(2.18, req));
      CAPTURE(ff, k, t);
      REQUIRE(o.phase == FallPhase::kBraking);
      CHECK(double(o.v_ref) == Approx(v_ref).margin(1e-5));
      CHECK(double(o.em2_feedforward) == Approx(tau_ff).margin(2e-4));
      CHECK(double(o.em2_torque) == Approx(tau).margin(2e-4));
      CHECK(o.em2_saturated == (std::abs(req) > 2.18));
      CHECK(double(o.em1_velocity) == Approx(-0.95 * 24 / 0.0302).epsilon(1e-5));
      // Brake: the law's torque through the calibration.
      CHECK(double(o.brake_torque) == Approx(tb).epsilon(1e-5));
      CHECK(double(cal.torque_at(o.brake_angle)) == Approx(tb).epsilon(1e-4));
    }
    // A large error saturates at EM2's peak torque, reported.
    in.v0 = S(-5);
    const auto o = fa.step(in, S(dt));
    CHECK(o.em2_saturated);
    CHECK(double(o.em2_torque) == Approx(2.18));
    // A NaN speed never reaches the command.
    in.v0 = std::numeric_limits<S>::quiet_NaN();
    const auto on = fa.step(in, S(dt));
    CHECK(on.em2_torque == S(0));
    CHECK(on.em2_saturated);
  }
}

TEMPLATE_TEST_CASE("fall arrest phases: EM2 stop debounce, EM1 ramp at R1 a_d / r, rest",
                   "[fall][arrest]", float, double) {
  using S = TestType;
  auto p = dualmotor::prototype_params<S>();
  p.em1.inertia = S(1e-7);  // EM1 accelerates so fast that its limit never binds
  const auto cal = BrakeCalibration<S>::for_brake(p.brake);
  FallArrestConfig<S> cfg{};
  cfg.law.a_d = S(1);
  // the ramp is R1 a_d / r = 15000 rad/s^2
  FallArrest<S> fa(cfg, p, cal);
  fa.start(S(-0.9), S(90));
  const S dt = S(0.001);
  FallArrestInput<S> in;
  in.v0 = S(-0.05);
  in.w1 = S(-750);
  in.w2 = S(1.0);  // below w2_stop = 2 rad/s
  int k = 0;
  while (fa.phase() == FallPhase::kBraking && k < 1000) {
    fa.step(in, dt);
    ++k;
  }
  // stop_time 0.02 s at 1 ms: the 20th still period completes the debounce.
  CHECK(k == 20);
  REQUIRE(fa.phase() == FallPhase::kHandOver);
  // The ramp: w1_ref = -750 + 15000 t reaches 0 after 50 ms = 50 periods.
  int steps_to_zero = 0;
  for (int j = 1; j <= 200; ++j) {
    const auto o = fa.step(in, dt);
    CHECK(double(o.brake_angle) == Approx(double(cal.angle_max)));
    if (j <= 49) {
      CHECK(double(o.em1_velocity) == Approx(-750 + 15000 * 0.001 * j).margin(1e-3));
      CHECK(double(o.v_ref) == Approx(0.04 * double(o.em1_velocity) / 600).margin(1e-7));
    }
    if (o.em1_velocity == S(0) && steps_to_zero == 0) steps_to_zero = j;
  }
  CHECK(steps_to_zero == 50);
  CHECK(fa.phase() == FallPhase::kHandOver);  // v0 still -0.05: not at rest
  in.v0 = S(0.001);
  int rest = 0;
  while (fa.phase() == FallPhase::kHandOver && rest < 1000) {
    fa.step(in, dt);
    ++rest;
  }
  CHECK(rest == 100);  // rest_time 0.1 s
  CHECK(fa.phase() == FallPhase::kStopped);
  const auto o = fa.step(in, dt);
  CHECK(o.em1_velocity == S(0));
  CHECK(o.em2_torque == S(0));
  CHECK(double(o.brake_angle) == Approx(double(cal.angle_max)));
}

TEST_CASE("fall arrest on the stick/slip plant: phases in order, standstill", "[fall][arrest]") {
  // Patient hanging in HS (brake open) with EM2 unloading 200 N; the support disappears at t=0
  // (legs give way). The detector and the arrest run at 250 Hz against the plant at 10 kHz.
  const auto p = dualmotor::prototype_params<double>();
  const auto cal = BrakeCalibration<double>::for_brake(p.brake);
  struct Case {
    double mass, a_d;
  };
  for (const Case cs :
       {Case{68, 1}, Case{90, 1}, Case{113, 1}, Case{68, 2}, Case{90, 2}, Case{113, 2}}) {
    dualmotor::test::LiftPlant plant(p, cal, cs.mass);
    plant.support = false;
    plant.stuck = false;
    plant.servo = cal.angle_open;
    FallDetector<double> det{FallDetectorConfig<double>{}};
    FallArrestConfig<double> cfg{};
    cfg.law.a_d = cs.a_d;
    FallArrest<double> fa(cfg, p, cal);
    const double dt = 0.004;
    dualmotor::Command<double> cmd;
    cmd.brake_angle = cal.angle_open;
    cmd.em2_torque = 200 * p.r / p.R2;
    std::vector<FallPhase> phases;
    phases.reserve(8);
    double x_det = 0, v_det = 0, x_min = 1e9, t_det = 0, f_max = 0;
    bool arresting = false;
    AllocationGuard g;
    for (int k = 0; k < 2500; ++k) {
      const auto m = plant.measure();
      const double v0 = p.r * (m.w1 / p.R1 + m.w2 / p.R2);
      if (!arresting) {
        if (det.step(v0, plant.x0, m.time, dt)) {
          arresting = true;
          x_det = det.detection().height;
          v_det = det.detection().speed;
          t_det = dualmotor::to_seconds<double>(m.time);
          fa.start(v_det, cs.mass);
          phases.push_back(FallPhase::kBraking);
        }
      }
      if (arresting) {
        FallArrestInput<double> in;
        in.v0 = v0;
        in.w1 = m.w1;
        in.w2 = m.w2;
        const auto o = fa.step(in, dt);
        if (o.phase_changed) phases.push_back(o.phase);
        cmd.em1_velocity = o.em1_velocity;
        cmd.em2_torque = o.em2_torque;
        cmd.brake_angle = o.brake_angle;
        x_min = std::min(x_min, plant.x0);
        f_max = std::max(f_max, plant.tension);
        if (o.phase == FallPhase::kStopped) break;
      }
      plant.advance(cmd, dt);
    }
    const std::size_t allocs = g.count();
    const double dist = x_det - x_min;
    const double a_avg = v_det * v_det / (2 * dist);
    INFO(cs.mass << " kg at " << cs.a_d << " m/s^2: detected at " << v_det << " m/s, stopped in "
                 << dist << " m (theory " << dualmotor::fall_stopping_distance(0.9, cs.a_d)
                 << " m), average deceleration " << a_avg << " m/s^2, peak strap force " << f_max
                 << " N, arrest took " << fa.elapsed() << " s after t_det " << t_det);
    if (std::getenv("DUALMOTOR_VERBOSE") != nullptr) {
      std::printf(
          "arrest %5.0f kg a_d %.0f: v_det %.3f m/s, x %.3f m, a_avg %.2f m/s^2, "
          "F_peak %.0f N, t_arrest %.3f s\n",
          cs.mass, cs.a_d, v_det, dist, a_avg, f_max, fa.elapsed());
    }
    CHECK(allocs == 0);
    REQUIRE(phases.size() == 3);
    CHECK(phases[0] == FallPhase::kBraking);
    CHECK(phases[1] == FallPhase::kHandOver);
    CHECK(phases[2] == FallPhase::kStopped);
    CHECK(std::abs(plant.v0) < cfg.v_rest);
    CHECK(plant.stuck);  // the brake holds
    CHECK(v_det <= -0.90);
    CHECK(v_det > -1.0);
    // Physics bounds, not tuned numbers: the average deceleration cannot exceed what the brake
    // and EM2 together can apply, (R2/r)(tau_B,max + tau2,peak)/m - g, and the arrest must
    // decelerate at least at a fraction of a_d (the brake reaches the law's torque within the
    // servo's travel time of ~0.1-0.2 s).
    const double a_cap = p.R2 / p.r * (p.brake.max_torque + p.em2.peak_torque) / cs.mass - p.g;
    CHECK(a_avg < a_cap);
    CHECK(a_avg > 0.5 * cs.a_d);
    // Where EM2's peak force covers m (g + a_d) the feedforward makes the arrest follow a_d from
    // the detection on: the average deceleration is a_d within 10 % (without the feedforward,
    // 68 kg at 2 m/s^2 reaches only 1.74 m/s^2 here). (The paper's requirement,
    // 0.40 m at 1 m/s^2, is unreachable from a 0.90 m/s detection: v^2/(2 a) = 0.405 m.)
    const double em2_force = p.R2 / p.r * p.em2.peak_torque;
    if (cs.mass * (p.g + cs.a_d) <= em2_force) CHECK(std::abs(a_avg - cs.a_d) < 0.1 * cs.a_d);
    if (cs.a_d >= 2) CHECK(dist <= 0.40);
  }
}
