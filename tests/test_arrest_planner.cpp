// SPDX-License-Identifier: MIT
// ArrestPlanner (issue #14): the closed-form stopping distance against a fine-step numerical
// integration of M du/dt = m g - F(t) with the brake's lagged force built independently (brake
// slewing after its dead time, EM2 filling the gap), the lowest sufficient deceleration, the
// kCannotKeepBudget verdict, closed-loop re-planning through a servo brake model, and the
// feasibility / largest-mass helpers.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include <dualmotor/control/arrest_planner.hpp>
#include <dualmotor/control/safety.hpp>

#include "support/alloc_counter.hpp"
#include "support/random.hpp"

using dualmotor::ArrestFeasibility;
using dualmotor::ArrestPlan;
using dualmotor::ArrestPlanner;
using dualmotor::ArrestPlannerConfig;
using dualmotor::ArrestPlannerInput;
using dualmotor::ArrestStatus;
using dualmotor::ForceProfile;
using dualmotor::StopPrediction;
using dualmotor::test::Rng;

namespace {

/// Independent oracle: integrates the fall with a fine fixed step. The brake force holds `fb0`
/// for `hold` seconds, then slews at `rate` towards min(target, fb_max); EM2 adds
/// clamp(target - brake, 0, f2). Returns the height lost until the speed reaches zero (+inf if
/// not within `t_max`).
double oracle_distance(double u0, double mp, double moving, double g, double fb_max, double f2,
                       double rate, double fb0, double hold, double target, double t_max = 20.0,
                       double h = 2e-5) {
  if (u0 <= 0) return 0.0;
  const double M = mp + moving;
  const double W = mp * g;
  const double brake_target = std::fmin(target, fb_max);
  auto force = [&](double t) {
    double b = fb0;
    if (t > hold) {
      const double move = rate * (t - hold);
      b = brake_target > fb0 ? std::fmin(brake_target, fb0 + move)
                             : std::fmax(brake_target, fb0 - move);
    }
    const double e = std::fmin(std::fmax(target - b, 0.0), f2);
    return b + e;
  };
  double u = u0, s = 0.0, t = 0.0;
  while (t < t_max) {
    // RK4 on (u, s): u' = (W - F(t))/M, s' = u.
    const double k1 = (W - force(t)) / M;
    const double k2 = (W - force(t + 0.5 * h)) / M;
    const double k4 = (W - force(t + h)) / M;
    const double du = h * (k1 + 4.0 * k2 + k4) / 6.0;
    const double un = u + du;
    if (un <= 0.0) {
      // Stop inside this step: quadratic in the step with the local deceleration.
      const double frac = u / (u - un);
      s += u * frac * h * 0.5;
      return s;
    }
    s += h * (u + 4.0 * (u + 0.5 * h * (k1 + k2) * 0.5) + un) / 6.0;
    u = un;
    t += h;
  }
  return std::numeric_limits<double>::infinity();
}

template <typename S>
double tol_abs() {
  return std::is_same<S, float>::value ? 5e-4 : 1e-4;
}

template <typename S>
ArrestPlannerConfig<S> random_config(Rng& rng) {
  ArrestPlannerConfig<S> c;
  c.brake_torque_max = S(rng.uniform(3.0, 9.0));
  c.em2_peak_torque = S(rng.uniform(0.0, 3.0));
  c.servo_speed = S(rng.uniform(3.0, 15.0));
  c.servo_delay = S(rng.uniform(0.0, 0.08));
  c.clearance_angle = S(rng.uniform(0.0, 0.5));
  c.moving_mass = S(rng.uniform(0.0, 8.0));
  c.mass_margin = S(rng.uniform(0.0, 0.1));
  return c;
}

}  // namespace

