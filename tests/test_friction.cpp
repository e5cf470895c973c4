// SPDX-License-Identifier: MIT
// Friction models: one property suite for every static model (odd, bounded, dissipative, zero
// at rest, monotone in load); LuGre against an independent fine RK4 integration, its settled
// torque against the Stribeck curve, passivity and the bristle bound; the least-squares fit
// against known parameters and against its own stated confidence interval (coverage).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#include <vector>

#include <dualmotor/core/friction.hpp>

#include "support/alloc_counter.hpp"
#include "support/random.hpp"

using dualmotor::CoulombViscous;
using dualmotor::LuGre;
using dualmotor::LuGreConfig;
using dualmotor::Stribeck;
using dualmotor::TanhFriction;
using dualmotor::test::AllocationGuard;
using dualmotor::test::counted;
using dualmotor::test::Rng;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Random valid parameters for each static model (decades of magnitude).
template <typename S>
void randomise(TanhFriction<S>& f, Rng& rng) {
  f.b = S(rng.uniform(0, 2e-3));
  f.c = S(rng.uniform(0, 0.3));
  f.d = S(rng.uniform(0, 1e-3));
  f.w_s = S(std::pow(10.0, rng.uniform(-2, 1)));
}
template <typename S>
void randomise(CoulombViscous<S>& f, Rng& rng) {
  f.Fc = S(rng.uniform(0, 0.3));
  f.b = S(rng.uniform(0, 2e-3));
  // Half the cases with the exact sign, half smoothed.
  f.w_s = rng.uniform(0, 1) < 0.5 ? S(0) : S(std::pow(10.0, rng.uniform(-2, 1)));
}
template <typename S>
void randomise(Stribeck<S>& f, Rng& rng) {
  f.Fc = S(rng.uniform(0, 0.3));
  f.Fs = f.Fc + S(rng.uniform(0, 0.3));
  f.ws = S(std::pow(10.0, rng.uniform(-1, 1.5)));
  f.delta = S(rng.uniform(0.5, 3));
  f.b = S(rng.uniform(0, 2e-3));
  f.mu_load = S(rng.uniform(0, 1e-3));
}

// Does the model document a dependence on the load (monotone non-decreasing in |load|)?
template <typename M>
constexpr bool kLoadDependent =
    !std::is_same_v<M, CoulombViscous<float>> && !std::is_same_v<M, CoulombViscous<double>>;

// Random speed across decades, both signs, sometimes exactly representable small values.
double random_speed(Rng& rng, double w_max) {
  const double mag = w_max * std::pow(10.0, rng.uniform(-6, 0));
  return rng.uniform(0, 1) < 0.5 ? -mag : mag;
}

}  // namespace

TEMPLATE_TEST_CASE("static friction models: odd, bounded, dissipative, zero at rest, monotone",
                   "[friction][property]", TanhFriction<float>, TanhFriction<double>,
                   CoulombViscous<float>, CoulombViscous<double>, Stribeck<float>,
                   Stribeck<double>) {
  using M = TestType;
  using S = std::remove_cv_t<std::remove_reference_t<decltype(M{}.b)>>;
  Rng rng(11);
  const int n = dualmotor::test::random_cases(2000);
  const double w_max = 1000.0;     // rad/s
  const double load_max = 2000.0;  // N
  std::size_t allocs = 0;
  for (int k = 0; k < n; ++k) {
    M f;
    randomise(f, rng);
    REQUIRE(f.validate().ok());
    const S w = S(random_speed(rng, w_max));
    const S load = S(rng.uniform(-load_max, load_max));
    const S tau = counted(allocs, [&] { return f.torque(w, load); });
    const S tau_neg = counted(allocs, [&] { return f.torque(-w, load); });
    INFO("case " << k << " w=" << w << " load=" << load << " tau=" << tau);
    // Odd in speed, exactly (every operation is sign-symmetric).
    CHECK(tau_neg == -tau);
    // Dissipative: friction torque has the sign of the motion.
    CHECK(double(tau) * double(w) >= 0.0);
    // Bounded by the documented bound (a few ulps of round-off allowed).
    const double bound = double(f.max_torque(S(load_max), S(w_max)));
    CHECK(std::abs(double(tau)) <= bound * (1.0 + 8.0 * std::numeric_limits<S>::epsilon()));
    // Zero at rest.
    CHECK(f.torque(S(0), load) == S(0));
    // Monotone non-decreasing in |load| where the model depends on it.
    if constexpr (kLoadDependent<M>) {
      const S load2 = S(std::abs(double(load)) + rng.uniform(0, 500));
      const double t1 = std::abs(double(f.torque(w, load)));
      const double t2 = std::abs(double(f.torque(w, load2)));
      CAPTURE(load2, t1, t2);
      CHECK(t2 >= t1 * (1.0 - 4.0 * std::numeric_limits<S>::epsilon()));
    }
  }
  CHECK(allocs == 0);
}

