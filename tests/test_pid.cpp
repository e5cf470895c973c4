// SPDX-License-Identifier: MIT
// PID against an analytic first-order plant K/(tau s + 1) (integrated exactly between control
// steps): P-only steady-state error 1/(1 + K kp), PI removes it, the discrete PI response
// converges to the closed-form continuous one; anti-windup bounds and recovery; no derivative
// kick on set-point steps; bumpless enable / mode transfer; NaN and overflow handling.
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <cstring>
#include <limits>
#include <type_traits>

#include <dualmotor/control/pid.hpp>

#include "support/alloc_counter.hpp"
#include "support/random.hpp"

using dualmotor::AntiWindup;
using dualmotor::Pid;
using dualmotor::PidConfig;
using dualmotor::PidOutput;
using dualmotor::test::AllocationGuard;
using dualmotor::test::counted;
using dualmotor::test::Rng;

namespace {

// First-order plant tau y' = -y + K u, exact for u held over dt.
struct Plant {
  double K = 2.0, tau = 0.1, y = 0.0;
  void step(double u, double dt) {
    const double b = std::exp(-dt / tau);
    y = b * y + (1 - b) * K * u;
  }
};

// Closed-form continuous unit-step response of the PI loop K(kp s + ki)/(tau s^2 + (1 + K kp) s
// + K ki), by residues at the (distinct) closed-loop poles.
double pi_step_response(double K, double tau, double kp, double ki, double t) {
  using C = std::complex<double>;
  const double a = tau, b = 1 + K * kp, c = K * ki;
  const C disc = std::sqrt(C(b * b - 4 * a * c));
  const C p[2] = {(-b + disc) / (2 * a), (-b - disc) / (2 * a)};
  C y = 1.0;  // N(0)/D(0)
  for (const C& pi : p) {
    const C n = K * kp * pi + K * ki;
    const C dd = 2 * a * pi + b;
    y += n / (pi * dd) * std::exp(pi * t);
  }
  return y.real();
}

}  // namespace

TEMPLATE_TEST_CASE("P-only leaves e = r/(1 + K kp); PI removes it", "[pid][closed-loop]", float,
                   double) {
  using S = TestType;
  const double tol = std::is_same_v<S, float> ? 1e-5 : 1e-10;
  std::size_t allocs = 0;
  for (double fs : {250.0, 1000.0}) {
    for (double kp : {0.5, 1.0, 3.0}) {
      const double dt = 1.0 / fs;
      PidConfig<S> c;
      c.kp = S(kp);
      c.ki = S(0);
      c.output_min = S(-100);
      c.output_max = S(100);
      Pid<S> pid(c);
      Plant plant;
      const double r = 1.0;
      for (int k = 0; k < static_cast<int>(5 * fs); ++k) {
        const auto out = counted(allocs, [&] { return pid.step(S(r), S(plant.y), S(0), S(dt)); });
        plant.step(double(out.output), dt);
      }
      const double expected = r / (1 + plant.K * kp);
      INFO("fs " << fs << " kp " << kp << " error " << r - plant.y << " expected " << expected);
      CHECK(r - plant.y == Approx(expected).margin(tol));

      c.ki = S(5.0);
      Pid<S> pi(c);
      plant.y = 0;
      for (int k = 0; k < static_cast<int>(20 * fs); ++k) {
        const auto out = counted(allocs, [&] { return pi.step(S(r), S(plant.y), S(0), S(dt)); });
        plant.step(double(out.output), dt);
      }
      CHECK(std::abs(r - plant.y) < tol);
    }
  }
  CHECK(allocs == 0);
}