TEMPLATE_TEST_CASE("predict_stop matches a fine-step integration of the lagged force",
                   "[arrest][oracle]", float, double) {
  using S = TestType;
  Rng rng(1401u);
  const int n = dualmotor::test::random_cases(300);
  int stopped = 0;
  for (int i = 0; i < n; ++i) {
    const ArrestPlannerConfig<S> c = random_config<S>(rng);
    const ArrestPlanner<S> planner(c);
    const S mass = S(rng.uniform(30.0, 180.0));
    const S mp = mass * (S(1) + c.mass_margin);
    const S u = S(rng.uniform(0.0, 1.5));
    const S fb0 = S(rng.uniform(0.0, 1.0)) * c.brake_force_max();
    const S hold = S(rng.uniform(0.0, 0.12));
    const S a = S(rng.uniform(-0.5, 5.0));
    const ForceProfile<S> p = planner.profile(a, mp, fb0, hold);
    const StopPrediction<S> got = dualmotor::predict_stop(u, mp * c.g, mp + c.moving_mass, p);
    const double target = static_cast<double>(mp * c.g + (mp + c.moving_mass) * a);
    const double want = oracle_distance(
        static_cast<double>(u), static_cast<double>(mp), static_cast<double>(c.moving_mass),
        static_cast<double>(c.g), static_cast<double>(c.brake_force_max()),
        static_cast<double>(c.em2_force_max()), static_cast<double>(c.force_rate()),
        static_cast<double>(fb0), static_cast<double>(hold), target);
    INFO("case " << i << ": u " << u << " mass " << mp << " fb0 " << fb0 << " hold " << hold
                 << " a " << a << " predicted " << got.distance << " oracle " << want);
    if (!std::isfinite(want) || want > 50.0) {
      // The oracle ran out of time: the prediction must say the same or be very long.
      CHECK((!got.stops || got.time > S(19.9)));
      continue;
    }
    ++stopped;
    REQUIRE(got.stops);
    CHECK(std::abs(static_cast<double>(got.distance) - want) <= tol_abs<S>() + 2e-4 * want);
  }
  CHECK(stopped > n / 2);
}

TEMPLATE_TEST_CASE(
    "a profile without a ramp (rate 0, NaN or negative) never counts on its final force",
    "[arrest][oracle]", float, double) {
  // Oracle: constant force after the dead time, so the stop is the closed form
  // s = u t_h - d t_h^2 / 2 + (u - d t_h)^2 / (2 d_end) (d = (f - W) / M per piece).
  using S = TestType;
  const S W = S(700), M = S(80), u = S(1.2), t_h = S(0.05);
  const S f_hold = S(1100), f_final = S(2500);
  auto closed = [&](double f_end) {
    const double d_h = (double(f_hold) - double(W)) / double(M);
    const double d_e = (f_end - double(W)) / double(M);
    const double u1 = double(u) - d_h * double(t_h);
    return double(u) * double(t_h) - 0.5 * d_h * double(t_h) * double(t_h) + u1 * u1 / (2 * d_e);
  };
  const S nan = std::numeric_limits<S>::quiet_NaN();
  for (S rate : {S(0), nan, S(-5e4)}) {
    INFO("rate " << rate);
    ForceProfile<S> p{f_hold, t_h, f_final, rate};
    // Rate 0 keeps f_hold; NaN/negative: the smaller force (here f_hold too).
    StopPrediction<S> got = dualmotor::predict_stop(u, W, M, p);
    REQUIRE(got.stops);
    CHECK(double(got.distance) == Approx(closed(double(f_hold))).epsilon(1e-5));
    // A ramp down that never happens: rate 0 keeps the higher f_hold, NaN counts f_final.
    p = ForceProfile<S>{f_final, t_h, f_hold, rate};
    got = dualmotor::predict_stop(u, W, M, p);
    REQUIRE(got.stops);
    const double d_h = (double(f_final) - double(W)) / double(M);
    const double u1 = double(u) - d_h * double(t_h);
    const double f_end = rate == S(0) ? double(f_final) : double(f_hold);
    const double want = double(u) * double(t_h) - 0.5 * d_h * double(t_h) * double(t_h) +
                        u1 * u1 / (2 * (f_end - double(W)) / double(M));
    CHECK(double(got.distance) == Approx(want).epsilon(1e-5));
    // Held below the weight without a ramp: it never stops (was: a stop at f_final).
    p = ForceProfile<S>{S(600), t_h, f_final, rate};
    CHECK_FALSE(dualmotor::predict_stop(u, W, M, p).stops);
  }
  // The ramp itself is unchanged: an infinite rate is a step to f_final after the dead time.
  const ForceProfile<S> step{f_hold, t_h, f_final, std::numeric_limits<S>::infinity()};
  CHECK(double(dualmotor::predict_stop(u, W, M, step).distance) ==
        Approx(closed(double(f_final))).epsilon(1e-5));
}