TEST_CASE("paper tanh model: known values", "[friction]") {
  TanhFriction<double> f;
  f.b = 1e-3;
  f.c = 0.05;
  f.d = 2e-4;
  f.w_s = 1.0;
  // At w = 100 rad/s tanh(100) = 1 to double precision: tau = 0.1 + 0.05 + 0.04.
  CHECK(f.torque(100.0, 200.0) == Approx(0.19).epsilon(1e-14));
  // At w = w_s: tanh(1) = 0.76159415595576...
  CHECK(f.torque(1.0, 0.0) == Approx((1e-3 + 0.05) * 0.7615941559557649).epsilon(1e-14));
  CHECK(f.torque(-1.0, 0.0) == Approx(-(1e-3 + 0.05) * 0.7615941559557649).epsilon(1e-14));
  // Coulomb: exact sign when w_s == 0, no smoothing below any speed.
  CoulombViscous<double> cv;
  cv.Fc = 0.1;
  cv.b = 0.0;
  cv.w_s = 0.0;
  CHECK(cv.torque(1e-300, 0.0) == 0.1);
  CHECK(cv.torque(-1e-300, 0.0) == -0.1);
  // Stribeck: at w = ws the level is Fc + (Fs - Fc)/e.
  Stribeck<double> st;
  st.Fc = 0.05;
  st.Fs = 0.08;
  st.ws = 2.0;
  st.delta = 2.0;
  st.b = 0.0;
  st.mu_load = 1e-4;
  CHECK(st.torque(2.0, 100.0) == Approx(0.06 + 0.03 * std::exp(-1.0)).epsilon(1e-14));
  CHECK(st.torque(1e-9, 0.0) == Approx(0.08).epsilon(1e-12));  // breakaway level near rest
}

TEST_CASE("friction validation names the field and the range", "[friction][validation]") {
  char buf[512];
  {
    TanhFriction<double> f;
    f.w_s = 0.0;
    const auto v = f.validate();
    REQUIRE_FALSE(v.ok());
    REQUIRE(v.size() == 1);
    CHECK(std::strcmp(v[0].field, "w_s") == 0);
    v.format(buf, sizeof buf);
    INFO(buf);
    CHECK(std::string(buf).find("tanh_friction.w_s = 0") != std::string::npos);
  }
  {
    Stribeck<double> f;
    f.Fc = 0.1;
    f.Fs = 0.05;
    const auto v = f.validate();
    REQUIRE(v.size() == 1);
    CHECK(std::strcmp(v[0].field, "Fs") == 0);
    CHECK(v[0].lo == Approx(0.1));
  }
  {
    LuGreConfig<double> c;
    c.sigma0 = std::nan("");
    c.Fc = 0.0;  // LuGre divides by g >= Fc: must be > 0
    const auto v = c.validate();
    REQUIRE(v.size() == 2);
    CHECK(std::strcmp(v[0].field, "Fc") == 0);
    CHECK(std::strcmp(v[1].field, "sigma0") == 0);
  }
  {
    CoulombViscous<float> f;
    f.b = -1.0f;
    const auto v = f.validate();
    REQUIRE(v.size() == 1);
    CHECK(std::strcmp(v[0].section, "coulomb_viscous") == 0);
    CHECK(std::strcmp(v[0].field, "b") == 0);
  }
}

