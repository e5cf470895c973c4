// SPDX-License-Identifier: MIT
// Randomised robustness of LiftController: random measurement sequences (healthy stretches,
// NaN, inf, huge, negative values, non-monotonic and future timestamps, bad dt, fault bits) and
// random operator input (every request, values incl. NaN/inf/huge, jog outside [-1, 1]).
// Invariant: every command is finite and within the actuator's limits, every period, and the
// run visits every mode (so the invariant is checked where it matters, not only in Fault).
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include <dualmotor/control/lift_controller.hpp>

#include "support/alloc_counter.hpp"
#include "support/random.hpp"

using dualmotor::Command;
using dualmotor::LiftConfig;
using dualmotor::LiftController;
using dualmotor::Measurements;
using dualmotor::Mode;
using dualmotor::OperatorInput;
using dualmotor::Request;
using dualmotor::test::Rng;

namespace {

// Extreme integer stamps: missing, far past/future, the ends of the range.
dualmotor::Tick special_tick(Rng& rng) {
  switch (rng.integer(0, 4)) {
    case 0:
      return dualmotor::kNoStamp;
    case 1:
      return std::numeric_limits<dualmotor::Tick>::max();
    case 2:
      return -(dualmotor::Tick(1) << 62);
    case 3:
      return dualmotor::Tick(1) << 62;
    default:
      return 0;
  }
}

template <typename S>
S special(Rng& rng) {
  switch (rng.integer(0, 7)) {
    case 0:
      return std::numeric_limits<S>::quiet_NaN();
    case 1:
      return std::numeric_limits<S>::infinity();
    case 2:
      return -std::numeric_limits<S>::infinity();
    case 3:
      return S(1e30);
    case 4:
      return S(-1e30);
    case 5:
      return std::numeric_limits<S>::max();
    case 6:
      return std::numeric_limits<S>::denorm_min();
    default:
      return S(rng.uniform(-1e4, 1e4));
  }
}

struct Result {
  long long steps = 0;
  long long violations = 0;
  std::array<long long, dualmotor::kModeCount> visits{};
  std::size_t allocations = 0;
  // First violation, for the message.
  double em1 = 0, em2 = 0, angle = 0, torque = 0;
  int mode = -1;
};

// One sequence: a "patient session" generator with healthy stretches and corruption bursts.
template <typename S>
void run_sequence(LiftController<S>& lc, Rng& rng, int steps, Result& res) {
  const auto& cfg = lc.config();
  const auto& p = cfg.actuator;
  const double corrupt = std::array<double, 5>{0.0, 0.001, 0.01, 0.1, 0.5}[rng.integer(0, 4)];
  double t = rng.uniform(0, 100), th1 = 0, th2 = 0, v0 = 0, w1 = 0, force = 250;
  double f_stamp = t, enc_stamp = t;
  bool falling = false;
  int hold = 0;
  for (int k = 0; k < steps; ++k) {
    double dt = 0.004;
    if (rng.uniform(0, 1) < 0.05) dt = rng.uniform(0.0005, 0.015);
    // Plausible motion: still, walking, falls (fast downward), stops.
    if (hold-- <= 0) {
      hold = rng.integer(10, 600);
      const int kind = rng.integer(0, 9);
      falling = kind == 0;
      v0 = kind < 5 ? 0.0 : rng.uniform(-0.4, 0.3);
      w1 = rng.integer(0, 3) == 0 ? rng.uniform(-790, 790) : 0.0;
      force = rng.integer(0, 1) ? rng.uniform(0, 560) : rng.uniform(0, 1400);
    }
    if (falling) v0 = std::max(-1.25, v0 - 7.0 * dt);
    const double w2 = p.R2 * (v0 / p.r - w1 / p.R1);
    t += dt;
    th1 += w1 * dt;
    th2 += w2 * dt;
    enc_stamp = t;
    if (rng.uniform(0, 1) < 0.3) f_stamp = t;  // ~75 Hz load cell
    Measurements<S> m;
    const auto us = [](double x) { return static_cast<dualmotor::Tick>(std::llround(x * 1e6)); };
    m.time = us(t);
    m.theta1 = S(th1);
    m.theta2 = S(th2);
    m.w1 = S(w1);
    m.w2 = S(w2);
    m.encoder_stamp = us(enc_stamp);
    m.force = S(force + rng.normal(0, 3));
    m.force_stamp = us(f_stamp);
    S sdt = S(dt);
    if (rng.uniform(0, 1) < corrupt) {
      switch (rng.integer(0, 11)) {
        case 0:
          m.time = special_tick(rng);
          break;
        case 1:
          m.theta1 = special<S>(rng);
          break;
        case 2:
          m.theta2 = special<S>(rng);
          break;
        case 3:
          m.w1 = special<S>(rng);
          break;
        case 4:
          m.w2 = special<S>(rng);
          break;
        case 5:
          m.encoder_stamp = special_tick(rng);
          break;
        case 6:
          m.force = special<S>(rng);
          break;
        case 7:
          m.force_stamp = special_tick(rng);
          break;
        case 8:
          sdt = special<S>(rng);
          break;
        case 9:
          m.time = us(t - rng.uniform(0, 10));
          break;  // clock going backwards
        case 10:
          m.faults = 1u << rng.integer(0, 6);
          break;
        default:
          sdt = S(rng.integer(0, 1) ? 0.0 : -0.004);
          break;
      }
    }
    OperatorInput<S> op;
    if (lc.status().mode == Mode::kFault && rng.uniform(0, 1) < 0.05) {
      op.request = Request::kReset;  // leave Fault often, so the other modes get exercised
    } else if (rng.uniform(0, 1) < 0.03) {
      op.request = static_cast<Request>(rng.integer(1, 8));
      const int vk = rng.integer(0, 9);
      if (op.request == Request::kSetPatientMass) {
        op.value = vk < 7 ? S(rng.uniform(30, 130)) : special<S>(rng);
      } else {
        op.value = vk < 7 ? S(rng.uniform(0, 600)) : special<S>(rng);
      }
      // Bias towards the sequence that reaches Assistance: mass, then the switch.
      if (rng.integer(0, 2) == 0) {
        op.request =
            lc.status().mass_valid ? Request::kSwitchToAssistance : Request::kSetPatientMass;
        op.value = S(rng.uniform(40, 110));
        if (lc.status().mode == Mode::kFault) op.request = Request::kReset;
      }
    }
    op.jog = rng.integer(0, 9) == 0 ? special<S>(rng) : S(rng.uniform(-1.5, 1.5));

    const Command<S> c = lc.step(m, op, sdt);

    ++res.steps;
    ++res.visits[static_cast<int>(lc.status().mode)];
    const bool finite =
        std::isfinite(double(c.em1_velocity)) && std::isfinite(double(c.em1_torque)) &&
        std::isfinite(double(c.em2_torque)) && std::isfinite(double(c.brake_torque)) &&
        std::isfinite(double(c.brake_angle));
    const bool in_limits = finite && std::abs(c.em2_torque) <= p.em2.peak_torque &&
                           std::abs(c.em1_velocity) <= p.em1.no_load_speed() &&
                           std::abs(c.em1_torque) <= p.em1.usable_peak_torque() &&
                           c.brake_angle >= cfg.brake.angle_open &&
                           c.brake_angle <= cfg.brake.angle_max && c.brake_torque >= S(0) &&
                           c.brake_torque <= cfg.brake.max_torque() &&
                           c.em1_mode == dualmotor::Em1Mode::kVelocity;
    if (!in_limits) {
      if (res.violations == 0) {
        res.em1 = double(c.em1_velocity);
        res.em2 = double(c.em2_torque);
        res.angle = double(c.brake_angle);
        res.torque = double(c.brake_torque);
        res.mode = static_cast<int>(lc.status().mode);
      }
      ++res.violations;
    }
  }
}

template <typename S>
Result run_all(long long total_steps, unsigned seed) {
  auto cfg = LiftConfig<S>::prototype(dualmotor::ForceAlgorithm::kFrictionOffsetDob);
  // The synthetic EM1 speed does not follow the command (no plant here): the EM1 tracking check
  // (tests/test_fault_campaign.cpp, case 24) would end every run in Fault before FallRecovery.
  cfg.safety.em1_tracking_fraction = S(10);
  LiftController<S> lc(cfg);
  Rng rng(seed);
  Result res;
  const int per = 2000;
  dualmotor::test::AllocationGuard g;
  while (res.steps < total_steps) {
    if (rng.integer(0, 3) == 0) lc.reset();
    run_sequence(lc, rng, per, res);
  }
  res.allocations = g.count();
  return res;
}

template <typename S>
void check(const Result& r) {
  INFO("steps " << r.steps << ", violations " << r.violations << " (first: em1 " << r.em1
                << " rad/s, em2 " << r.em2 << " N m, brake angle " << r.angle << " rad, brake "
                << r.torque << " N m, mode " << r.mode << ")");
  INFO("visits: Transfer " << r.visits[0] << ", Assistance " << r.visits[1] << ", FallArrest "
                           << r.visits[2] << ", FallRecovery " << r.visits[3] << ", Fault "
                           << r.visits[4]);
  if (std::getenv("DUALMOTOR_VERBOSE") != nullptr) {
    std::printf(
        "robustness: %lld steps, %lld violations, visits T %lld A %lld FA %lld FR %lld "
        "F %lld\n",
        r.steps, r.violations, r.visits[0], r.visits[1], r.visits[2], r.visits[3], r.visits[4]);
  }
  CHECK(r.violations == 0);
  CHECK(r.allocations == 0);
  for (long long v : r.visits) CHECK(v > 0);
}

}  // namespace

TEMPLATE_TEST_CASE("random measurement and operator sequences: commands finite and in limits",
                   "[robustness]", float, double) {
  using S = TestType;
  check<S>(run_all<S>(100000, 777u));  // 2 x 100k steps in the default suite
}

TEMPLATE_TEST_CASE("random sequences, long run", "[.stress][robustness]", float, double) {
  using S = TestType;
  // DUALMOTOR_TEST_CASES (200000 in CTest's stress label) x 100 steps; 10 M by default.
  const long long n = static_cast<long long>(dualmotor::test::random_cases(100000)) * 100;
  check<S>(run_all<S>(n, 778u));
}
