// SPDX-License-Identifier: MIT
// Brake actuation: the calibration's capacity from the actuator parameters, round trips of the
// angle <-> torque and angle <-> pulse maps, saturation reporting, the least-squares fit against
// known lines (noiseless: exact; noisy: within the slope's standard error), the servo estimate.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <dualmotor/control/brake.hpp>

#include "support/alloc_counter.hpp"
#include "support/random.hpp"

using dualmotor::BrakeCalibration;
using dualmotor::test::AllocationGuard;
using dualmotor::test::Rng;

namespace {
template <typename S>
constexpr double kTol = std::is_same_v<S, float> ? 2e-5 : 1e-12;
}

TEMPLATE_TEST_CASE("prototype calibration: angle_max gives brake.max_torque", "[brake]", float,
                   double) {
  using S = TestType;
  const auto p = dualmotor::prototype_params<S>();
  const auto c = BrakeCalibration<S>::for_brake(p.brake);
  const double tau_max = double(p.brake.max_torque);  // 6.0 N m for the prototype
  CHECK(c.validate().ok());
  CHECK(double(c.torque_at(c.angle_max)) == Approx(tau_max).epsilon(kTol<S>));
  CHECK(double(c.max_torque()) == Approx(tau_max).epsilon(kTol<S>));
  // 6.0 N m at the EM2 line holds R2 tau / r = 2700 N at the strap.
  CHECK(double(c.max_torque() * p.R2 / p.r) == Approx(2700).epsilon(1e-5));
  CHECK(c.torque_at(c.angle_open) == S(0));
  CHECK(c.torque_at(c.angle_contact) == S(0));
  CHECK(c.torque_at(c.angle_max + S(1)) == c.torque_at(c.angle_max));  // held, not extrapolated
  CHECK(c.torque_at(std::numeric_limits<S>::quiet_NaN()) == S(0));
}

TEMPLATE_TEST_CASE("angle_for inverts torque_at on the fit's range and reports saturation",
                   "[brake]", float, double) {
  using S = TestType;
  const auto c = BrakeCalibration<S>::for_brake(dualmotor::prototype_params<S>().brake);
  const double tau_max = double(dualmotor::prototype_params<S>().brake.max_torque);
  Rng rng(21);
  const int n = dualmotor::test::random_cases(2000);
  std::vector<S> taus(n);
  for (auto& t : taus) t = S(rng.uniform(1e-4, tau_max * 0.9999));
  std::vector<dualmotor::BrakeAngle<S>> out(n);
  {
    AllocationGuard g;
    for (int k = 0; k < n; ++k) out[k] = c.angle_for(taus[k]);
    CHECK(g.count() == 0);
  }
  for (int k = 0; k < n; ++k) {
    CAPTURE(k, taus[k]);
    CHECK_FALSE(out[k].saturated);
    CHECK_FALSE(out[k].invalid);
    CHECK(out[k].angle > c.angle_contact);
    CHECK(out[k].angle <= c.angle_max);
    CHECK(double(c.torque_at(out[k].angle)) ==
          Approx(double(taus[k])).epsilon(std::is_same_v<S, float> ? 1e-5 : 1e-12).margin(1e-6));
    // Independent form of the same line: angle = contact + tau (max - contact) / tau_max.
    const double expected = 0.6 + double(taus[k]) * (2.4 - 0.6) / tau_max;
    CHECK(double(out[k].angle) == Approx(expected).epsilon(1e-5));
  }
  const auto hi = c.angle_for(S(1.2 * tau_max));
  CHECK(hi.saturated);
  CHECK(hi.angle == c.angle_max);
  const auto zero = c.angle_for(S(0));
  CHECK(zero.angle == c.angle_open);
  CHECK_FALSE(zero.saturated);
  CHECK(c.angle_for(S(-1)).angle == c.angle_open);
  const auto nan = c.angle_for(std::numeric_limits<S>::quiet_NaN());
  CHECK(nan.invalid);
  CHECK(nan.angle == c.angle_max);  // fail closed
}

