// SPDX-License-Identifier: MIT
// PredictiveFallDetector (issue #14): fires on simulated falls (free fall, legs giving way with
// partial support, the strap-force signature) earlier than the paper's 0.90 m/s rule, with an
// onset estimate that does not under-count the height lost; stays quiet on generated normal
// movements (sit-down at 0.5-0.6 m/s, stand-up, walking oscillation, recovered stumbles) with
// encoder noise and quantisation and a slow, stamped load cell; at 250 Hz and 1 kHz.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>

#include <dualmotor/control/fall_detection.hpp>

#include "support/alloc_counter.hpp"
#include "support/random.hpp"

using dualmotor::FallDetectionInput;
using dualmotor::FallDetectionResult;
using dualmotor::FallRule;
using dualmotor::PredictiveFallDetector;
using dualmotor::PredictiveFallDetectorConfig;
using dualmotor::test::Rng;

namespace {

constexpr double kG = 9.80665;

/// Vertical motion of the output and the strap force at time t: `accel(t)` (m/s^2, up
/// positive) integrated from x0 = 1 m, v0 = v_start; `force(t)` in N.
struct Motion {
  double v_start = 0;
  std::function<double(double)> accel;
  std::function<double(double)> force;
  double duration = 3.0;
  double onset = -1;  // true fall onset [s] (falls only)
};

struct Run {
  bool detected = false;
  FallRule rule = FallRule::kNone;
  double t_detect = 0;
  double v_detect = 0;
  double x_detect = 0;
  double height_lost_est = 0;
  double height_lost_true = 0;
  double peak_down_speed = 0;
};

/// Drives the detector with sampled, noisy, quantised sensors: encoder speed at the control
/// rate (noise sd 3 mm/s, 1.7 mm/s quantum, like EM2's 8192-count encoder at 1 kHz), the load
/// cell at `lc_rate` with delay `lc_delay` and 2 N noise.
template <typename S>
Run simulate(const Motion& m, const PredictiveFallDetectorConfig<S>& cfg, double mass, double dt,
             double lc_rate, double lc_delay, unsigned seed) {
  Rng noise(seed);
  PredictiveFallDetector<S> det(cfg);
  Run r;
  double x = 1.0, v = m.v_start, t = 0;
  const int sub = 10;
  double x_onset = x;
  bool onset_seen = false;
  double next_lc = noise.uniform(0.0, 1.0 / lc_rate);
  double lc_value = m.force(0.0);
  double lc_stamp = -1;  // time the held sample was taken
  double lc_pending_t = -1, lc_pending_v = 0;
  const int steps = static_cast<int>(m.duration / dt);
  for (int k = 0; k < steps; ++k) {
    // Physics between control periods.
    for (int i = 0; i < sub; ++i) {
      const double h = dt / sub;
      if (!onset_seen && m.onset >= 0 && t >= m.onset) {
        onset_seen = true;
        x_onset = x;
      }
      const double a = m.accel(t);
      x += v * h + 0.5 * a * h * h;
      v += a * h;
      t += h;
      // Load-cell conversions: taken at next_lc, delivered lc_delay later.
      if (t >= next_lc && lc_pending_t < 0) {
        lc_pending_t = next_lc;
        lc_pending_v = m.force(next_lc) + noise.normal(0.0, 2.0);
        next_lc += 1.0 / lc_rate;
      }
    }
    r.peak_down_speed = std::fmax(r.peak_down_speed, -v);
    FallDetectionInput<S> in;
    const double q = 1.7e-3;
    in.v0 = S(std::round((v + noise.normal(0.0, 0.003)) / q) * q);
    in.x0 = S(x);
    in.mass = S(mass);
    if (lc_pending_t >= 0 && t >= lc_pending_t + lc_delay) {
      lc_value = lc_pending_v;
      lc_stamp = lc_pending_t;
      lc_pending_t = -1;
      in.strap_force_new = true;
    }
    in.strap_force = S(lc_value);
    in.strap_force_age = S(lc_stamp >= 0 ? t - lc_stamp : 0.0);
    const FallDetectionResult<S>& res = det.step(in, S(dt));
    if (res.detected) {
      r.detected = true;
      r.rule = res.rule;
      r.t_detect = t;
      r.v_detect = static_cast<double>(res.speed);
      r.x_detect = x;
      r.height_lost_est = static_cast<double>(res.height_lost);
      r.height_lost_true = onset_seen ? x_onset - x : 0.0;
      return r;
    }
  }
  return r;
}

/// Minimum-jerk displacement of `d` over `T`: acceleration at t.
double min_jerk_accel(double t, double T, double d) {
  if (t <= 0 || t >= T) return 0;
  const double s = t / T;
  return d / (T * T) * (60 * s - 180 * s * s + 120 * s * s * s);
}

// ---- normal movements -------------------------------------------------------------------
Motion sit_down(Rng& rng, double mass) {
  Motion m;
  const double d = rng.uniform(0.35, 0.45);
  const double vp = rng.uniform(0.5, 0.6);
  const double T = 1.875 * d / vp;  // minimum-jerk peak speed 1.875 d / T
  const double t0 = rng.uniform(0.1, 0.4);
  const double fd = rng.uniform(0.15, 0.35) * mass * kG;
  const double wob = rng.uniform(0.0, 30.0);
  if (rng.uniform(0.0, 1.0) < 0.5) {
    m.accel = [=](double t) { return -min_jerk_accel(t - t0, T, d); };
  } else {
    // Trapezoidal speed: accelerate at a1, cruise at vp, land (decelerate) at a2.
    const double a1 = rng.uniform(1.0, 2.5), a2 = rng.uniform(1.5, 4.0);
    const double t1 = vp / a1;
    const double t3 = vp / a2;
    const double cruise = std::fmax(0.0, (d - 0.5 * vp * (t1 + t3)) / vp);
    m.accel = [=](double t) {
      const double s = t - t0;
      if (s < 0) return 0.0;
      if (s < t1) return -a1;
      if (s < t1 + cruise) return 0.0;
      if (s < t1 + cruise + t3) return a2;
      return 0.0;
    };
  }
  m.force = [=](double t) { return fd + wob * std::sin(7.0 * t); };
  m.duration = t0 + T + 1.0;
  return m;
}

Motion stand_up(Rng& rng, double mass) {
  Motion m;
  const double d = rng.uniform(0.35, 0.45);
  const double T = rng.uniform(1.0, 2.0);
  const double t0 = rng.uniform(0.4, 0.6);
  const double lean = rng.uniform(0.02, 0.06);  // small dip before rising (trunk lean)
  const double fd = rng.uniform(0.15, 0.4) * mass * kG;
  m.accel = [=](double t) {
    return -min_jerk_accel(t, 0.4, lean) + min_jerk_accel(t - t0, T, d + lean);
  };
  m.force = [=](double t) { return fd + 40.0 * std::sin(3.0 * t); };
  m.duration = t0 + T + 0.5;
  return m;
}

Motion walking(Rng& rng, double mass) {
  Motion m;
  const double f = rng.uniform(1.6, 2.2);  // step frequency [Hz]
  const double w = 2 * M_PI * f;
  const double amp = rng.uniform(0.01, 0.3 / w);  // vertical speed amplitude <= 0.3 m/s
  const double phase = rng.uniform(0.0, 2 * M_PI);
  const double fd = rng.uniform(0.1, 0.35) * mass * kG;
  m.v_start = amp * w * std::cos(phase);
  m.accel = [=](double t) { return -amp * w * w * std::sin(w * t + phase); };
  m.force = [=](double t) { return fd + 30.0 * std::sin(w * t); };
  m.duration = 4.0;
  return m;
}

/// A stumble while walking slowly (vertical speed amplitude <= 0.1 m/s): a downward burst of
/// 2-4 m/s^2 adding 0.2-0.35 m/s, caught at 3-6 m/s^2; peak downward speed <= 0.45 m/s. (A burst
/// that reaches v_low while still accelerating at >= (v_predicted - v_low)/latency = 4.5 m/s^2
/// looks exactly like a fall onset to the predictive rule and is treated as one, by design.)
Motion stumble(Rng& rng, double mass) {
  Motion m;
  {
    const double f = rng.uniform(1.6, 2.2);
    const double w = 2 * M_PI * f;
    const double amp = rng.uniform(0.002, 0.1 / w);
    const double phase = rng.uniform(0.0, 2 * M_PI);
    m.v_start = amp * w * std::cos(phase);
    m.accel = [=](double t) { return -amp * w * w * std::sin(w * t + phase); };
    m.duration = 3.0;
  }
  const double t0 = rng.uniform(0.8, 1.5);
  const double a_s = rng.uniform(2.0, 4.0);
  const double v_peak = rng.uniform(0.2, 0.35);  // extra downward speed, then caught
  const double t1 = v_peak / a_s;
  const double a_r = rng.uniform(3.0, 6.0);
  const double t2 = v_peak / a_r;
  const double weight = mass * kG;
  const double fd = rng.uniform(0.1, 0.3) * weight;
  const double rise = std::fmin(rng.uniform(50.0, 150.0), 0.45 * weight - fd);
  auto base = m.accel;
  m.accel = [=](double t) {
    const double s = t - t0;
    if (s >= 0 && s < t1) return base(t) - a_s;
    if (s >= t1 && s < t1 + t2) return base(t) + a_r;
    return base(t);
  };
  m.force = [=](double t) {
    const double s = t - t0;
    const double extra =
        (s > 0 && s < t1 + t2 + 0.2) ? rise * std::sin(M_PI * s / (t1 + t2 + 0.2)) : 0.0;
    return fd + extra;
  };
  return m;
}

// ---- falls ------------------------------------------------------------------------------
/// Legs give way at t0: the net downward acceleration ramps to `a_fall` over `t_ramp`; the
/// strap keeps the unloading force (the force controller backdrives EM2).
Motion legs_give_way(double t0, double a_fall, double t_ramp, double fd) {
  Motion m;
  m.onset = t0;
  m.accel = [=](double t) {
    if (t < t0) return 0.0;
    return -a_fall * std::fmin(1.0, (t - t0) / t_ramp);
  };
  m.force = [=](double) { return fd; };
  m.duration = t0 + 1.5;
  return m;
}

/// The strap takes the weight: force from fd rising to `f_end` over `t_f` while the legs'
/// support vanishes over `t_l`; net acceleration (m g - F - legs) / m.
Motion force_signature(double t0, double mass, double fd, double f_end, double t_f, double t_l) {
  Motion m;
  m.onset = t0;
  const double W = mass * kG;
  auto F = [=](double t) {
    return t < t0 ? fd : fd + (f_end - fd) * std::fmin(1.0, (t - t0) / t_f);
  };
  m.force = F;
  m.accel = [=](double t) {
    if (t < t0) return 0.0;
    const double legs = (W - fd) * std::fmax(0.0, 1.0 - (t - t0) / t_l);
    return -(W - F(t) - legs) / mass;
  };
  m.duration = t0 + 2.0;
  return m;
}

}  // namespace