namespace {

template <typename S>
LuGreConfig<S> random_lugre(Rng& rng, bool passive) {
  LuGreConfig<S> c;
  c.Fc = S(rng.uniform(0.01, 0.3));
  c.Fs = c.Fc + S(rng.uniform(0, 0.3));
  c.ws = S(std::pow(10.0, rng.uniform(-1, 1)));
  c.delta = rng.uniform(0, 1) < 0.5 ? S(2) : S(rng.uniform(0.5, 3));
  c.sigma0 = S(std::pow(10.0, rng.uniform(0, 5)));
  c.b = S(rng.uniform(0, 2e-3));
  c.mu_load = S(rng.uniform(0, 1e-3));
  const double s1_max = c.Fs > c.Fc ? double(c.b) * double(c.Fc) / double(c.Fs - c.Fc) : 0.1;
  c.sigma1 = passive ? S(rng.uniform(0, 1) * std::min(s1_max, 0.1)) : S(rng.uniform(0, 0.1));
  return c;
}

// dz/dt of the LuGre model, written from the equations in double (independent of the class).
double lugre_zdot(const LuGreConfig<double>& c, double w, double load, double z) {
  const double fc = c.Fc + c.mu_load * std::abs(load);
  const double fs = c.Fs + c.mu_load * std::abs(load);
  const double g = fc + (fs - fc) * std::exp(-std::pow(std::abs(w) / c.ws, c.delta));
  return w - c.sigma0 * std::abs(w) * z / g;
}

}  // namespace

TEMPLATE_TEST_CASE("LuGre steady state equals its Stribeck curve", "[friction][lugre]", float,
                   double) {
  using S = TestType;
  Rng rng(21);
  const int n = dualmotor::test::random_cases(500);
  const double tol = std::is_same_v<S, float> ? 2e-5 : 1e-12;
  std::size_t allocs = 0;
  for (int k = 0; k < n; ++k) {
    const auto cfg = random_lugre<S>(rng, false);
    REQUIRE(cfg.validate().ok());
    LuGre<S> lg(cfg);
    const auto st = cfg.stribeck();
    const S w = S(random_speed(rng, 500.0));
    const S load = S(rng.uniform(-1500, 1500));
    INFO("case " << k << " w=" << w << " load=" << load << " sigma0=" << cfg.sigma0);
    // The closed-form steady state is the Stribeck curve, bit for bit.
    CHECK(lg.steady_state_torque(w, load) == st.torque(w, load));
    // Run at constant w until settled: 60 bristle time constants, in 200 random-sized steps.
    // Bristle time constant g / (sigma0 |w|) <= Fs' / (sigma0 |w|).
    const double t_settle = 60.0 * double(cfg.Fs + cfg.mu_load * std::abs(load)) /
                            (double(cfg.sigma0) * std::abs(double(w)));
    S last = S(0);
    for (int i = 0; i < 200; ++i) {
      const S dt = S(t_settle / 100.0 * rng.uniform(0.5, 1.5));
      last = counted(allocs, [&] { return lg.step(w, load, dt); });
    }
    const double expected = double(st.torque(w, load));
    CAPTURE(expected, last);
    CHECK(double(last) == Approx(expected).epsilon(tol).margin(tol * double(cfg.Fs)));
  }
  CHECK(allocs == 0);
}