TEMPLATE_TEST_CASE("servo pulse mapping: 500-2500 us over 270 deg, limits reported", "[brake]",
                   float, double) {
  using S = TestType;
  const BrakeCalibration<S> c;
  const double deg = 3.14159265358979 / 180;
  CHECK(double(c.pulse_for(S(0)).pulse_us) == Approx(500));
  CHECK(double(c.pulse_for(S(135 * deg)).pulse_us) == Approx(1500).epsilon(1e-5));
  CHECK(double(c.pulse_for(S(270 * deg)).pulse_us) == Approx(2500).epsilon(1e-5));
  CHECK_FALSE(c.pulse_for(S(1)).limited);
  const auto lo = c.pulse_for(S(-0.1));
  CHECK(lo.limited);
  CHECK(lo.pulse_us == S(500));
  const auto hi = c.pulse_for(S(5));
  CHECK(hi.limited);
  CHECK(double(hi.pulse_us) == Approx(2500));
  const auto nan = c.pulse_for(std::numeric_limits<S>::quiet_NaN());
  CHECK(nan.limited);
  CHECK(nan.pulse_us >= S(500));
  CHECK(nan.pulse_us <= S(2500));
  Rng rng(22);
  for (int k = 0; k < 1000; ++k) {
    const S a = S(rng.uniform(0, 4.712));
    CHECK(double(c.angle_for_pulse(c.pulse_for(a).pulse_us)) ==
          Approx(double(a)).epsilon(kTol<S> * 10).margin(1e-6));
  }
  CHECK(double(c.angle_for_pulse(S(100))) == 0.0);
  CHECK(double(c.angle_for_pulse(S(3000))) == Approx(double(c.servo.angle_range)));
}

TEMPLATE_TEST_CASE("calibration fit recovers a known line from a sweep", "[brake][fit]", float,
                   double) {
  using S = TestType;
  // Sweep 0.5 .. 2.7 rad in 23 steps; true line k = 1.7 N m/rad, contact 1.1 rad; below contact
  // the measured torque is 0 (those samples must not bias the fit).
  const double k_true = 1.7, c_true = 1.1;
  std::vector<S> ang, tau;
  for (int i = 0; i <= 22; ++i) {
    const double a = 0.5 + 0.1 * i;
    ang.push_back(S(a));
    tau.push_back(S(a > c_true ? k_true * (a - c_true) : 0.0));
  }
  const auto f = dualmotor::fit_brake_calibration(ang.data(), tau.data(), ang.size());
  REQUIRE(f.ok);
  CHECK(f.used == 16);  // 1.2 .. 2.7
  CHECK(double(f.k) == Approx(k_true).epsilon(std::is_same_v<S, float> ? 1e-5 : 1e-9));
  CHECK(double(f.angle_contact) == Approx(c_true).epsilon(std::is_same_v<S, float> ? 1e-5 : 1e-9));
  CHECK(double(f.rms_residual) < (std::is_same_v<S, float> ? 1e-5 : 1e-9));

  // Degenerate inputs are reported, not thrown or NaN'd.
  const S one_a[1] = {S(1.5)};
  const S one_t[1] = {S(1)};
  CHECK_FALSE(dualmotor::fit_brake_calibration(one_a, one_t, 1).ok);
  const S same_a[3] = {S(1.5), S(1.5), S(1.5)};
  const S same_t[3] = {S(1), S(1.1), S(0.9)};
  CHECK_FALSE(dualmotor::fit_brake_calibration(same_a, same_t, 3).ok);
  const S neg_a[3] = {S(1), S(2), S(3)};
  const S neg_t[3] = {S(3), S(2), S(1)};
  CHECK_FALSE(dualmotor::fit_brake_calibration(neg_a, neg_t, 3).ok);  // slope < 0
  const S nan_a[4] = {S(1.2), std::numeric_limits<S>::quiet_NaN(), S(2), S(2.5)};
  const S nan_t[4] = {S(0.17), S(5), S(1.53), S(2.38)};
  const auto fn = dualmotor::fit_brake_calibration(nan_a, nan_t, 4);
  CHECK(fn.ok);
  CHECK(fn.used == 3);
}