TEST_CASE("discrete PI response converges to the continuous closed form", "[pid][closed-loop]") {
  // Error is first order in dt (the sample-and-hold delay): it must shrink about 4x from
  // 250 Hz to 1 kHz and 4x again to 4 kHz, and be small at 1 kHz.
  const double K = 2.0, tau = 0.1, kp = 1.5, ki = 60.0;  // distinct complex poles
  double err[3];
  const double rates[3] = {250.0, 1000.0, 4000.0};
  for (int j = 0; j < 3; ++j) {
    const double dt = 1.0 / rates[j];
    PidConfig<double> c;
    c.kp = kp;
    c.ki = ki;
    c.output_min = -1e6;
    c.output_max = 1e6;
    Pid<double> pid(c);
    Plant plant;
    plant.K = K;
    plant.tau = tau;
    double max_err = 0;
    const int n = static_cast<int>(1.0 / dt);
    for (int k = 0; k < n; ++k) {
      const auto out = pid.step(1.0, plant.y, 0.0, dt);
      plant.step(out.output, dt);
      max_err =
          std::max(max_err, std::abs(plant.y - pi_step_response(K, tau, kp, ki, (k + 1) * dt)));
    }
    err[j] = max_err;
  }
  INFO("max |y - y_continuous|: 250 Hz " << err[0] << ", 1 kHz " << err[1] << ", 4 kHz " << err[2]);
  CHECK(err[1] < 0.02);
  CHECK(err[1] < 0.35 * err[0]);
  CHECK(err[2] < 0.35 * err[1]);
}

TEMPLATE_TEST_CASE("anti-windup keeps the integrator within the limits and recovers fast",
                   "[pid][antiwindup]", float, double) {
  using S = TestType;
  std::size_t allocs = 0;
  for (double fs : {250.0, 1000.0}) {
    const double dt = 1.0 / fs;
    double recovery[3] = {0, 0, 0};
    double max_abs_i[3] = {0, 0, 0};
    for (int mode = 0; mode < 3; ++mode) {
      PidConfig<S> c;
      c.kp = S(2);
      c.ki = S(4);
      c.output_min = S(-1);
      c.output_max = S(1);
      c.anti_windup = static_cast<AntiWindup>(mode);
      c.kb = S(4);
      REQUIRE(c.validate().ok());
      Pid<S> pid(c);
      Plant plant;
      plant.K = 1.0;
      plant.tau = 0.5;
      // 5 s with an unreachable set-point (y can reach at most K u_max = 1), then 0.5.
      double t_last_out = 0;
      const int n1 = static_cast<int>(5 * fs), n2 = static_cast<int>(30 * fs);
      for (int k = 0; k < n1 + n2; ++k) {
        const double r = k < n1 ? 2.0 : 0.5;
        const auto out = counted(allocs, [&] { return pid.step(S(r), S(plant.y), S(0), S(dt)); });
        plant.step(double(out.output), dt);
        max_abs_i[mode] = std::max(max_abs_i[mode], std::abs(double(pid.integral())));
        if (k >= n1 && std::abs(plant.y - 0.5) > 0.02) t_last_out = (k - n1 + 1) * dt;
      }
      recovery[mode] = t_last_out;
    }
    INFO("fs " << fs << " recovery [s]: none " << recovery[0] << ", clamping " << recovery[1]
               << ", back-calculation " << recovery[2] << "; max |I|: " << max_abs_i[0] << ", "
               << max_abs_i[1] << ", " << max_abs_i[2]);
    CHECK(max_abs_i[0] > 5.0);  // without anti-windup the integrator winds up (the test bites)
    CHECK(max_abs_i[1] <= 1.0);
    CHECK(max_abs_i[2] <= 1.0);
    CHECK(recovery[1] < 0.3 * recovery[0]);
    CHECK(recovery[2] < 0.3 * recovery[0]);
    CHECK(recovery[1] < 2.5);  // a few plant time constants
    CHECK(recovery[2] < 2.5);
  }
  CHECK(allocs == 0);
}