TEMPLATE_TEST_CASE("predictive detection fires on falls earlier than the 0.90 m/s rule",
                   "[fall_detection][falls]", float, double) {
  using S = TestType;
  Rng rng(1407u);
  const PredictiveFallDetectorConfig<S> cfg;
  const PredictiveFallDetectorConfig<S> paper = PredictiveFallDetectorConfig<S>::paper();
  REQUIRE(cfg.validate().ok());
  const int n = dualmotor::test::random_cases(60);
  int earlier = 0;
  for (int i = 0; i < n; ++i) {
    const double mass = rng.uniform(45.0, 120.0);
    const double dt = (i % 2) ? 0.004 : 0.001;
    const double lc_rate = (i % 3) ? 80.0 : 10.0;
    const double fd = rng.uniform(0.0, 0.35) * mass * kG;
    const int kind = i % 3;
    Motion m;
    if (kind == 0) {  // free fall: only the unloading force holds
      m = legs_give_way(rng.uniform(0.2, 0.5), kG - fd / mass, 0.01, fd);
    } else if (kind == 1) {  // legs give way with partial support
      m = legs_give_way(rng.uniform(0.2, 0.5), rng.uniform(3.0, 6.0), rng.uniform(0.03, 0.1), fd);
    } else {  // the strap takes most of the weight
      m = force_signature(rng.uniform(0.3, 0.5), mass, fd, rng.uniform(0.7, 0.9) * mass * kG,
                          rng.uniform(0.15, 0.3), rng.uniform(0.1, 0.2));
    }
    const unsigned seed = 100u + static_cast<unsigned>(i);
    const Run ours = simulate<S>(m, cfg, mass, dt, lc_rate, 0.005, seed);
    const Run base = simulate<S>(m, paper, mass, dt, lc_rate, 0.005, seed);
    INFO("case " << i << " kind " << kind << " mass " << mass << " dt " << dt << " lc " << lc_rate
                 << " Hz: ours " << ours.detected << " rule " << dualmotor::to_string(ours.rule)
                 << " at " << ours.t_detect << " s, v " << ours.v_detect << "; paper "
                 << base.detected << " at " << base.t_detect << " s; lost est "
                 << ours.height_lost_est << " true " << ours.height_lost_true);
    REQUIRE(ours.detected);
    CHECK(ours.v_detect > -0.9);
    if (base.detected) {
      CHECK(ours.t_detect < base.t_detect);
      if (ours.t_detect < base.t_detect - 0.02) ++earlier;
    } else {
      ++earlier;
    }
    // The onset estimate never under-counts the height lost by more than 5 mm (a gentle sag
    // below onset_accel before the fall is not counted).
    CHECK(ours.height_lost_est >= ours.height_lost_true - 0.005);
    CHECK(ours.height_lost_est <= ours.height_lost_true + 0.03);
    if (kind == 2) CHECK(ours.rule != FallRule::kSpeed);
  }
  CHECK(earlier >= n * 9 / 10);
}

