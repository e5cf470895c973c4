// SPDX-License-Identifier: MIT
// The actuator model against independent derivations: energy, dissipation, power balance,
// nullspace, reduced models, capabilities from the paper's Table "specs", validation messages.
#include <catch2/catch.hpp>
#include <cstring>
#include <string>

#include <dualmotor/dualmotor.hpp>

#include "support/alloc_counter.hpp"
#include "support/random.hpp"

using dualmotor::ActuatorParams;
using dualmotor::Dynamics;
using dualmotor::DynamicsInput;
using dualmotor::Kinematics;
using dualmotor::test::Rng;

namespace {

// Tolerance per scalar type, relative.
template <typename S>
constexpr double kRel = std::is_same_v<S, float> ? 2e-4 : 1e-11;

// A random but physically valid parameter set (ratios and inertias over decades).
template <typename S>
ActuatorParams<S> random_params(Rng& rng) {
  auto p = dualmotor::prototype_params<S>();
  p.R1 = S(rng.uniform(50, 2000));
  p.R2 = S(rng.uniform(1, 40));
  p.r = S(rng.uniform(0.01, 0.2));
  p.output_mass = S(rng.uniform(0.1, 200));
  p.b0 = S(rng.uniform(0, 5));
  p.em1.inertia = S(rng.uniform(1e-6, 1e-3));
  p.em2.inertia = S(rng.uniform(1e-6, 1e-3));
  p.em1.damping = S(rng.uniform(0, 1e-3));
  p.em2.damping = S(rng.uniform(0, 1e-3));
  return p;
}

}  // namespace

TEMPLATE_TEST_CASE("kinetic energy 1/2 q'Hq equals the bodies' energies", "[model][energy]", float,
                   double) {
  using S = TestType;
  Rng rng(1);
  const int n = dualmotor::test::random_cases(500);
  for (int k = 0; k < n; ++k) {
    const auto p = random_params<S>(rng);
    const Dynamics<S> dyn(p);
    const typename Dynamics<S>::Vec2 q(S(rng.uniform(-1, 1)), S(rng.uniform(-500, 500)));
    // Oracle: each body separately, w2 from the kinematics solved by hand.
    const double v0 = q(0), w1 = q(1);
    const double w2 = double(p.R2) * (v0 / double(p.r) - w1 / double(p.R1));
    const double expected = 0.5 * double(p.output_mass) * v0 * v0 +
                            0.5 * double(p.em1.inertia) * w1 * w1 +
                            0.5 * double(p.em2.inertia) * w2 * w2;
    INFO("case " << k << " v0=" << v0 << " w1=" << w1);
    CHECK(double(dyn.kinetic_energy(q)) == Approx(expected).epsilon(kRel<S>).margin(1e-12));
  }
}

TEMPLATE_TEST_CASE("D is symmetric and 1/2 q'Dq equals the sum of 1/2 b w^2", "[model][damping]",
                   float, double) {
  using S = TestType;
  Rng rng(2);
  const int n = dualmotor::test::random_cases(500);
  for (int k = 0; k < n; ++k) {
    const auto p = random_params<S>(rng);
    const Dynamics<S> dyn(p);
    CHECK(dyn.D()(0, 1) == dyn.D()(1, 0));
    CHECK(dyn.H()(0, 1) == dyn.H()(1, 0));
    // The corrected lower-left entry: -R2^2 b2 / (R1 r), not the printed -R2^2 I2 / (R1 r).
    const double expected_ll =
        -double(p.R2) * double(p.R2) * double(p.em2.damping) / (double(p.R1) * double(p.r));
    CHECK(double(dyn.D()(1, 0)) == Approx(expected_ll).epsilon(kRel<S>).margin(1e-15));
    const typename Dynamics<S>::Vec2 q(S(rng.uniform(-1, 1)), S(rng.uniform(-500, 500)));
    const double v0 = q(0), w1 = q(1);
    const double w2 = double(p.R2) * (v0 / double(p.r) - w1 / double(p.R1));
    const double expected = 0.5 * (double(p.b0) * v0 * v0 + double(p.em1.damping) * w1 * w1 +
                                   double(p.em2.damping) * w2 * w2);
    CHECK(double(dyn.rayleigh(q)) == Approx(expected).epsilon(kRel<S> * 10).margin(1e-12));
  }
}

