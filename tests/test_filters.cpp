// SPDX-License-Identifier: MIT
// Filters against closed-form continuous responses: exact step/ramp responses at the sample
// instants (any dt), DC gain, -3 dB at fc measured by fitting a sine, second-order overshoot,
// the L1-norm bound of the impulse response under random dt and inputs, rejection of bad input.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#include <dualmotor/control/filters.hpp>

#include "support/alloc_counter.hpp"
#include "support/random.hpp"

using dualmotor::Derivative;
using dualmotor::HighPass1;
using dualmotor::LowPass1;
using dualmotor::LowPass2;
using dualmotor::test::AllocationGuard;
using dualmotor::test::counted;
using dualmotor::test::Rng;

namespace {

constexpr double kPi = 3.14159265358979323846;

template <typename S>
constexpr double kAbs = std::is_same_v<S, float> ? 2e-6 : 1e-13;

// Continuous unit-step response of w^2/(s^2 + 2 z w s + w^2) at time t.
double step2(double w, double z, double t) {
  if (z < 1.0) {
    const double wd = w * std::sqrt(1 - z * z);
    return 1.0 -
           std::exp(-z * w * t) * (std::cos(wd * t) + z / std::sqrt(1 - z * z) * std::sin(wd * t));
  }
  if (z == 1.0) return 1.0 - std::exp(-w * t) * (1.0 + w * t);
  // Over-damped: 1 - e^{-z w t} (cosh(s t) + z w sinh(s t) / s), s = w sqrt(z^2 - 1);
  // sinh(s t)/s has no cancellation near critical damping.
  const double s = w * std::sqrt(z * z - 1);
  if (s * t > 20) {  // same expression through the two real exponentials, no overflow
    return 1.0 - 0.5 * ((1 + z * w / s) * std::exp((-z * w + s) * t) +
                        (1 - z * w / s) * std::exp((-z * w - s) * t));
  }
  const double sinh_over_s = s * t < 1e-6 ? t : std::sinh(s * t) / s;
  return 1.0 - std::exp(-z * w * t) * (std::cosh(s * t) + z * w * sinh_over_s);
}

// Amplitude of the steady-state response of `filter` to sin(2 pi f t), sampled at fs,
// by a least-squares fit of a sin + b cos over an integer number of periods.
template <typename Filter>
double measured_gain(Filter& filter, double f, double fs) {
  using S = decltype(filter.value());
  const double dt = 1.0 / fs;
  const int settle = static_cast<int>(40.0 * fs / f) + static_cast<int>(fs);  // many tau
  for (int k = 0; k < settle; ++k) filter.step(S(std::sin(2 * kPi * f * k * dt)), S(dt));
  // Fit over exactly 20 periods worth of samples (rounded), with the sampled regressors.
  const int n = static_cast<int>(std::lround(20.0 * fs / f));
  double ss = 0, cc = 0, sc = 0, ys = 0, yc = 0;
  for (int k = settle; k < settle + n; ++k) {
    const double t = k * dt;
    const double y = double(filter.step(S(std::sin(2 * kPi * f * t)), S(dt)));
    const double s = std::sin(2 * kPi * f * t), c = std::cos(2 * kPi * f * t);
    ss += s * s;
    cc += c * c;
    sc += s * c;
    ys += y * s;
    yc += y * c;
  }
  const double det = ss * cc - sc * sc;
  const double a = (ys * cc - yc * sc) / det;
  const double b = (yc * ss - ys * sc) / det;
  return std::sqrt(a * a + b * b);
}

}  // namespace

TEMPLATE_TEST_CASE("LowPass1 step response equals 1 - exp(-t/tau) at the samples, any dt",
                   "[filters][lowpass1]", float, double) {
  using S = TestType;
  Rng rng(101);
  const int n = dualmotor::test::random_cases(200);
  std::size_t allocs = 0;
  for (int k = 0; k < n; ++k) {
    typename LowPass1<S>::Config c;
    c.cutoff = S(std::pow(10.0, rng.uniform(-1, 2.5)));
    LowPass1<S> lp(c);
    const double tau = 1.0 / (2 * kPi * double(c.cutoff));
    const bool variable = rng.uniform(0, 1) < 0.5;
    double dt = tau * std::pow(10.0, rng.uniform(-3, 1));  // includes dt > tau
    double t = 0;
    for (int i = 0; i < 60; ++i) {
      if (variable) dt = tau * std::pow(10.0, rng.uniform(-3, 0.5));
      const S y = counted(allocs, [&] { return lp.step(S(1), S(dt)); });
      t += double(S(dt));
      INFO("case " << k << " i " << i << " fc=" << c.cutoff << " dt=" << dt << " t=" << t);
      CHECK(double(y) == Approx(1.0 - std::exp(-t / tau)).margin(4 * kAbs<S> * (i + 1)));
    }
    // DC gain 1.
    for (int i = 0; i < 200; ++i) lp.step(S(-2.5), S(tau));
    CHECK(double(lp.value()) == Approx(-2.5).epsilon(10 * kAbs<S>));
  }
  CHECK(allocs == 0);
}