TEMPLATE_TEST_CASE(
    "the strap-force rule fires before the speed rules when the strap takes "
    "the weight",
    "[fall_detection][force]", float, double) {
  using S = TestType;
  const PredictiveFallDetectorConfig<S> cfg;
  const double mass = 80;
  const Motion m = force_signature(0.4, mass, 150.0, 0.85 * mass * kG, 0.25, 0.15);
  const Run r = simulate<S>(m, cfg, mass, 0.004, 80.0, 0.005, 7u);
  INFO("rule " << dualmotor::to_string(r.rule) << " at " << r.t_detect << " v " << r.v_detect);
  REQUIRE(r.detected);
  CHECK(r.rule == FallRule::kStrapForce);
  PredictiveFallDetectorConfig<S> no_force = cfg;
  no_force.force_rule = false;
  const Run s = simulate<S>(m, no_force, mass, 0.004, 80.0, 0.005, 7u);
  CHECK((!s.detected || s.t_detect > r.t_detect));
}

TEMPLATE_TEST_CASE("no detection on normal movements", "[fall_detection][quiet]", float, double) {
  using S = TestType;
  Rng rng(1408u);
  const PredictiveFallDetectorConfig<S> cfg;
  const int n = dualmotor::test::random_cases(80);
  const char* names[] = {"sit-down", "stand-up", "walking", "stumble"};
  int fired = 0;
  for (int i = 0; i < n; ++i) {
    for (int kind = 0; kind < 4; ++kind) {
      const double mass = rng.uniform(45.0, 120.0);
      Motion m = kind == 0   ? sit_down(rng, mass)
                 : kind == 1 ? stand_up(rng, mass)
                 : kind == 2 ? walking(rng, mass)
                             : stumble(rng, mass);
      const double dt = (i % 2) ? 0.004 : 0.001;
      const double lc_rate = (i % 3) ? 80.0 : 10.0;
      const Run r = simulate<S>(m, cfg, mass, dt, lc_rate, 0.005, 500u + static_cast<unsigned>(i));
      INFO(names[kind] << " case " << i << " mass " << mass << " dt " << dt << ": fired "
                       << dualmotor::to_string(r.rule) << " at " << r.t_detect << " s, v "
                       << r.v_detect << ", peak down speed " << r.peak_down_speed);
      CHECK_FALSE(r.detected);
      if (r.detected) ++fired;
      if (kind == 0) CHECK(r.peak_down_speed > 0.45);  // the generator reaches 0.5-0.6 m/s
    }
  }
  CHECK(fired == 0);
}

