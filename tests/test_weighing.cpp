// SPDX-License-Identifier: MIT
// Weighing: exact mean of a noiseless constant force, noisy estimate within its standard error
// (and the spread of the estimates equal to it), settle time, motion restarts, NaN rejection,
// spread check, tare.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <vector>

#include <dualmotor/control/weighing.hpp>

#include "support/alloc_counter.hpp"
#include "support/random.hpp"

using dualmotor::Weighing;
using dualmotor::WeighingConfig;
using dualmotor::test::AllocationGuard;
using dualmotor::test::Rng;

namespace {
// Feeds `seconds` at 250 Hz with the load cell at 80 Hz (a new sample every 12.5 ms).
template <typename S, typename F>
void run(Weighing<S>& w, double seconds, double v0, F force_of_sample, double t0 = 0) {
  const double dt = 0.004;
  const int n = static_cast<int>(std::lround(seconds / dt));
  double next = t0;
  AllocationGuard g;
  for (int k = 0; k < n; ++k) {
    const double t = t0 + k * dt;
    bool fresh = false;
    S f = S(0);
    if (t + 1e-12 >= next) {
      fresh = true;
      f = force_of_sample();
      next += 0.0125;
    }
    w.step(S(v0), f, fresh, S(dt));
  }
  CHECK(g.count() == 0);
}
}  // namespace

TEMPLATE_TEST_CASE("noiseless constant force: exact mass after the settle time", "[weighing]",
                   float, double) {
  using S = TestType;
  WeighingConfig<S> c;
  c.g = S(9.81);
  Weighing<S> w(c);
  {
    AllocationGuard g;
    run(w, 0.45, 0.0, [] { return S(686.7); });  // before settle_time = 0.5 s: nothing
    CHECK(g.count() == 0);
  }
  CHECK_FALSE(w.result().valid);
  CHECK(w.result().samples == 0);
  run(
      w, 0.2, 0.0, [] { return S(686.7); }, 0.45);
  // 0.05 s .. 0.2 s of averaging at 80 Hz: 8 samples once past the settle time.
  CHECK(w.result().samples >= c.min_samples);
  CHECK(w.result().valid);
  CHECK(double(w.result().force_mean) ==
        Approx(686.7).epsilon(std::is_same_v<S, float> ? 1e-6 : 1e-13));
  CHECK(double(w.result().mass) == Approx(70.0).epsilon(std::is_same_v<S, float> ? 1e-6 : 1e-13));
  CHECK(w.result().force_sd == S(0));
}

TEST_CASE("noisy samples: estimate within its standard error", "[weighing]") {
  // HX711-class noise sd 8 N around 882.9 N (90 kg at g = 9.81); 2 s of averaging at 80 Hz gives
  // n = 160 samples, SE of the mean = 8/sqrt(160) = 0.63 N = 0.064 kg. Over 300 seeded trials:
  // every estimate within 4.5 SE, their spread equal to SE within 15 %.
  WeighingConfig<double> c;
  c.g = 9.81;
  c.max_sd = 20;
  c.settle_time = 0;
  const double sd = 8, F = 882.9;
  Rng rng(31);
  const int trials = 300;
  double s1 = 0, s2 = 0, worst = 0;
  int n_used = 0;
  for (int t = 0; t < trials; ++t) {
    Weighing<double> w(c);
    run(w, 2.0, 0.0, [&] { return F + rng.normal(0, sd); });
    REQUIRE(w.result().valid);
    n_used = w.result().samples;
    const double se = sd / std::sqrt(double(n_used)) / 9.81;
    const double e = w.result().mass - 90.0;
    worst = std::max(worst, std::abs(e) / se);
    s1 += e;
    s2 += e * e;
    CHECK(w.result().force_sd == Approx(sd).epsilon(0.25));
  }
  const double se = sd / std::sqrt(double(n_used)) / 9.81;
  const double spread = std::sqrt(s2 / trials - (s1 / trials) * (s1 / trials));
  INFO("n " << n_used << ", SE " << se << " kg, spread " << spread << " kg, worst " << worst);
  CHECK(n_used == 160);
  CHECK(worst < 4.5);
  CHECK(spread == Approx(se).epsilon(0.15));
}

TEMPLATE_TEST_CASE("motion invalidates and restarts the average", "[weighing]", float, double) {
  using S = TestType;
  WeighingConfig<S> c;
  Weighing<S> w(c);
  run(w, 1.5, 0.0, [] { return S(700); });
  REQUIRE(w.result().valid);
  // One period of motion (transfer lift at 0.04 m/s) clears it.
  w.step(S(0.04), S(700), true, S(0.004));
  CHECK_FALSE(w.result().valid);
  CHECK(w.result().samples == 0);
  CHECK(w.result().still_time == S(0));
  // The new load after the lift is averaged from scratch: the old 700 N leaves no trace.
  run(w, 1.5, 0.0, [] { return S(900); });
  CHECK(w.result().valid);
  CHECK(double(w.result().force_mean) == Approx(900).epsilon(1e-6));
  // A non-finite speed counts as motion.
  w.step(std::numeric_limits<S>::quiet_NaN(), S(900), true, S(0.004));
  CHECK_FALSE(w.result().valid);
}

TEMPLATE_TEST_CASE("NaN and infinite samples are rejected, not averaged", "[weighing]", float,
                   double) {
  using S = TestType;
  WeighingConfig<S> c;
  c.settle_time = S(0);
  Weighing<S> w(c);
  int k = 0;
  run(w, 1.0, 0.0, [&] {
    ++k;
    if (k % 3 == 0) return std::numeric_limits<S>::quiet_NaN();
    if (k % 7 == 0) return std::numeric_limits<S>::infinity();
    return S(650);
  });
  CHECK(w.rejected() > 0);
  CHECK(w.result().valid);
  CHECK(double(w.result().force_mean) == Approx(650).epsilon(1e-6));
}

TEMPLATE_TEST_CASE("a large spread is not valid; the tare is subtracted", "[weighing]", float,
                   double) {
  using S = TestType;
  WeighingConfig<S> c;
  c.settle_time = S(0);
  c.max_sd = S(10);
  Weighing<S> w(c);
  int k = 0;
  // Alternating 600/800 N (the patient bouncing in the harness): sd 100 N > 10 N.
  run(w, 3.0, 0.0, [&] { return S((++k % 2) ? 600 : 800); });
  CHECK_FALSE(w.result().valid);
  CHECK(w.restarts() > 0);

  c.tare_mass = S(4.5);
  c.g = S(10);
  Weighing<S> wt(c);
  run(wt, 1.0, 0.0, [] { return S(745); });
  CHECK(wt.result().valid);
  CHECK(double(wt.result().mass) == Approx(70.0).epsilon(1e-6));  // 745/10 - 4.5

  WeighingConfig<S> bad;
  bad.min_samples = 1;
  CHECK_FALSE(bad.validate().ok());
  bad = WeighingConfig<S>{};
  bad.still_speed = S(0);
  CHECK_FALSE(bad.validate().ok());
}