TEST_CASE("LuGre exact step matches a fine RK4 integration of the ODE", "[friction][lugre]") {
  // Independent oracle: classic RK4 on the augmented state (z, integral of z), w held constant
  // over each control step (the step's assumption), with sub-steps of at most a tenth of the
  // fastest bristle time constant Fc' / (sigma0 |w|). Stiff bristles, coarse control steps.
  Rng rng(22);
  const int n = dualmotor::test::random_cases(20);
  for (int k = 0; k < n; ++k) {
    auto cfg = random_lugre<double>(rng, false);
    cfg.sigma0 = std::pow(10.0, rng.uniform(2, 4.5));
    LuGre<double> lg(cfg);
    double z = 0.0;  // oracle state
    const double dt = rng.uniform(1e-4, 4e-3);
    for (int i = 0; i < 30; ++i) {
      const double w = 5.0 * std::sin(0.3 * i) + rng.uniform(-1, 1);
      const double load = rng.uniform(0, 1000);
      const double tau_b = (cfg.Fc + cfg.mu_load * load) / (cfg.sigma0 * std::abs(w));
      const int sub = static_cast<int>(std::min(2e5, std::max(200.0, std::ceil(10 * dt / tau_b))));
      const double h = dt / sub;
      double zi = 0.0;  // integral of z over the step
      const double z_start = z;
      for (int j = 0; j < sub; ++j) {
        const double k1 = lugre_zdot(cfg, w, load, z);
        const double k2 = lugre_zdot(cfg, w, load, z + 0.5 * h * k1);
        const double k3 = lugre_zdot(cfg, w, load, z + 0.5 * h * k2);
        const double k4 = lugre_zdot(cfg, w, load, z + h * k3);
        // d(zi)/dt = z: RK4 stages of the augmented system.
        zi += h / 6.0 * (z + 2 * (z + 0.5 * h * k1) + 2 * (z + 0.5 * h * k2) + (z + h * k3));
        z += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
      }
      const double tau_oracle = cfg.sigma0 * zi / dt + cfg.sigma1 * (z - z_start) / dt + cfg.b * w;
      const double tau = lg.step(w, load, dt);
      INFO("case " << k << " step " << i << " w=" << w << " sigma0=" << cfg.sigma0
                   << " sub=" << sub);
      CHECK(lg.z() == Approx(z).epsilon(1e-9).margin(1e-14));
      CHECK(tau == Approx(tau_oracle).epsilon(1e-8).margin(1e-12));
    }
  }
}

TEMPLATE_TEST_CASE("LuGre: bristle bound |z| <= Fs'/sigma0 and the torque bound hold",
                   "[friction][lugre]", float, double) {
  using S = TestType;
  Rng rng(23);
  const int n = dualmotor::test::random_cases(200);
  const double slack = 1.0 + 16.0 * std::numeric_limits<S>::epsilon();
  std::size_t allocs = 0;
  for (int k = 0; k < n; ++k) {
    const auto cfg = random_lugre<S>(rng, false);
    LuGre<S> lg(cfg);
    const double load_max = 1500.0;
    const double w_max = 300.0;
    const double z_max = double(cfg.Fs + cfg.mu_load * S(load_max)) / double(cfg.sigma0);
    lg.reset(S(rng.uniform(-1, 1) * z_max));  // start anywhere inside the invariant set
    const double tau_max = double(lg.max_torque(S(load_max), S(w_max)));
    for (int i = 0; i < 300; ++i) {
      const S w = S(rng.uniform(0, 1) < 0.2 ? 0.0 : random_speed(rng, w_max));
      const S load = S(rng.uniform(-load_max, load_max));
      const S dt = S(std::pow(10.0, rng.uniform(-6, 0)));
      const S tau = counted(allocs, [&] { return lg.step(w, load, dt); });
      INFO("case " << k << " step " << i << " w=" << w << " dt=" << dt << " z=" << lg.z());
      CHECK(std::abs(double(lg.z())) <= z_max * slack);
      CHECK(std::abs(double(tau)) <= tau_max * slack);
      CHECK(std::abs(double(lg.torque(w, load))) <= tau_max * slack);
    }
  }
  CHECK(allocs == 0);
}