TEMPLATE_TEST_CASE("with no dead time and an infinite rate the distance is v^2/(2a)", "[arrest]",
                   float, double) {
  using S = TestType;
  ArrestPlannerConfig<S> c;
  c.servo_delay = S(0);
  c.clearance_angle = S(0);
  c.servo_speed = std::numeric_limits<S>::infinity();
  c.moving_mass = S(0);
  c.mass_margin = S(0);
  const ArrestPlanner<S> planner(c);
  Rng rng(1402u);
  for (int i = 0; i < 200; ++i) {
    const S m = S(rng.uniform(40.0, 150.0));
    const S v = S(rng.uniform(0.1, 1.5));
    const S a = S(rng.uniform(0.3, 4.0));
    const StopPrediction<S> p =
        dualmotor::predict_stop(v, m * c.g, m, planner.profile(a, m, S(0), S(0)));
    CHECK(p.distance == Approx(v * v / (S(2) * a)).epsilon(1e-4));
    CHECK(p.time == Approx(v / a).epsilon(1e-4));
  }
  // The paper's case: 0.90 m/s at 1 m/s^2 needs 0.405 m > 0.40 m, so even a lag-free brake
  // needs more than 1 m/s^2 (0.9^2 / (2 * 0.40) = 1.0125 m/s^2) for the 0.40 m budget.
  ArrestPlannerConfig<S> q = c;
  q.distance_margin = S(0);
  const ArrestPlan<S> plan = ArrestPlanner<S>(q).plan(S(-0.9), S(0), S(90), S(0), S(0));
  CHECK(plan.status == ArrestStatus::kNeedsTolerable);
  CHECK(plan.a_required == Approx(1.0125).epsilon(1e-4));
}

TEMPLATE_TEST_CASE("more mass, more delay or a slower servo means a longer stop",
                   "[arrest][monotone]", float, double) {
  using S = TestType;
  Rng rng(1403u);
  for (int i = 0; i < 200; ++i) {
    const ArrestPlannerConfig<S> c = random_config<S>(rng);
    const S u = S(rng.uniform(0.3, 1.2));
    const S a = S(rng.uniform(0.5, 3.0));
    const S m = S(rng.uniform(40.0, 140.0));
    auto dist = [&](const ArrestPlannerConfig<S>& cc, S mass) {
      const ArrestPlanner<S> p(cc);
      const S mp = mass * (S(1) + cc.mass_margin);
      return dualmotor::predict_stop(u, mp * cc.g, mp + cc.moving_mass,
                                     p.profile(a, mp, S(0), cc.dead_time()))
          .distance;
    };
    // Equal distances are allowed (e.g. EM2 alone supplies the force), up to round-off.
    const S d0 = dist(c, m) * (S(1) - S(1e-5));
    INFO("case " << i << " base distance " << d0);
    CHECK(dist(c, m * S(1.1)) >= d0);
    ArrestPlannerConfig<S> slow = c;
    slow.servo_speed = c.servo_speed * S(0.7);
    CHECK(dist(slow, m) >= d0);
    ArrestPlannerConfig<S> late = c;
    late.servo_delay = c.servo_delay + S(0.03);
    CHECK(dist(late, m) >= d0);
    ArrestPlannerConfig<S> weak = c;
    weak.em2_peak_torque = c.em2_peak_torque * S(0.5);
    CHECK(dist(weak, m) >= d0);
  }
}