TEMPLATE_TEST_CASE("power balance: input power = dKE/dt + dissipated power", "[model][power]",
                   float, double) {
  using S = TestType;
  Rng rng(3);
  const int n = dualmotor::test::random_cases(500);
  for (int k = 0; k < n; ++k) {
    const auto p = random_params<S>(rng);
    const Dynamics<S> dyn(p);
    const typename Dynamics<S>::Vec2 q(S(rng.uniform(-1, 1)), S(rng.uniform(-500, 500)));
    DynamicsInput<S> in;
    in.tau1 = S(rng.uniform(-0.5, 0.5));
    in.tau2 = S(rng.uniform(-2, 2));
    in.tau_brake = S(rng.uniform(0, 3));
    in.force = S(rng.uniform(0, 1500));
    const auto qd = dyn.derivative(q, in);
    // Oracle: the power each input delivers to its own body, with w2 from the kinematics.
    const double v0 = q(0), w1 = q(1), w2 = double(dyn.w2(q));
    const double brake = -double(in.tau_brake) * (w2 > 0 ? 1.0 : (w2 < 0 ? -1.0 : 0.0));
    const double p_in =
        double(in.tau1) * w1 + (double(in.tau2) + brake) * w2 - double(in.force) * v0;
    const double dke = double(q.dot(dyn.H() * qd));  // d/dt (1/2 q'Hq) = q'H q'
    const double p_diss = 2.0 * double(dyn.rayleigh(q));
    const double scale = std::abs(p_in) + std::abs(dke) + std::abs(p_diss) + 1e-9;
    INFO("case " << k << ": P_in=" << p_in << " dKE=" << dke << " P_diss=" << p_diss);
    CHECK(std::abs(p_in - dke - p_diss) / scale < (std::is_same_v<S, float> ? 2e-3 : 1e-9));
  }
}

TEMPLATE_TEST_CASE("derivative matches the Euler-Lagrange equations by finite differences",
                   "[model][lagrange]", double) {
  // Independent check: d/dt(dT/dq') = Q - dR/dq' with T, R written as scalar functions and
  // differentiated numerically (central differences), solved for q'' with a 2x2 Cramer rule.
  using S = TestType;
  Rng rng(4);
  for (int k = 0; k < 200; ++k) {
    const auto p = random_params<S>(rng);
    const Dynamics<S> dyn(p);
    const double v0 = rng.uniform(-1, 1), w1 = rng.uniform(-300, 300);
    const double tau1 = rng.uniform(-0.3, 0.3), tau2 = rng.uniform(-2, 2), F = rng.uniform(0, 900);
    auto w2f = [&](double a, double b) { return p.R2 * (a / p.r - b / p.R1); };
    auto T = [&](double a, double b) {
      const double w2 = w2f(a, b);
      return 0.5 * (p.output_mass * a * a + p.em1.inertia * b * b + p.em2.inertia * w2 * w2);
    };
    auto R = [&](double a, double b) {
      const double w2 = w2f(a, b);
      return 0.5 * (p.b0 * a * a + p.em1.damping * b * b + p.em2.damping * w2 * w2);
    };
    auto Pw = [&](double a, double b) { return tau1 * b + tau2 * w2f(a, b) - F * a; };
    // T and R are quadratic and P linear in the speeds, so central differences are exact for
    // any step; a large step keeps round-off small.
    const double h = 1.0;
    auto d2 = [&](int i, int j) {
      auto f = [&](double da, double db) { return T(v0 + da, w1 + db); };
      const double hi = i == 0 ? h : 0, hj = j == 0 ? h : 0, gi = i == 1 ? h : 0,
                   gj = j == 1 ? h : 0;
      return (f(hi + hj, gi + gj) - f(hi - hj, gi - gj) - f(-hi + hj, -gi + gj) +
              f(-hi - hj, -gi - gj)) /
             (4 * h * h);
    };
    auto grad = [&](auto fn, int i) {
      const double da = i == 0 ? h : 0, db = i == 1 ? h : 0;
      return (fn(v0 + da, w1 + db) - fn(v0 - da, w1 - db)) / (2 * h);
    };
    const double M00 = d2(0, 0), M01 = d2(0, 1), M11 = d2(1, 1);
    const double Q0 = grad(Pw, 0) - grad(R, 0), Q1 = grad(Pw, 1) - grad(R, 1);
    const double det = M00 * M11 - M01 * M01;
    const double a0 = (Q0 * M11 - M01 * Q1) / det, a1 = (M00 * Q1 - M01 * Q0) / det;
    DynamicsInput<S> in;
    in.tau1 = tau1;
    in.tau2 = tau2;
    in.force = F;
    const auto qd = dyn.derivative(typename Dynamics<S>::Vec2(v0, w1), in);
    CHECK(qd(0) == Approx(a0).epsilon(1e-5).margin(1e-8));
    CHECK(qd(1) == Approx(a1).epsilon(1e-5).margin(1e-5));
  }
}