TEMPLATE_TEST_CASE("HighPass1 step response equals exp(-t/tau); Derivative of a ramp is exact",
                   "[filters][highpass][derivative]", float, double) {
  using S = TestType;
  Rng rng(102);
  const int n = dualmotor::test::random_cases(200);
  std::size_t allocs = 0;
  for (int k = 0; k < n; ++k) {
    typename HighPass1<S>::Config c;
    c.cutoff = S(std::pow(10.0, rng.uniform(-1, 2.5)));
    HighPass1<S> hp(c);
    const double tau = 1.0 / (2 * kPi * double(c.cutoff));
    const double dt = double(S(tau * std::pow(10.0, rng.uniform(-3, 1))));
    // Input 0 -> 1 as a ramp over the first step (first-order hold), then constant: the
    // continuous high-pass gives (tau/dt)(1 - e^{-dt/tau}) e^{-(t - dt)/tau} for t >= dt.
    double t = 0;
    for (int i = 0; i < 40; ++i) {
      const S y = counted(allocs, [&] { return hp.step(S(1), S(dt)); });
      t += dt;
      const double expected = tau / dt * -std::expm1(-dt / tau) * std::exp(-(t - dt) / tau);
      INFO("HP case " << k << " i " << i << " dt/tau=" << dt / tau);
      CHECK(double(y) == Approx(expected).margin(4 * kAbs<S> * (i + 1)));
    }
    // Derivative s/(tau s + 1) of the ramp c t (x(0) = 0): c (1 - exp(-t/tau)) exactly.
    typename Derivative<S>::Config dc;
    dc.time_constant = S(rng.uniform(0, 1) < 0.1 ? 0.0 : tau);
    const double dtau = double(dc.time_constant);
    Derivative<S> d(dc);
    const double slope = rng.uniform(-100, 100);
    d.step(S(0), S(dt));  // primes with x(0) = 0, returns 0
    t = 0;
    for (int i = 1; i <= 40; ++i) {
      t = i * double(S(dt));
      const S y = counted(allocs, [&] { return d.step(S(slope * t), S(dt)); });
      const double expected = dtau > 0 ? slope * (1.0 - std::exp(-t / dtau)) : slope;
      INFO("D case " << k << " i " << i << " dt/tau=" << dt / tau << " slope " << slope);
      CHECK(double(y) ==
            Approx(expected).epsilon(1e3 * kAbs<S>).margin(2e3 * kAbs<S> * std::abs(slope)));
    }
    // And it converges to the slope.
    for (int i = 41; i < 41 + static_cast<int>(60 * tau / dt) + 10; ++i) {
      d.step(S(slope * i * double(S(dt))), S(dt));
    }
    CHECK(double(d.value()) == Approx(slope).epsilon(std::is_same_v<S, float> ? 2e-2 : 1e-8));
  }
  CHECK(allocs == 0);
}

TEMPLATE_TEST_CASE("LowPass2 step response equals the continuous one at the samples",
                   "[filters][lowpass2]", float, double) {
  using S = TestType;
  Rng rng(103);
  const int n = dualmotor::test::random_cases(200);
  const double zetas[] = {0.1, 0.3, 0.7071067811865476, 1.0, 1.0 + 1e-9, 2.5, 9.0};
  std::size_t allocs = 0;
  for (int k = 0; k < n; ++k) {
    typename LowPass2<S>::Config c;
    c.cutoff = S(std::pow(10.0, rng.uniform(-1, 2.5)));
    c.damping = S(zetas[k % 7]);
    LowPass2<S> lp(c);
    const double w = 2 * kPi * double(c.cutoff);
    const double dt = std::pow(10.0, rng.uniform(-4, 0.5)) / w;  // covers both coefficient paths
    double t = 0;
    for (int i = 0; i < 80; ++i) {
      const S y = counted(allocs, [&] { return lp.step(S(1), S(dt)); });
      t += double(S(dt));
      INFO("case " << k << " i " << i << " zeta=" << c.damping << " w dt=" << w * dt);
      const double tol = std::is_same_v<S, float> ? 2e-5 * (i + 1) : 1e-12 * (i + 1);
      CHECK(double(y) == Approx(step2(w, double(c.damping), t)).margin(tol));
    }
  }
  CHECK(allocs == 0);
}