TEMPLATE_TEST_CASE("LuGre is passive over periodic motion when sigma1 (Fs-Fc) <= b Fc",
                   "[friction][lugre][energy]", float, double) {
  using S = TestType;
  Rng rng(24);
  const int n = dualmotor::test::random_cases(100);
  std::size_t allocs = 0;
  for (int k = 0; k < n; ++k) {
    const auto cfg = random_lugre<double>(rng, true);
    REQUIRE(cfg.passivity_condition());
    LuGreConfig<S> c;
    c.Fc = S(cfg.Fc);
    c.Fs = S(cfg.Fs);
    c.ws = S(cfg.ws);
    c.delta = S(cfg.delta);
    c.sigma0 = S(cfg.sigma0);
    c.sigma1 = S(cfg.sigma1);
    c.b = S(cfg.b);
    c.mu_load = S(cfg.mu_load);
    LuGre<S> lg(c);
    const double f = rng.uniform(0.2, 5);      // Hz
    const double a1 = rng.uniform(0.01, 50);   // rad/s
    const double a2 = rng.uniform(0, 1) * a1;  // harmonic
    const double ph = rng.uniform(0, 2 * kPi);
    const double load0 = rng.uniform(0, 1000);
    const int per_cycle = rng.integer(20, 400);
    const double dt = 1.0 / (f * per_cycle);
    double energy = 0.0;  // absorbed by the friction, sum tau w dt
    double cycle_start = 0.0;
    const double scale = double(c.Fs) * (a1 + a2) * dt;  // energy scale of one step
    for (int cyc = 0; cyc < 5; ++cyc) {
      for (int i = 0; i < per_cycle; ++i) {
        const double t = (cyc * per_cycle + i + 0.5) * dt;
        const double w = a1 * std::sin(2 * kPi * f * t) + a2 * std::sin(4 * kPi * f * t + ph);
        const double load = load0 * (1.0 + 0.3 * std::sin(2 * kPi * f * t));
        const double tau = double(counted(allocs, [&] { return lg.step(S(w), S(load), S(dt)); }));
        energy += tau * w * dt;
        // Dissipation inequality: absorbed energy >= energy stored in the bristles (z(0) = 0).
        INFO("case " << k << " cycle " << cyc << " i " << i << " energy " << energy << " stored "
                     << double(lg.stored_energy()));
        const double tol = (std::is_same_v<S, float> ? 1e-4 : 1e-10) * scale * (i + 1.0);
        REQUIRE(energy >= double(lg.stored_energy()) - tol);
      }
      // Over each closed cycle the net energy absorbed is non-negative.
      CHECK(energy - cycle_start >= -(std::is_same_v<S, float> ? 1e-3 : 1e-9) * scale * per_cycle);
      cycle_start = energy;
    }
  }
  CHECK(allocs == 0);
}

TEST_CASE("LuGre ignores non-finite inputs and dt <= 0", "[friction][lugre]") {
  LuGre<double> lg;
  lg.step(3.0, 100.0, 0.01);
  const double z = lg.z();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (double bad : {nan, inf, -inf}) {
    CHECK(std::isfinite(lg.step(bad, 100.0, 0.01)));
    CHECK(std::isfinite(lg.step(1.0, bad, 0.01)));
    CHECK(std::isfinite(lg.step(1.0, 100.0, bad)));
  }
  CHECK(std::isfinite(lg.step(1.0, 100.0, 0.0)));
  CHECK(std::isfinite(lg.step(1.0, 100.0, -1.0)));
  CHECK(lg.z() == z);
}

namespace {
struct FitData {
  std::vector<double> w, load, tau;
};
FitData make_fit_data(Rng& rng, const TanhFriction<double>& truth, int n, double noise) {
  FitData d;
  for (int i = 0; i < n; ++i) {
    const double w = rng.uniform(-300, 300);
    const double load = rng.uniform(0, 1000);
    d.w.push_back(w);
    d.load.push_back(load);
    d.tau.push_back(truth.torque(w, load) + (noise > 0 ? rng.normal(0, noise) : 0.0));
  }
  return d;
}
}  // namespace

TEST_CASE("tanh fit recovers known parameters from noiseless data", "[friction][fit]") {
  Rng rng(31);
  const int n = dualmotor::test::random_cases(100);
  for (int k = 0; k < n; ++k) {
    TanhFriction<double> truth;
    randomise(truth, rng);
    truth.c += 0.01;  // keep every parameter clearly non-zero for a relative check
    truth.b += 1e-4;
    truth.d += 1e-5;
    const auto d = make_fit_data(rng, truth, 50 + rng.integer(0, 200), 0.0);
    const auto r = dualmotor::fit_tanh_friction(d.w.data(), d.load.data(), d.tau.data(), d.w.size(),
                                                truth.w_s);
    INFO("case " << k << " b=" << truth.b << " c=" << truth.c << " d=" << truth.d);
    REQUIRE(r.ok);
    CHECK(r.params.b == Approx(truth.b).epsilon(1e-9));
    CHECK(r.params.c == Approx(truth.c).epsilon(1e-9));
    CHECK(r.params.d == Approx(truth.d).epsilon(1e-9));
    CHECK(r.params.w_s == truth.w_s);
    CHECK(r.rms_residual < 1e-12);
  }
}