TEMPLATE_TEST_CASE("nullspace motion leaves the output speed unchanged", "[model][nullspace]",
                   float, double) {
  using S = TestType;
  Rng rng(5);
  const int n = dualmotor::test::random_cases(1000);
  for (int k = 0; k < n; ++k) {
    const auto p = random_params<S>(rng);
    const Kinematics<S> kin(p);
    const S w1 = S(rng.uniform(-500, 500)), w2 = S(rng.uniform(-300, 300));
    const S s = S(rng.uniform(-2, 2));
    S d1, d2;
    kin.nullspace(d1, d2);
    const double v_before = double(kin.output_speed(w1, w2));
    const double v_after = double(kin.output_speed(w1 + s * d1, w2 + s * d2));
    const double scale = std::abs(double(p.r) * double(s)) + std::abs(v_before) + 1e-6;
    CHECK(std::abs(v_after - v_before) / scale < kRel<S> * 20);
    // Round trips: each motor speed recovered from the other and the output.
    const S v0 = kin.output_speed(w1, w2);
    CHECK(double(kin.w2_from(v0, w1)) == Approx(double(w2)).epsilon(kRel<S> * 100).margin(1e-3));
    CHECK(double(kin.w1_from(v0, w2)) == Approx(double(w1)).epsilon(kRel<S> * 100).margin(1e-2));
    // An EM2 offset produced through the nullspace keeps v0.
    S a, b;
    const S off = S(rng.uniform(-50, 50));
    kin.with_nullspace_offset(v0, off, a, b);
    CHECK(double(kin.output_speed(a, b)) ==
          Approx(double(v0)).epsilon(kRel<S> * 100).margin(kRel<S> * 10));
  }
}

TEST_CASE("HF model equals the full model with the w2 = 0 constraint", "[model][reduced]") {
  // With the brake locked the sun gear is a constraint w2 = 0 (w1 = R1 v0 / r). Solve the full
  // model with a Lagrange multiplier for that constraint; the result must equal the HF model.
  Rng rng(6);
  for (int k = 0; k < 300; ++k) {
    auto p = random_params<double>(rng);
    const Dynamics<double> dyn(p);
    const double v0 = rng.uniform(-0.1, 0.1);
    const double w1 = p.R1 * v0 / p.r;
    const double tau1 = rng.uniform(-0.4, 0.4), F = rng.uniform(0, 2000);
    // Constraint: c q' = 0 with c = (R2/r, -R2/R1) (w2' = 0). [H c'; c 0][q''; -l] = [Bu - Dq; 0].
    Eigen::Matrix3d K = Eigen::Matrix3d::Zero();
    K.topLeftCorner<2, 2>() = dyn.H();
    const Eigen::Vector2d c(p.R2 / p.r, -p.R2 / p.R1);
    K.block<2, 1>(0, 2) = c;
    K.block<1, 2>(2, 0) = c.transpose();
    const Eigen::Vector2d q(v0, w1);
    const Eigen::Vector3d u(tau1, 0.0, F);
    Eigen::Vector3d rhs;
    rhs.head<2>() = dyn.B() * u - dyn.D() * q;
    rhs(2) = 0.0;
    const Eigen::Vector3d sol = K.partialPivLu().solve(rhs);
    CHECK(dyn.hf_acceleration(v0, tau1, F) == Approx(sol(0)).epsilon(1e-9).margin(1e-12));
    CHECK(sol(1) == Approx(p.R1 / p.r * sol(0)).epsilon(1e-9).margin(1e-9));
  }
}

TEST_CASE("HS model is the full model's limit for R1 >> R2", "[model][reduced]") {
  Rng rng(7);
  for (int k = 0; k < 200; ++k) {
    auto p = random_params<double>(rng);
    const double v0 = rng.uniform(-0.6, 0.6), w1 = rng.uniform(-100, 100);
    const double tau2 = rng.uniform(-2, 2), tauB = rng.uniform(0, 1), F = rng.uniform(0, 900);
    double err[3];
    double scale = 1.0;  // round-off floor scales with the accelerations involved
    int i = 0;
    for (double R1 : {1e3, 1e5, 1e7}) {
      p.R1 = R1;
      p.em1.gearbox_ratio = 1;
      const Dynamics<double> dyn(p);
      DynamicsInput<double> in;
      in.tau2 = tau2;
      in.tau_brake = tauB;
      in.force = F;
      const Eigen::Vector2d q(v0, w1);
      const double full = dyn.derivative(q, in)(0);
      const double hs = dyn.hs_acceleration(v0, dyn.w2(q), tau2, tauB, F);
      err[i++] = std::abs(full - hs);  // [m/s^2]
      scale = std::max(scale, std::abs(hs));
    }
    // Asymptotically the coupling terms vanish like 1/R1: 100 times larger R1, about 100 times
    // smaller error (down to the round-off of the ill-conditioned H, ~1e-8 m/s^2).
    INFO("errors " << err[0] << " " << err[1] << " " << err[2] << " m/s^2");
    CHECK(err[2] <= 0.05 * err[1] + 1e-8 * scale);
    CHECK(err[2] <= err[0]);
    CHECK(err[2] < 1e-4);
  }
}