TEST_CASE("LowPass2 overshoot equals exp(-zeta pi / sqrt(1 - zeta^2))", "[filters][lowpass2]") {
  for (double zeta : {0.1, 0.25, 0.5, 0.7071067811865476, 0.9}) {
    for (double fs : {250.0, 1000.0}) {
      LowPass2<double>::Config c;
      c.cutoff = 2.0;
      c.damping = zeta;
      LowPass2<double> lp(c);
      double peak = 0;
      for (int i = 0; i < static_cast<int>(5 * fs); ++i)
        peak = std::max(peak, lp.step(1.0, 1 / fs));
      const double expected = std::exp(-zeta * kPi / std::sqrt(1 - zeta * zeta));
      // The sampled maximum misses the continuous peak by at most |y''| (dt/2)^2 / 2, and
      // |y''| <= w^2 (1 + overshoot) at the peak.
      const double w = 2 * kPi * c.cutoff;
      const double tol = w * w * (1 + expected) / (8 * fs * fs) + 1e-12;
      INFO("zeta " << zeta << " fs " << fs << " overshoot " << peak - 1 << " expected "
                   << expected);
      CHECK(peak - 1.0 <= expected + 1e-12);
      CHECK(peak - 1.0 >= expected - tol);
    }
  }
}

TEMPLATE_TEST_CASE("magnitude at fc is -3.01 dB within the stated discretisation error",
                   "[filters][frequency]", float, double) {
  // Stated error of the exact (zero-order-hold) discretisation at fc: below 0.05 dB for
  // fc <= fs/20, for LowPass1, HighPass1 and the Butterworth LowPass2.
  using S = TestType;
  const double expected_db = -10.0 * std::log10(2.0);
  for (double fs : {250.0, 1000.0}) {
    for (double fc : {1.0, 2.0, 5.0, fs / 40.0, fs / 20.0}) {
      typename LowPass1<S>::Config c1;
      c1.cutoff = S(fc);
      LowPass1<S> lp1(c1);
      HighPass1<S> hp1(c1);
      typename LowPass2<S>::Config c2;
      c2.cutoff = S(fc);
      LowPass2<S> lp2(c2);
      const double g1 = 20 * std::log10(measured_gain(lp1, fc, fs));
      const double gh = 20 * std::log10(measured_gain(hp1, fc, fs));
      const double g2 = 20 * std::log10(measured_gain(lp2, fc, fs));
      INFO("fs " << fs << " fc " << fc << ": LP1 " << g1 << " dB, HP1 " << gh << " dB, LP2 " << g2
                 << " dB, expected " << expected_db);
      CHECK(std::abs(g1 - expected_db) < 0.05);
      CHECK(std::abs(gh - expected_db) < 0.05);
      CHECK(std::abs(g2 - expected_db) < 0.05);
    }
  }
}