TEST_CASE("tanh fit: stated 95% confidence intervals cover the truth ~95% of the time",
          "[friction][fit]") {
  // Noise sigma = 0.01 N m (a few % of the torque). 400 independent seeded experiments: the
  // number of intervals b +- 1.96 se that contain the true b is Binomial(400, 0.95), whose
  // 3-sigma range is [367, 393] -> coverage in [0.917, 0.983].
  Rng rng(32);
  TanhFriction<double> truth;
  truth.b = 6e-4;
  truth.c = 0.05;
  truth.d = 2e-4;
  truth.w_s = 1.0;
  const int trials = 400;
  int cover_b = 0, cover_c = 0, cover_d = 0;
  double sum_rms = 0;
  for (int t = 0; t < trials; ++t) {
    const auto d = make_fit_data(rng, truth, 200, 0.01);
    const auto r =
        dualmotor::fit_tanh_friction(d.w.data(), d.load.data(), d.tau.data(), d.w.size(), 1.0);
    REQUIRE(r.ok);
    cover_b += std::abs(r.params.b - truth.b) <= 1.96 * r.std_error_b;
    cover_c += std::abs(r.params.c - truth.c) <= 1.96 * r.std_error_c;
    cover_d += std::abs(r.params.d - truth.d) <= 1.96 * r.std_error_d;
    sum_rms += r.rms_residual;
  }
  CAPTURE(cover_b, cover_c, cover_d);
  CHECK(cover_b >= 367);
  CHECK(cover_b <= 393);
  CHECK(cover_c >= 367);
  CHECK(cover_c <= 393);
  CHECK(cover_d >= 367);
  CHECK(cover_d <= 393);
  // The residual RMS estimates the noise: sqrt((n-3)/n) * sigma on average.
  CHECK(sum_rms / trials == Approx(0.01 * std::sqrt(197.0 / 200.0)).epsilon(0.02));
}

TEST_CASE("tanh fit refuses data that cannot determine the parameters", "[friction][fit]") {
  Rng rng(33);
  TanhFriction<double> truth;
  auto d = make_fit_data(rng, truth, 100, 0.0);
  // All loads equal: c and d are collinear.
  for (auto& l : d.load) l = 150.0;
  for (std::size_t i = 0; i < d.w.size(); ++i) d.tau[i] = truth.torque(d.w[i], d.load[i]);
  CHECK_FALSE(
      dualmotor::fit_tanh_friction(d.w.data(), d.load.data(), d.tau.data(), d.w.size(), 1.0).ok);
  auto e = make_fit_data(rng, truth, 100, 0.0);
  CHECK_FALSE(dualmotor::fit_tanh_friction(e.w.data(), e.load.data(), e.tau.data(), 2, 1.0).ok);
  CHECK_FALSE(
      dualmotor::fit_tanh_friction(e.w.data(), e.load.data(), e.tau.data(), e.w.size(), 0.0).ok);
  e.tau[7] = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(
      dualmotor::fit_tanh_friction(e.w.data(), e.load.data(), e.tau.data(), e.w.size(), 1.0).ok);
  // All speeds zero: tanh(0) = 0, nothing is observable.
  for (auto& w : e.w) w = 0.0;
  for (auto& t : e.tau) t = 0.0;
  CHECK_FALSE(
      dualmotor::fit_tanh_friction(e.w.data(), e.load.data(), e.tau.data(), e.w.size(), 1.0).ok);
}

TEST_CASE("friction property suite, long run", "[friction][.stress]") {
  // The stress label raises DUALMOTOR_TEST_CASES; this case reruns the LuGre-vs-RK4 oracle
  // on many more random profiles (the default suite runs the short version).
  Rng rng(41);
  const int n = dualmotor::test::random_cases(2000) / 100;
  for (int k = 0; k < n; ++k) {
    const auto cfg = random_lugre<double>(rng, false);
    LuGre<double> lg(cfg);
    const double w = random_speed(rng, 300.0);
    const double load = rng.uniform(0, 1500);
    for (int i = 0; i < 400; ++i) lg.step(w, load, 0.004);
    const double settled = lg.step(w, load, 0.004);
    if (std::abs(w) * cfg.sigma0 * 1.6 / (cfg.Fs + cfg.mu_load * load) > 60.0) {
      CHECK(settled == Approx(cfg.stribeck().torque(w, load)).epsilon(1e-10));
    }
  }
}