TEST_CASE("prototype capabilities reproduce the paper's Table specs", "[model][capabilities]") {
  const auto p = dualmotor::prototype_params<double>();
  REQUIRE(p.validate().ok());
  const auto c = dualmotor::capabilities(p);
  const double kgf = 9.80665;
  // Within the rounding of the printed figures.
  CHECK(std::abs(c.hf_max_force / kgf - 318) <= 0.5);
  CHECK(std::abs(c.hf_loaded_speed - 0.05) <= 0.005);
  CHECK(std::abs(c.hf_reflected_inertia - 3427) <= 0.5);
  CHECK(std::abs(c.hs_nominal_force / kgf - 59) <= 0.5);
  CHECK(std::abs(c.hs_peak_force / kgf - 100) <= 0.5);
  CHECK(std::abs(c.hs_nominal_speed - 0.55) <= 0.005);
  CHECK(std::abs(c.hs_peak_speed - 0.34) <= 0.005);
  CHECK(std::abs(c.hs_reflected_inertia - 5.1) <= 0.05);
  // HF mode is only as strong as the brake holding EM2's line: its static capacity must carry
  // the HF force (the static force map F r = R2 tau_B at w2 = 0).
  CHECK(p.brake.max_torque * p.brake.static_ratio * p.R2 / p.r >= c.hf_max_force);
  // The requirement of paper §II: transfer 272 kg at 0.04 m/s is within the HF peak capability.
  CHECK(c.hf_max_force >= 272 * kgf);
  const double w1_at_272 = p.em1.max_speed_at(272 * kgf * p.r / p.R1);
  CHECK(w1_at_272 * p.r / p.R1 >= 0.04);
}

TEST_CASE("capabilities follow the parameters, not stored figures", "[model][capabilities]") {
  auto p = dualmotor::prototype_params<double>();
  const auto base = dualmotor::capabilities(p);
  p.r *= 2.0;  // doubling the drum radius halves forces and doubles speeds
  const auto c = dualmotor::capabilities(p);
  CHECK(c.hf_max_force == Approx(base.hf_max_force / 2));
  CHECK(c.hs_nominal_speed == Approx(base.hs_nominal_speed * 2));
  CHECK(c.hs_reflected_inertia == Approx(base.hs_reflected_inertia / 4));
}

TEST_CASE("invalid parameters produce messages naming field, value and range",
          "[model][validation]") {
  auto p = dualmotor::prototype_params<double>();
  p.R2 = -18;
  p.r = std::numeric_limits<double>::quiet_NaN();
  p.em1.peak_torque = 0.01;  // below continuous_torque
  p.brake.static_ratio = 0.5;
  const dualmotor::Validation v = p.validate();
  REQUIRE_FALSE(v.ok());
  REQUIRE(v.size() == 4);
  char buf[2048];
  v.format(buf, sizeof buf);
  const std::string msg(buf);
  INFO(msg);
  CHECK(msg.find("actuator.R2 = -18 is outside the valid range (0, 10000]") != std::string::npos);
  CHECK(msg.find("actuator.r = nan") != std::string::npos);
  CHECK(msg.find("actuator.em1.peak_torque = 0.01 is outside the valid range [0.151, 1000]") !=
        std::string::npos);
  CHECK(msg.find("must be >= continuous_torque") != std::string::npos);
  CHECK(msg.find("actuator.brake.static_ratio = 0.5 is outside the valid range [1, 3]") !=
        std::string::npos);
  // The formatter never overruns a small buffer and reports the length needed.
  char small[16];
  const int need = v.format(small, sizeof small);
  CHECK(need == static_cast<int>(msg.size()));
  CHECK(std::strlen(small) < sizeof small);
}

TEST_CASE("model evaluation does not allocate", "[model][rt]") {
  const auto p = dualmotor::prototype_params<double>();
  const Dynamics<double> dyn(p, 2.0);
  DynamicsInput<double> in;
  in.tau2 = 1.0;
  Eigen::Vector2d q(0.1, 3.0);
  dualmotor::test::AllocationGuard guard;
  for (int k = 0; k < 1000; ++k) {
    q += 1e-4 * dyn.derivative(q, in);
  }
  const auto v = p.validate();
  CHECK(guard.count() == 0);
  CHECK(v.ok());
  CHECK(std::isfinite(q(0)));
}