TEMPLATE_TEST_CASE("the planned deceleration is the lowest that keeps the budget",
                   "[arrest][oracle]", float, double) {
  using S = TestType;
  Rng rng(1404u);
  const int n = dualmotor::test::random_cases(200);
  int checked = 0, cannot = 0;
  const double da = 0.01;  // a slightly lower deceleration [m/s^2]
  for (int i = 0; i < n; ++i) {
    const ArrestPlannerConfig<S> c = random_config<S>(rng);
    const ArrestPlanner<S> planner(c);
    const S mass = S(rng.uniform(40.0, 160.0));
    const S v0 = S(-rng.uniform(0.3, 1.3));
    const S lost = S(rng.uniform(0.0, 0.15));
    const S fb0 = S(rng.uniform(0.0, 0.5)) * c.brake_force_max();
    const S t_det = S(rng.uniform(0.0, 0.1));
    const ArrestPlan<S> p = planner.plan(v0, lost, mass, fb0, t_det);
    const double mp = static_cast<double>(p.planning_mass);
    const double M = mp + static_cast<double>(c.moving_mass);
    const double hold = std::fmax(0.0, static_cast<double>(c.dead_time() - t_det));
    auto oracle = [&](double a) {
      return oracle_distance(-static_cast<double>(v0), mp, static_cast<double>(c.moving_mass),
                             static_cast<double>(c.g), static_cast<double>(c.brake_force_max()),
                             static_cast<double>(c.em2_force_max()),
                             static_cast<double>(c.force_rate()), static_cast<double>(fb0), hold,
                             mp * static_cast<double>(c.g) + M * a, 10.0);
    };
    const double left = static_cast<double>(p.budget_left);
    const double at_max = oracle(static_cast<double>(p.a_max));
    INFO("case " << i << ": status " << dualmotor::to_string(p.status) << " a_req " << p.a_required
                 << " a_max " << p.a_max << " left " << left << " oracle@max " << at_max);
    const double tol = tol_abs<S>();
    if (std::abs(at_max - left) < 2 * tol) continue;  // too close to call
    // kCannotKeepBudget exactly when even the maximum overshoots in the oracle.
    REQUIRE((p.status == ArrestStatus::kCannotKeepBudget) == (at_max > left));
    if (p.status == ArrestStatus::kCannotKeepBudget) {
      ++cannot;
      CHECK(p.stop_distance == Approx(at_max).margin(tol + 2e-4 * at_max));
      continue;
    }
    const double a_req = static_cast<double>(p.a_required);
    // (a_req tiny: the brake already closing stops the fall; the slow tail is beyond the
    // oracle's horizon.)
    if (a_req > 0.05) CHECK(oracle(a_req) <= left + tol);
    if (a_req > da + 0.05) {
      ++checked;
      CHECK(oracle(a_req - da) > left);
    }
    // Status bands.
    if (a_req <= static_cast<double>(c.a_preferred)) {
      CHECK(p.status == ArrestStatus::kWithinBudget);
    } else if (a_req <= static_cast<double>(c.a_tolerable)) {
      CHECK(p.status == ArrestStatus::kNeedsTolerable);
    } else {
      CHECK(p.status == ArrestStatus::kNeedsAboveTolerable);
    }
    CHECK(p.a_d >= c.a_min - S(1e-6));
    CHECK(p.a_d <= p.a_max + S(1e-6));
    // The commands realise the plan: the brake aims at the target, EM2 fills the gap now.
    CHECK(p.brake_torque <= c.brake_torque_max + S(1e-5));
    CHECK(p.em2_torque <= c.em2_peak_torque + S(1e-5));
    CHECK(p.em2_torque >= S(0));
  }
  CHECK(checked > n / 4);
  CHECK(cannot > 0);
}