TEST_CASE("calibration fit from noisy load-cell data is within its standard error",
          "[brake][fit]") {
  // Noise sd 0.05 N m on the torque (22 N at the strap). Oracle: the least-squares slope's
  // standard error sd / sqrt(sum (x - mean)^2); check |k_hat - k| < 4 SE in every trial, and
  // that the spread of k_hat over 400 trials matches SE within 15 %.
  const double k_true = 1.846, c_true = 1.0472, sd = 0.05;
  Rng rng(23);
  std::vector<double> ang, tau;
  for (int i = 0; i < 40; ++i) ang.push_back(1.1 + 1.5 * i / 39.0);
  double mx = 0;
  for (double a : ang) mx += a;
  mx /= ang.size();
  double sxx = 0;
  for (double a : ang) sxx += (a - mx) * (a - mx);
  const double se = sd / std::sqrt(sxx);
  const int trials = 400;
  double sum = 0, sum2 = 0, worst = 0;
  tau.resize(ang.size());
  for (int t = 0; t < trials; ++t) {
    for (std::size_t i = 0; i < ang.size(); ++i) {
      tau[i] = k_true * (ang[i] - c_true) + rng.normal(0, sd);
    }
    const auto f = dualmotor::fit_brake_calibration(ang.data(), tau.data(), ang.size());
    REQUIRE(f.ok);
    const double e = f.k - k_true;
    worst = std::max(worst, std::abs(e) / se);
    sum += e;
    sum2 += e * e;
    CHECK(f.rms_residual == Approx(sd).epsilon(0.35));
  }
  const double spread = std::sqrt(sum2 / trials - (sum / trials) * (sum / trials));
  INFO("SE " << se << ", observed spread " << spread << ", worst |e|/SE " << worst);
  CHECK(worst < 4.0);
  CHECK(spread == Approx(se).epsilon(0.15));
  CHECK(std::abs(sum / trials) < 3 * se / std::sqrt(trials));  // unbiased
}

TEMPLATE_TEST_CASE("servo tracker: travel time = angle / slew rate", "[brake][servo]", float,
                   double) {
  using S = TestType;
  const auto c = BrakeCalibration<S>::for_brake(dualmotor::prototype_params<S>().brake);
  dualmotor::ServoTracker<S> st(c.angle_open, c.servo.max_speed);
  const double dt = 0.001;
  int steps = 0;
  {
    AllocationGuard g;
    while (st.angle() < c.angle_max && steps < 10000) {
      st.step(c.angle_max, S(dt));
      ++steps;
    }
    CHECK(g.count() == 0);
  }
  const double expected = (2.4 - 0.3) / 8.055 / dt;  // 260.7 periods
  CHECK(steps == static_cast<int>(std::ceil(expected)));
  CHECK(st.angle() == c.angle_max);
  st.step(std::numeric_limits<S>::quiet_NaN(), S(dt));
  CHECK(st.angle() == c.angle_max);
}

TEMPLATE_TEST_CASE("brake calibration validation names the field", "[brake][validation]", float,
                   double) {
  using S = TestType;
  BrakeCalibration<S> c;
  c.angle_open = S(1.2);  // above contact
  auto v = c.validate();
  REQUIRE_FALSE(v.ok());
  char buf[256];
  v[0].format(buf, sizeof buf);
  CHECK(std::string(buf).find("angle_open") != std::string::npos);
  c = BrakeCalibration<S>{};
  c.angle_max = S(6);  // beyond the servo's 270 deg
  CHECK_FALSE(c.validate().ok());
  c = BrakeCalibration<S>{};
  c.k = std::numeric_limits<S>::quiet_NaN();
  CHECK_FALSE(c.validate().ok());
  c = BrakeCalibration<S>{};
  c.servo.pulse_max_us = S(400);
  CHECK_FALSE(c.validate().ok());
}