TEMPLATE_TEST_CASE("the acceleration filter is tuned the same at any rate",
                   "[fall_detection][filter]", float, double) {
  using S = TestType;
  // A constant acceleration ramp in speed: the filtered estimate settles at the true value with
  // a time constant independent of dt (exact discretisation).
  for (double dt : {0.0005, 0.001, 0.004, 0.01}) {
    PredictiveFallDetectorConfig<S> cfg;
    cfg.speed_rule = cfg.predictive_rule = cfg.force_rule = false;
    PredictiveFallDetector<S> det(cfg);
    const double a = -3.0;
    const double tau = 1.0 / (2 * M_PI * 10.0);
    double t = 0;
    FallDetectionInput<S> in;
    in.mass = S(70);
    // Step from rest into the ramp; after time tau the filter reaches (1 - 1/e) of the step
    // (within one period's discretisation).
    det.step(in, S(dt));
    const int k = static_cast<int>(std::lround(tau / dt));
    for (int i = 1; i <= k; ++i) {
      t += dt;
      in.v0 = S(a * t);
      det.step(in, S(dt));
    }
    const double got = static_cast<double>(det.acceleration());
    const double want = a * (1 - std::exp(-k * dt / tau));
    INFO("dt " << dt);
    CHECK(got == Approx(want).epsilon(1e-3));
  }
}