namespace {
/// The closed-loop fall: the servo brake (transport delay, clearance, slew rate, linear torque)
/// and EM2 applied to a patient of true mass `m_true`.
struct LoopResult {
  double distance_from_onset = 0;
  double peak_decel = 0;
  double peak_force = 0;  // largest strap force [N]
  bool stopped = false;
  ArrestStatus first_status = ArrestStatus::kInvalidInput;
  ArrestStatus last_status = ArrestStatus::kInvalidInput;
};

template <typename S>
LoopResult run_closed_loop(const ArrestPlannerConfig<S>& c, double m_weighed, double m_true,
                           double v_det, double lost_at_det, double dt, bool planner_estimate,
                           double brake_scale = 1.0) {
  LoopResult r;
  ArrestPlanner<S> planner(c);
  planner.reset();
  const double g = static_cast<double>(c.g);
  const double k = static_cast<double>(c.brake_gain);
  const double w_servo = static_cast<double>(c.servo_speed);
  const double delay = static_cast<double>(c.servo_delay);
  const double angle_open = 0.3;
  const double angle_contact = angle_open + static_cast<double>(c.clearance_angle);
  const double angle_max = angle_contact + static_cast<double>(c.brake_torque_max) / k;
  const double R2_r = static_cast<double>(c.R2 / c.r);
  const double M = m_true + static_cast<double>(c.moving_mass);
  double angle = angle_open;
  // Delay line of the commanded angle: ring buffer over control periods.
  constexpr int kSlots = 512;
  double cmd_hist[kSlots];
  for (double& x : cmd_hist) x = angle_open;
  int delay_periods = static_cast<int>(std::lround(delay / dt));
  double u = v_det, lost = lost_at_det, t = 0;
  double tau2 = 0;
  const int sub = 20;
  bool first = true;
  for (int step = 0; step < static_cast<int>(10.0 / dt); ++step) {
    const double tau_b =
        angle > angle_contact ? k * (std::fmin(angle, angle_max) - angle_contact) : 0.0;
    ArrestPlannerInput<S> in;
    in.v0 = S(-u);
    in.height_lost = S(lost);
    in.mass = S(m_weighed);
    in.brake_torque = planner_estimate ? S(-1) : S(tau_b);
    in.time_since_detection = S(t);
    const ArrestPlan<S> p = planner.step(in, S(dt));
    if (first) r.first_status = p.status;
    first = false;
    r.last_status = p.status;
    const double cmd_angle = p.brake_torque > S(0)
                                 ? angle_contact + static_cast<double>(p.brake_torque) / k
                                 : angle_open;
    cmd_hist[step % kSlots] = cmd_angle;
    tau2 = static_cast<double>(p.em2_torque);
    const double delayed =
        step >= delay_periods ? cmd_hist[(step - delay_periods) % kSlots] : angle_open;
    const double h = dt / sub;
    for (int i = 0; i < sub; ++i) {
      const double d = delayed - angle;
      angle += std::fmax(-w_servo * h, std::fmin(w_servo * h, d));
      // The true brake: brake_scale times the calibration the planner knows.
      const double tb = angle > angle_contact
                            ? brake_scale * k * (std::fmin(angle, angle_max) - angle_contact)
                            : 0.0;
      const double F = R2_r * (tb + tau2);
      r.peak_force = std::fmax(r.peak_force, F);
      const double decel = (F - m_true * g) / M;
      r.peak_decel = std::fmax(r.peak_decel, decel);
      const double un = u - decel * h;
      if (un <= 0) {
        lost += u * 0.5 * h * u / (u - un);
        r.stopped = true;
        r.distance_from_onset = lost;
        return r;
      }
      lost += 0.5 * (u + un) * h;
      u = un;
    }
    t += dt;
  }
  r.distance_from_onset = lost;
  return r;
}
}  // namespace

TEMPLATE_TEST_CASE("re-planning through a lagged servo brake stops within the budget",
                   "[arrest][closed_loop]", float, double) {
  using S = TestType;
  Rng rng(1405u);
  const ArrestPlannerConfig<S> c;  // the prototype
  const int n = dualmotor::test::random_cases(60);
  int within = 0, kept = 0;
  for (int i = 0; i < n; ++i) {
    const double m = rng.uniform(45.0, 115.0);
    const double m_true = m * rng.uniform(0.97, 1.03);
    const double v = rng.uniform(0.4, 0.9);
    const double lost = v * v / (2.0 * rng.uniform(3.0, 9.8));
    const double dt = rng.uniform(0.0, 1.0) < 0.5 ? 0.004 : 0.001;
    const bool own = (i % 2) == 0;
    const LoopResult r = run_closed_loop<S>(c, m, m_true, v, lost, dt, own);
    INFO("case " << i << ": m " << m << " true " << m_true << " v " << v << " lost " << lost
                 << " dt " << dt << " first status " << dualmotor::to_string(r.first_status)
                 << " stop " << r.distance_from_onset << " m, peak " << r.peak_decel);
    REQUIRE(r.stopped);
    if (r.first_status != ArrestStatus::kCannotKeepBudget) {
      ++kept;
      CHECK(r.distance_from_onset <= static_cast<double>(c.budget));
      if (r.distance_from_onset <= static_cast<double>(c.budget)) ++within;
    }
  }
  CHECK(kept > n / 2);
  CHECK(within == kept);
}