TEMPLATE_TEST_CASE("derivative on the measurement: no kick on a set-point step",
                   "[pid][derivative]", float, double) {
  using S = TestType;
  for (double fs : {250.0, 1000.0}) {
    const double dt = 1.0 / fs;
    PidConfig<S> c;
    c.kp = S(0.7);
    c.ki = S(3);
    c.kd = S(0.2);
    c.derivative_time_constant = S(0.005);
    c.output_min = S(-100);
    c.output_max = S(100);
    Pid<S> pid(c);
    const S y = S(0.3);
    PidOutput<S> before;
    for (int k = 0; k < 10; ++k) before = pid.step(S(0.3), y, S(0), S(dt));
    const auto after = pid.step(S(1.3), y, S(0), S(dt));  // set-point +1
    INFO("fs " << fs << " d " << after.d << " du " << after.output - before.output);
    CHECK(after.d == S(0));
    // Only P and one integration step respond: du = kp * 1 + ki * 1 * dt.
    CHECK(double(after.output - before.output) ==
          Approx(0.7 + 3 * dt).epsilon(std::is_same_v<S, float> ? 1e-5 : 1e-12));
    // A measurement step does act through D (sign: opposes the rise).
    const auto kick = pid.step(S(1.3), S(0.4), S(0), S(dt));
    CHECK(kick.d < S(0));
  }
}

TEST_CASE("bumpless enable and mode transfer: output continuous at the switch", "[pid][bumpless]") {
  Rng rng(201);
  const int n = dualmotor::test::random_cases(200);
  std::size_t allocs = 0;
  for (int k = 0; k < n; ++k) {
    const double fs = k % 2 ? 250.0 : 1000.0;
    const double dt = 1.0 / fs;
    PidConfig<double> c;
    c.kp = rng.uniform(0, 5);
    c.ki = rng.uniform(0, 20);
    c.kd = rng.uniform(0, 0.1);
    c.derivative_time_constant = rng.uniform(0, 0.02);
    c.output_min = -10;
    c.output_max = 10;
    c.anti_windup = static_cast<AntiWindup>(rng.integer(0, 2));
    Pid<double> pid(c);
    // Some history, then an external (manual) output u_manual is active.
    for (int i = 0; i < 20; ++i) pid.step(rng.uniform(-1, 1), rng.uniform(-1, 1), 0.0, dt);
    const double u_manual = rng.uniform(-9, 9);
    const double r = rng.uniform(-2, 2), y = rng.uniform(-2, 2), ff = rng.uniform(-1, 1);
    const bool transfer = rng.uniform(0, 1) < 0.5;
    if (transfer) {
      pid.reset_to(u_manual, y);
    } else {
      pid.enable(u_manual);
    }
    const auto first = counted(allocs, [&] { return pid.step(r, y, ff, dt); });
    INFO("case " << k << " u_manual " << u_manual << " got " << first.output << " kp " << c.kp
                 << " transfer " << transfer);
    CHECK(std::abs(first.output - u_manual) <= 1e-12);
    // The next step moves by what the loop itself produces (no jump): |du| <= ki |e| dt for a
    // constant set-point and measurement.
    const auto second = counted(allocs, [&] { return pid.step(r, y, ff, dt); });
    CHECK(std::abs(second.output - first.output) <= c.ki * std::abs(r - y) * dt + 1e-12);
  }
  CHECK(allocs == 0);

  // reset() restarts from ff + kp e.
  PidConfig<double> c;
  c.kp = 2.0;
  c.ki = 1.0;
  c.output_min = -10;
  c.output_max = 10;
  Pid<double> pid(c);
  for (int i = 0; i < 100; ++i) pid.step(1.0, 0.0, 0.0, 0.004);
  CHECK(pid.integral() > 0.3);
  pid.reset();
  CHECK(pid.integral() == 0.0);
  const auto o = pid.step(1.0, 0.5, 0.25, 0.004);
  CHECK(o.output == Approx(0.25 + 2.0 * 0.5 + 1.0 * 0.5 * 0.004).epsilon(1e-14));
}