TEMPLATE_TEST_CASE("detector steps do not allocate; validation names the field",
                   "[fall_detection][rt]", float, double) {
  using S = TestType;
  PredictiveFallDetector<S> det;
  FallDetectionInput<S> in;
  in.mass = S(70);
  std::size_t allocs = 0;
  for (int i = 0; i < 400; ++i) {
    in.v0 = S(-0.01) * S(i);
    in.x0 = S(1) - S(0.0001) * S(i);
    in.strap_force = S(150) + S(i);
    in.strap_force_new = (i % 12) == 0;
    in.strap_force_age = S(0.004);
    const bool d =
        dualmotor::test::counted(allocs, [&] { return det.step(in, S(0.004)).detected; });
    (void)d;
  }
  CHECK(allocs == 0);
  CHECK(det.detected());
  CHECK(det.result().since_detection > S(0));
  // NaN speed: no detection, counts reset.
  det.reset();
  in.v0 = std::numeric_limits<S>::quiet_NaN();
  for (int i = 0; i < 10; ++i) CHECK_FALSE(det.step(in, S(0.004)).detected);

  PredictiveFallDetectorConfig<S> bad;
  bad.v_predicted = S(0.3);  // below v_low
  const dualmotor::Validation v = bad.validate();
  REQUIRE(v.size() == 1);
  char buf[256];
  v[0].format(buf, sizeof buf);
  CHECK(std::strstr(buf, "fall_detection.v_predicted") != nullptr);
}