TEMPLATE_TEST_CASE("feasibility agrees with the planner and the largest mass",
                   "[arrest][feasibility]", float, double) {
  using S = TestType;
  const ArrestPlannerConfig<S> c;
  Rng rng(1406u);
  for (int i = 0; i < 60; ++i) {
    const S v = S(rng.uniform(0.4, 1.0));
    const S lost = S(rng.uniform(0.0, 0.08));
    const S m = S(rng.uniform(40.0, 220.0));
    const ArrestFeasibility<S> f = dualmotor::arrest_feasibility(c, m, -v, lost);
    const ArrestPlan<S> p = ArrestPlanner<S>(c).plan(-v, lost, m, S(0), S(0));
    INFO("case " << i << ": m " << m << " v " << v << " lost " << lost << " a_req " << f.a_required
                 << " d_tol " << f.distance_tolerable << " max mass " << f.max_mass);
    if (std::abs(static_cast<double>(f.distance_tolerable - f.budget)) < 1e-4) continue;
    CHECK(f.feasible == (f.holds && p.a_required <= c.a_tolerable));
    CHECK(f.distance_preferred >= f.distance_tolerable - S(1e-6));
    CHECK(f.distance_tolerable >= f.distance_max - S(1e-6));
    if (f.max_mass > S(1)) {
      if (m < f.max_mass * S(0.99)) CHECK(f.feasible);
      if (m > f.max_mass * S(1.01)) CHECK_FALSE(f.feasible);
    }
  }
  // The largest mass is where feasibility flips.
  const S mm = dualmotor::max_arrestable_mass(c, S(0.9), S(0.04), c.a_tolerable);
  CHECK(dualmotor::arrest_feasibility(c, mm * S(0.995), S(-0.9), S(0.04)).feasible);
  CHECK_FALSE(dualmotor::arrest_feasibility(c, mm * S(1.005), S(-0.9), S(0.04)).feasible);
  // The interlock message carries the reason and the numbers.
  const ArrestFeasibility<S> heavy = dualmotor::arrest_feasibility(c, S(150), S(-0.9), S(0.04));
  char buf[512];
  heavy.format(buf, sizeof buf);
  INFO(buf);
  CHECK_FALSE(heavy.feasible);
  CHECK(std::strstr(buf, "infeasible") != nullptr);
  CHECK(std::strstr(buf, "150.0 kg") != nullptr);
  CHECK(std::strstr(buf, "largest arrestable mass") != nullptr);
}

TEMPLATE_TEST_CASE("planner steps do not allocate; bad input fails closed; config validates",
                   "[arrest][rt]", float, double) {
  using S = TestType;
  ArrestPlannerConfig<S> c;
  REQUIRE(c.validate().ok());
  ArrestPlanner<S> planner(c);
  std::size_t allocs = 0;
  ArrestPlannerInput<S> in;
  in.mass = S(80);
  for (int i = 0; i < 200; ++i) {
    in.v0 = S(-0.8) + S(0.004) * S(i);
    in.height_lost = S(0.05) + S(0.001) * S(i);
    const ArrestPlan<S> p =
        dualmotor::test::counted(allocs, [&] { return planner.step(in, S(0.004)); });
    CHECK(std::isfinite(p.brake_torque));
    CHECK(std::isfinite(p.em2_torque));
  }
  CHECK(allocs == 0);
  CHECK(planner.state().periods == 200);
  CHECK(planner.state().brake_force_model > S(0));

  for (S bad : {std::numeric_limits<S>::quiet_NaN(), S(0), S(-5)}) {
    in.mass = bad;
    const ArrestPlan<S> p = planner.step(in, S(0.004));
    CHECK(p.status == ArrestStatus::kInvalidInput);
    CHECK(p.brake_torque == c.brake_torque_max);
    CHECK(p.em2_torque == S(0));
  }

  c.servo_speed = S(-1);
  c.a_tolerable = S(0.5);  // below a_preferred
  const dualmotor::Validation v = c.validate();
  REQUIRE(v.size() >= 2);
  char buf[256];
  v[0].format(buf, sizeof buf);
  CHECK(std::strstr(buf, "arrest_planner.servo_speed") != nullptr);
}