TEMPLATE_TEST_CASE("filters stay bounded for random dt in [1e-5, 1] s and random inputs",
                   "[filters][stability]", float, double) {
  // Oracle: the output of a stable LTI filter fed a piecewise-constant input |x| <= 1 from
  // rest is bounded by the L1 norm of its impulse response: 1 (low-pass 1, low-pass 2 with
  // zeta >= 1), (1 + q)/(1 - q), q = exp(-zeta pi/sqrt(1 - zeta^2)) (under-damped), 2
  // (high-pass); the derivative is a convex combination of the difference quotients.
  using S = TestType;
  Rng rng(104);
  const int n = dualmotor::test::random_cases(100);
  const double slack = 1.0 + 1e-4;
  std::size_t allocs = 0;
  for (int k = 0; k < n; ++k) {
    typename LowPass1<S>::Config c1;
    c1.cutoff = S(std::pow(10.0, rng.uniform(-1, 3)));
    typename LowPass2<S>::Config c2;
    c2.cutoff = S(std::pow(10.0, rng.uniform(-1, 3)));
    c2.damping = S(rng.uniform(0.1, 3));
    typename Derivative<S>::Config cd;
    cd.time_constant = S(rng.uniform(0, 0.1));
    LowPass1<S> lp1(c1);
    HighPass1<S> hp1(c1);
    LowPass2<S> lp2(c2);
    Derivative<S> der(cd);
    const double z = double(c2.damping);
    const double q = z < 1 ? std::exp(-z * kPi / std::sqrt(1 - z * z)) : 0.0;
    const double l1 = (1 + q) / (1 - q);
    double max_quot = 0, x_prev = 0;
    bool first = true;
    for (int i = 0; i < 500; ++i) {
      const S dt = S(std::pow(10.0, rng.uniform(-5, 0)));
      const S x = S(rng.uniform(-1, 1));
      const S y1 = counted(allocs, [&] { return lp1.step(x, dt); });
      const S yh = counted(allocs, [&] { return hp1.step(x, dt); });
      const S y2 = counted(allocs, [&] { return lp2.step(x, dt); });
      const S yd = counted(allocs, [&] { return der.step(x, dt); });
      if (!first) max_quot = std::max(max_quot, std::abs(double(x) - x_prev) / double(dt));
      first = false;
      x_prev = double(x);
      INFO("case " << k << " step " << i << " dt " << dt << " zeta " << z << " fc2 " << c2.cutoff);
      REQUIRE(std::abs(double(y1)) <= slack);
      REQUIRE(std::abs(double(yh)) <= 2 * slack);
      REQUIRE(std::abs(double(y2)) <= l1 * slack);
      REQUIRE(std::abs(double(yd)) <= max_quot * slack + 1e-30);
    }
  }
  CHECK(allocs == 0);
}

TEST_CASE("filters reject non-finite input and dt <= 0 without losing state",
          "[filters][robustness]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  LowPass1<double> lp1;
  LowPass2<double> lp2;
  HighPass1<double> hp1;
  Derivative<double> d;
  for (int i = 0; i < 10; ++i) {
    lp1.step(1.0, 0.004);
    lp2.step(1.0, 0.004);
    hp1.step(1.0, 0.004);
    d.step(0.01 * i, 0.004);
  }
  const double v1 = lp1.value(), v2 = lp2.value(), vh = hp1.value(), vd = d.value();
  for (double bad : {nan, inf, -inf}) {
    CHECK(lp1.step(bad, 0.004) == v1);
    CHECK(lp1.rejected());
    CHECK(lp1.step(1.0, bad) == v1);
    CHECK(lp2.step(bad, 0.004) == v2);
    CHECK(lp2.rejected());
    CHECK(hp1.step(bad, 0.004) == vh);
    CHECK(hp1.rejected());
    CHECK(d.step(bad, 0.004) == vd);
    CHECK(d.rejected());
  }
  CHECK(lp1.step(1.0, 0.0) == v1);
  CHECK(lp2.step(1.0, -1.0) == v2);
  // The next good sample continues from the held state.
  CHECK(lp1.step(1.0, 0.004) > v1);
  CHECK_FALSE(lp1.rejected());
}

TEST_CASE("LowPass2 above Nyquist is flagged, stays exact, and validate_rate names it",
          "[filters][lowpass2][validation]") {
  LowPass2<double>::Config c;
  c.cutoff = 300.0;  // above 125 Hz, the Nyquist frequency at 250 Hz
  LowPass2<double> lp(c);
  double t = 0;
  for (int i = 0; i < 5; ++i) {
    const double y = lp.step(1.0, 0.004);
    t += 0.004;
    CHECK(y == Approx(step2(2 * kPi * 300.0, c.damping, t)).margin(1e-12));
  }
  CHECK(lp.above_nyquist());
  dualmotor::Validation v;
  c.validate_rate(v, "q_filter", 0.004);
  REQUIRE(v.size() == 1);
  CHECK(std::strcmp(v[0].field, "cutoff") == 0);
  CHECK(v[0].hi == Approx(125.0));
  lp.step(1.0, 0.0001);
  CHECK_FALSE(lp.above_nyquist());

  // Invalid parameters name their field.
  LowPass2<float>::Config bad;
  bad.damping = 0.0f;
  const auto vb = bad.validate();
  REQUIRE(vb.size() == 1);
  CHECK(std::strcmp(vb[0].field, "damping") == 0);
  LowPass1<double>::Config b1;
  b1.cutoff = -1.0;
  CHECK(std::strcmp(b1.validate()[0].field, "cutoff") == 0);
  Derivative<double>::Config bd;
  bd.time_constant = std::nan("");
  CHECK(std::strcmp(bd.validate()[0].field, "time_constant") == 0);
}