TEMPLATE_TEST_CASE("the interlock's detection model is conservative against the detector",
                   "[fall_detection][model]", float, double) {
  using S = TestType;
  Rng rng(1412u);
  for (int variant = 0; variant < 2; ++variant) {
    const PredictiveFallDetectorConfig<S> cfg =
        variant == 0 ? PredictiveFallDetectorConfig<S>{} : PredictiveFallDetectorConfig<S>::paper();
    for (int i = 0; i < 24; ++i) {
      const double a = rng.uniform(2.5, kG);
      const double dt = (i % 2) ? 0.004 : 0.001;
      const double t0 = rng.uniform(0.2, 0.4);
      // A constant-acceleration fall from rest (a 2 ms jerk ramp), nothing on the load cell.
      const Motion m = legs_give_way(t0, a, 0.002, 100.0);
      const Run r = simulate<S>(m, cfg, 80.0, dt, 80.0, 0.005, 300u + static_cast<unsigned>(i));
      REQUIRE(r.detected);
      // The model: the rules' threshold times, then the debounce (at least min_periods
      // periods), one period of sampling and one of the speed's differencing.
      const double debounce =
          std::fmax(static_cast<double>(cfg.debounce_time), cfg.min_periods * dt);
      const dualmotor::DetectionModel<S> d =
          dualmotor::model_detection(cfg, S(a), S(debounce), S(2 * dt));
      const double t_sim = r.t_detect - t0;
      INFO("variant " << variant << " a " << a << " dt " << dt << ": detector at " << t_sim
                      << " s (" << dualmotor::to_string(r.rule) << "), model " << d.time << " s, v "
                      << d.speed << ", lost " << d.height_lost);
      // Conservative (never earlier than the detector, 2 ms of sensor noise allowed) and not
      // far off (within 3 periods + the filter's lag).
      CHECK(t_sim <= static_cast<double>(d.time) + 0.002);
      CHECK(t_sim >= static_cast<double>(d.time) - 3 * dt - 0.02);
      CHECK(static_cast<double>(d.height_lost) ==
            Approx(0.5 * a * static_cast<double>(d.time * d.time)).epsilon(1e-4));
    }
  }
  // Degenerate input: no detection ever.
  const dualmotor::DetectionModel<S> z =
      dualmotor::model_detection(PredictiveFallDetectorConfig<S>{}, S(0), S(0), S(0));
  CHECK(std::isinf(static_cast<double>(z.speed)));
}

TEMPLATE_TEST_CASE("a stumble's dip before the fall counts in the height lost",
                   "[fall_detection][onset]", float, double) {
  using S = TestType;
  const PredictiveFallDetectorConfig<S> cfg;
  // A dip of 0.12 m (minimum jerk over 0.5 s, 0.45 m/s peak, below the predictive rule), a
  // 0.1 s pause, then a 5 m/s^2 collapse.
  const double d = 0.12, T = 0.5, t0 = 0.3, tf = t0 + T + 0.1;
  Motion m;
  m.onset = t0;
  m.accel = [=](double t) {
    if (t < tf) return -min_jerk_accel(t - t0, T, d);
    return -5.0 * std::fmin(1.0, (t - tf) / 0.01);
  };
  m.force = [](double) { return 150.0; };
  m.duration = tf + 1.0;
  const Run r = simulate<S>(m, cfg, 80.0, 0.004, 80.0, 0.005, 11u);
  INFO("detected at " << r.t_detect << " s, rule " << dualmotor::to_string(r.rule) << ", lost est "
                      << r.height_lost_est << " true " << r.height_lost_true);
  REQUIRE(r.detected);
  CHECK(r.t_detect > tf);
  // Counted from the dip's start (the peak hold sinks 0.01 m/s for 0.7 s: 7 mm under).
  CHECK(r.height_lost_est >= r.height_lost_true - 0.008);
  CHECK(r.height_lost_est > d);
}