namespace {
/// A random planner configuration as a certified robot declares it: servo delay 20-400 ms,
/// rate 5-11 rad/s, the brake tolerance 0.3, the strap stiffness 4e4 N/m, the 5 % mass margin.
template <typename S>
ArrestPlannerConfig<S> certified_config(Rng& rng) {
  ArrestPlannerConfig<S> c;
  c.servo_delay = S(rng.uniform(0.02, 0.40));
  c.servo_speed = S(rng.uniform(5.0, 11.0));
  c.brake_tolerance = S(0.3);
  c.strap_stiffness = S(4e4);
  return c;
}
}  // namespace

TEMPLATE_TEST_CASE("the brake tolerance and the strap stretch are counted in the prediction",
                   "[arrest][margins]", float, double) {
  using S = TestType;
  Rng rng(1410u);
  for (int i = 0; i < 40; ++i) {
    ArrestPlannerConfig<S> c = certified_config<S>(rng);
    const S m = S(rng.uniform(40.0, 200.0));
    const S v = S(rng.uniform(0.4, 1.0));
    const ArrestPlanner<S> planner(c);
    const ArrestPlan<S> p = planner.plan(-v, S(0.05), m, S(0), S(0));
    // Independent: the oracle with the brake at 70 % (capacity and rate) and the stretch F/k.
    const double mp = static_cast<double>(m * (S(1) + c.mass_margin));
    const double fb_max = 0.7 * static_cast<double>(c.brake_force_max());
    const double f2 = static_cast<double>(c.em2_force_max());
    const double target = static_cast<double>(p.force_target);
    const double d = oracle_distance(static_cast<double>(v), mp, static_cast<double>(c.moving_mass),
                                     static_cast<double>(c.g), fb_max, f2,
                                     0.7 * static_cast<double>(c.force_rate()), 0.0,
                                     static_cast<double>(c.dead_time()), target);
    const double stretch = std::fmin(target, fb_max + f2) / 4e4;
    INFO("case " << i << ": m " << m << " v " << v << " status " << dualmotor::to_string(p.status)
                 << " oracle " << d << " + " << stretch << " planner "
                 << p.stop_distance_from_onset);
    if (!std::isfinite(d)) continue;
    CHECK(static_cast<double>(p.stop_distance_from_onset) ==
          Approx(0.05 + d + stretch).margin(20 * tol_abs<S>()));
    CHECK(static_cast<double>(p.strap_stretch) == Approx(stretch).margin(1e-5));
    // Without the margins the same plan predicts a shorter drop.
    ArrestPlannerConfig<S> ideal = c;
    ideal.brake_tolerance = S(0);
    ideal.strap_stiffness = S(0);
    const ArrestPlan<S> q = ArrestPlanner<S>(ideal).plan(-v, S(0.05), m, S(0), S(0));
    CHECK(q.a_required <= p.a_required + S(1e-4));
  }
}