TEMPLATE_TEST_CASE("NaN and overflow never poison the PID state", "[pid][robustness]", float,
                   double) {
  using S = TestType;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  PidConfig<S> c;
  c.kp = S(1);
  c.ki = S(2);
  c.kd = S(0.05);
  c.output_min = S(-5);
  c.output_max = S(5);
  Pid<S> pid(c);
  PidOutput<S> last;
  for (int i = 0; i < 50; ++i) last = pid.step(S(1), S(0.2), S(0), S(0.004));
  const S i_before = pid.integral();
  for (S bad : {nan, inf, -inf}) {
    const PidOutput<S> outs[4] = {
        pid.step(bad, S(0.2), S(0), S(0.004)), pid.step(S(1), bad, S(0), S(0.004)),
        pid.step(S(1), S(0.2), bad, S(0.004)), pid.step(S(1), S(0.2), S(0), bad)};
    for (const auto& o : outs) {
      CHECK(o.input_rejected);
      CHECK(o.output == last.output);  // the last finite output, flagged
    }
  }
  CHECK(pid.step(S(1), S(0.2), S(0), S(0)).input_rejected);
  CHECK(pid.integral() == i_before);
  // Valid input continues exactly as if the bad samples had not happened.
  Pid<S> ref(c);
  for (int i = 0; i < 51; ++i) ref.step(S(1), S(0.2), S(0), S(0.004));
  const auto resumed = pid.step(S(1), S(0.2), S(0), S(0.004));
  CHECK_FALSE(resumed.input_rejected);
  CHECK(resumed.output == ref.last().output);

  // Random finite-but-huge and non-finite inputs: output always finite and within limits.
  Rng rng(202);
  const int n = dualmotor::test::random_cases(5000);
  std::size_t allocs = 0;
  for (int mode = 0; mode < 3; ++mode) {
    c.anti_windup = static_cast<AntiWindup>(mode);
    Pid<S> p(c);
    for (int k = 0; k < n; ++k) {
      auto pick = [&]() -> S {
        switch (rng.integer(0, 5)) {
          case 0:
            return nan;
          case 1:
            return rng.uniform(0, 1) < 0.5 ? inf : -inf;
          case 2:
            return S(rng.uniform(-1, 1)) * std::numeric_limits<S>::max();
          default:
            return S(rng.uniform(-10, 10));
        }
      };
      const S r = pick(), y = pick(), ff = pick();
      const S dt = rng.uniform(0, 1) < 0.9 ? S(0.004) : pick();
      const auto o = counted(allocs, [&] { return p.step(r, y, ff, dt); });
      INFO("mode " << mode << " r " << r << " y " << y << " ff " << ff << " dt " << dt);
      REQUIRE(std::isfinite(double(o.output)));
      REQUIRE(o.output >= c.output_min);
      REQUIRE(o.output <= c.output_max);
      REQUIRE(std::isfinite(double(p.integral())));
    }
  }
  CHECK(allocs == 0);
}

TEST_CASE("PID validation names the field and the range", "[pid][validation]") {
  PidConfig<double> c;
  CHECK(c.validate().ok());
  c.output_min = 1.0;
  c.output_max = 1.0;
  auto v = c.validate();
  REQUIRE(v.size() == 1);
  CHECK(std::strcmp(v[0].field, "output_max") == 0);
  CHECK(v[0].lo == 1.0);
  c = PidConfig<double>{};
  c.kp = -1;
  c.ki = std::nan("");
  c.kb = 0.0;
  v = c.validate();
  REQUIRE(v.size() == 3);
  CHECK(std::strcmp(v[0].field, "kp") == 0);
  CHECK(std::strcmp(v[1].field, "ki") == 0);
  CHECK(std::strcmp(v[2].field, "kb") == 0);
  c = PidConfig<double>{};
  c.output_max = std::numeric_limits<double>::infinity();
  v = c.validate();
  REQUIRE(v.size() == 1);
  CHECK(std::strcmp(v[0].field, "output_max") == 0);
  char buf[256];
  v.format(buf, sizeof buf);
  CHECK(std::string(buf).find("pid.output_max") != std::string::npos);
}