TEMPLATE_TEST_CASE(
    "interlock-accepted worst cases keep the budget in the closed loop; refused ones do not",
    "[arrest][interlock][closed_loop]", float, double) {
  using S = TestType;
  Rng rng(1411u);
  const int n = dualmotor::test::random_cases(120);
  int accepted = 0, refused = 0;
  for (int i = 0; i < n; ++i) {
    const ArrestPlannerConfig<S> c = certified_config<S>(rng);
    const double m = rng.uniform(40.0, 272.0);
    const double v = rng.uniform(0.35, 1.1);
    const double lost = rng.uniform(0.0, 0.2);
    const ArrestFeasibility<S> f = dualmotor::arrest_feasibility(c, S(m), S(-v), S(lost));
    // The declared worst case: the weighing 5 % low, the brake 30 % weak.
    const double m_true = m * (1.0 + static_cast<double>(c.mass_margin));
    const double dt = (i % 2) == 0 ? 0.004 : 0.001;
    const LoopResult r = run_closed_loop<S>(c, m, m_true, v, lost, dt, (i % 4) < 2, 0.7);
    const double drop = r.distance_from_onset + r.peak_force / 4e4;
    INFO("case " << i << ": m " << m << " v " << v << " lost " << lost << " delay " << c.servo_delay
                 << " rate " << c.servo_speed << " feasible " << f.feasible << " d_tol "
                 << f.distance_tolerable << " drop " << drop << " peak " << r.peak_decel);
    REQUIRE(r.stopped);
    if (f.feasible) {
      ++accepted;
      // Accepted: the worst case keeps the budget (the planner re-plans every period).
      CHECK(drop <= static_cast<double>(c.budget));
    } else if (f.holds && f.distance_tolerable > f.budget + S(0.03)) {
      ++refused;
      // Clearly refused: the same worst case at the tolerable deceleration would not keep it.
      CHECK((drop > static_cast<double>(c.budget) || r.peak_decel > 2.0));
    }
  }
  CHECK(accepted > n / 8);
  CHECK(refused > n / 8);
}

TEMPLATE_TEST_CASE(
    "EM2 overspeed during an arrest: the fall's own speed is allowed, a runaway is not",
    "[arrest][safety]", float, double) {
  using S = TestType;
  const dualmotor::ActuatorParams<S> p = dualmotor::prototype_params<S>();
  dualmotor::SafetyMonitor<S> mon(dualmotor::SafetyConfig<S>{}, p);
  const S limit = mon.w2_limit();  // 1.5 x EM2's no-load speed
  REQUIRE(static_cast<double>(limit) == Approx(1.5 * 24.0 / 0.0624).epsilon(1e-5));
  auto meas = [&](int k, S w2) {
    dualmotor::Measurements<S> m;
    m.time = 4000 * static_cast<dualmotor::Tick>(k + 1);
    m.encoder_stamp = m.time;
    m.force_stamp = m.time;
    m.force = S(500);
    m.w2 = w2;
    return m;
  };
  int k = 0;
  // A fall at 1.5 m/s (EM2 at -675 rad/s, beyond the limit): a fault without the allowance...
  const S w_fall = S(-1.5) * p.R2 / p.r;
  mon.step(meas(k++, S(0)), S(0.004));
  REQUIRE_FALSE(mon.latched());
  mon.step(meas(k++, w_fall), S(0.004));
  CHECK(mon.fault().cause == dualmotor::FaultCause::kEm2Overspeed);
  // ... none with the allowance the arrest sets (the fall's speed explained: here 1.7 m/s).
  mon.reset();
  for (int i = 0; i < 10; ++i) {
    mon.set_em2_fall_allowance(S(1.7) * p.R2 / p.r);
    mon.step(meas(k++, w_fall), S(0.004));
  }
  CHECK_FALSE(mon.latched());
  CHECK(mon.w2_down_limit() > limit);
  // A downward runaway beyond the envelope still faults, with the envelope as the limit.
  mon.set_em2_fall_allowance(S(1.7) * p.R2 / p.r);
  mon.step(meas(k++, S(-2.5) * p.R2 / p.r), S(0.004));
  REQUIRE(mon.fault().cause == dualmotor::FaultCause::kEm2Overspeed);
  CHECK(static_cast<double>(mon.fault().limit) ==
        Approx(static_cast<double>(S(1.7) * p.R2 / p.r)).epsilon(1e-5));
  // Upward, the allowance does not apply.
  mon.reset();
  mon.set_em2_fall_allowance(S(1.7) * p.R2 / p.r);
  mon.step(meas(k++, -w_fall), S(0.004));
  CHECK(mon.fault().cause == dualmotor::FaultCause::kEm2Overspeed);
  // Reset and bad values clear it: the configured limit again.
  mon.reset();
  CHECK(mon.w2_down_limit() == limit);
  mon.set_em2_fall_allowance(std::numeric_limits<S>::quiet_NaN());
  CHECK(mon.w2_down_limit() == limit);
}
