// SPDX-License-Identifier: MIT
// Branch coverage of the fall arrest, the FSM and the safety monitor (issue 13, "Coverage";
// docs/reliability.md lists what remains): every fail-closed default, refusal and fallback arm
// of FallDetector, FallArrest, predict_stop, ArrestPlanner, the feasibility helpers, ModeFsm's
// guards and SafetyMonitor::supervise(), each asserted against an independent
// oracle: a fine-step integration of the force profile, closed forms (u^2 / (2 d), the servo's
// slew rate, EM1's ramp R1 a / r), the documented contract (a non-finite input gives the full
// brake / the documented default) and invariants (the planned deceleration is the lowest that
// keeps the budget; the largest arrestable mass is the feasibility boundary).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <string>

#include "dualmotor/control/arrest_planner.hpp"
#include "dualmotor/control/fall.hpp"
#include "dualmotor/control/fsm.hpp"
#include "dualmotor/control/safety.hpp"
#include "support/random.hpp"

using dualmotor::ArrestFeasibility;
using dualmotor::ArrestLaw;
using dualmotor::ArrestPlan;
using dualmotor::ArrestPlanner;
using dualmotor::ArrestPlannerConfig;
using dualmotor::ArrestPlannerInput;
using dualmotor::ArrestStatus;
using dualmotor::BrakeCalibration;
using dualmotor::FallArrest;
using dualmotor::FallArrestConfig;
using dualmotor::FallArrestInput;
using dualmotor::FallArrestOutput;
using dualmotor::FallDetector;
using dualmotor::FallDetectorConfig;
using dualmotor::FallPhase;
using dualmotor::ForceProfile;
using dualmotor::Kinematics;
using dualmotor::Measurements;
using dualmotor::ServoTracker;
using dualmotor::StopPrediction;
using dualmotor::test::Rng;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Independent oracle for predict_stop(): the force of profile `p` at time t (hold, then a ramp
/// at p.rate towards f_final, then f_final), integrated with RK4 on (u, s) until u reaches 0.
/// Returns the distance (+inf if the body has not stopped by t_max).
double integrate_profile(double u0, double W, double M, const ForceProfile<double>& p,
                         double t_max = 30.0, double h = 1e-5) {
  if (u0 <= 0) return 0.0;
  auto force = [&](double t) {
    if (t < p.hold_time) return p.f_hold;
    const double move = p.rate * (t - p.hold_time);
    return p.f_final > p.f_hold ? std::fmin(p.f_final, p.f_hold + move)
                                : std::fmax(p.f_final, p.f_hold - move);
  };
  double u = u0, s = 0.0, t = 0.0;
  while (t < t_max) {
    const double k1 = (W - force(t)) / M;
    const double k2 = (W - force(t + 0.5 * h)) / M;
    const double k4 = (W - force(t + h)) / M;
    const double un = u + h * (k1 + 4.0 * k2 + k4) / 6.0;
    if (un <= 0.0) return s + 0.5 * u * h * u / (u - un);
    s += h * (u + 4.0 * (u + 0.25 * h * (k1 + k2)) + un) / 6.0;
    u = un;
    t += h;
  }
  return kInf;
}

/// The prototype's fall arrest block with a long braking time (tests set what they need).
template <typename S>
struct Arrest {
  dualmotor::ActuatorParams<S> p = dualmotor::prototype_params<S>();
  BrakeCalibration<S> cal = BrakeCalibration<S>::for_brake(p.brake);
  FallArrestConfig<S> cfg{};
  Arrest() { cfg.max_braking_time = S(10); }
  FallArrest<S> make() const { return FallArrest<S>(cfg, p, cal, ArrestPlannerConfig<S>{}); }
};

template <typename S>
FallArrestInput<S> falling(S v0, S w1 = S(-700), S w2 = S(300)) {
  FallArrestInput<S> in;
  in.v0 = v0;
  in.w1 = w1;
  in.w2 = w2;
  return in;
}

}  // namespace

// --------------------------------------------------------------------------------------------
// FallDetector

TEMPLATE_TEST_CASE("fall detector: a non-finite or non-positive period adds no debounce time",
                   "[coverage][fall][detector]", float, double) {
  using S = TestType;
  FallDetectorConfig<S> c;
  c.min_periods = 2;
  c.debounce_time = S(0.008);
  for (const S bad : {S(kNaN), S(0), S(-0.004), S(kInf)}) {
    FallDetector<S> d(c);
    // Far more than min_periods samples beyond the threshold, but no time counted: the
    // contract ("and at least debounce_time below -v_detect") keeps it quiet.
    for (int i = 0; i < 50; ++i) CHECK_FALSE(d.step(S(-1.5), S(1), i * 1000, bad));
    CHECK(d.count() == 50);
    // Valid periods then count from the time already held (none): two periods of 4 ms.
    CHECK_FALSE(d.step(S(-1.5), S(1), 50000, S(0.004)));
    CHECK(d.step(S(-1.5), S(0.9), 54000, S(0.004)));
    CHECK(d.detection().crossing_time == 0);  // the run began with the first sample
    CHECK(d.detection().height == S(0.9));
  }
  // With no debounce time, min_periods alone decides, whatever the period says.
  c.debounce_time = S(0);
  FallDetector<S> d(c);
  CHECK_FALSE(d.step(S(-1), S(0), 0, S(kNaN)));
  CHECK(d.step(S(-1), S(0), 1, S(kNaN)));
}

// --------------------------------------------------------------------------------------------
// FallArrest: the brake check's escalation and its bounded end (block on its own)

// Escalates a 70 kg arrest whose brake does nothing: the patient keeps accelerating downward
// (9 m/s^2) while the servo estimate closes; returns the time stepped [s]. (A constant speed
// would be a patient held by some force, which the check counts as braking.)
template <typename S>
S escalate_stuck(FallArrest<S>& fa, S dt) {
  fa.start(S(-1.0), S(70));
  S t = S(0);
  for (int i = 0; i < 500 && !fa.brake_ineffective(); ++i) {
    fa.step(falling(S(-1.0) - S(9) * t), dt);
    t += dt;
  }
  return t;
}

TEMPLATE_TEST_CASE(
    "fall arrest: an escalated arrest whose proof fails lowers with EM2, then the safe command",
    "[coverage][fall][arrest]", float, double) {
  using S = TestType;
  Arrest<S> a;
  REQUIRE(a.cfg.brake_check);  // on by default
  const S dt = S(0.004);
  FallArrest<S> fa = a.make();
  const S t_alarm = escalate_stuck(fa, dt);
  REQUIRE(fa.brake_ineffective());
  // The first window ends after the estimate's travel, the servo delay and one window.
  const S travel = (a.cal.angle_max - a.cal.angle_open) / a.cal.servo.max_speed;
  CHECK(t_alarm <= travel + a.cal.servo.delay + a.cfg.brake_check_delay + S(2) * dt);
  CHECK(fa.brake_check_value() < fa.brake_check_limit());
  // At rest (EM2 stopped, output still): the hand-over, EM1 to rest, then the proof.
  FallArrestInput<S> rest = falling(S(0), S(0), S(0));
  int i = 0;
  for (; i < 200 && fa.brake_proof() != 1; ++i) {
    const FallArrestOutput<S> o = fa.step(rest, dt);
    CHECK(!o.brake_fault);
  }
  REQUIRE(fa.brake_proof() == 1);
  CHECK(fa.phase() == FallPhase::kHandOver);
  // The output moves 6 mm while EM2 lets go: the proof fails, EM2 holds again at once.
  rest.x0 = S(-0.006);
  FallArrestOutput<S> o = fa.step(rest, dt);
  CHECK(fa.brake_proof() == 2);
  CHECK(o.em2_torque > S(0));  // the hold (70 kg: 1.53 N m), no longer ramped down
  CHECK(!o.brake_fault);
  o = fa.step(rest, dt);
  CHECK(o.v_ref < S(0));  // lowering
  CHECK(o.em2_torque > S(0));
  // A load-cell sample of the patient still hanging keeps the lowering going; one showing the
  // patient supported (below a quarter of the weight) for rest_time ends it in the fault.
  rest.force_new = true;
  rest.force = S(600);
  o = fa.step(rest, dt);
  CHECK(!o.brake_fault);
  rest.force = S(100);
  int k = 0;
  for (; k < 100 && !o.brake_fault; ++k) o = fa.step(rest, dt);
  CHECK(k * dt >= a.cfg.rest_time - dt);
  CHECK(k * dt <= a.cfg.rest_time + S(2) * dt);
  REQUIRE(o.brake_fault);
  CHECK(fa.brake_fault());
  // The safe command from then on, latched, whatever comes.
  for (int j = 0; j < 50; ++j) {
    o = fa.step(falling(S(-1.0)), dt);
    CHECK(o.brake_fault);
    CHECK(o.em2_torque == S(0));
    CHECK(o.em1_velocity == S(0));
    CHECK(o.brake_angle == a.cal.angle_max);
    CHECK(o.brake_torque == a.cal.max_torque());
  }
  CHECK(fa.phase() != FallPhase::kStopped);  // never handed over as a held arrest
}

TEMPLATE_TEST_CASE(
    "fall arrest: after an escalation the end is bounded by brake_proof_timeout + lower_time",
    "[coverage][fall][arrest]", float, double) {
  using S = TestType;
  Arrest<S> a;
  a.cfg.brake_proof_timeout = S(1);
  a.cfg.lower_time = S(2);
  const S dt = S(0.004);
  FallArrest<S> fa = a.make();
  escalate_stuck(fa, dt);
  REQUIRE(fa.brake_ineffective());
  // Never at rest (still sinking at 0.2 m/s, EM2 spinning): no proof; no load-cell sample, the
  // output keeps up with the lowering's reference: only the two bounds end it.
  FallArrestInput<S> in = falling(S(-0.2), S(0), S(50));
  S t = S(0), t_failed = S(-1);
  FallArrestOutput<S> o;
  for (int i = 0; i < 2000 && !o.brake_fault; ++i) {
    in.x0 = -S(0.2) * t;
    o = fa.step(in, dt);
    t += dt;
    if (t_failed < S(0) && fa.brake_proof() == 2) t_failed = t;
  }
  REQUIRE(o.brake_fault);
  CHECK(t_failed == Approx(double(a.cfg.brake_proof_timeout)).margin(2.0 * double(dt)));
  CHECK(fa.phase() == FallPhase::kHandOver);  // the lowering ran in the hand-over
  CHECK(t == Approx(double(a.cfg.brake_proof_timeout + a.cfg.lower_time)).margin(3.0 * double(dt)));
  CHECK(o.em2_torque == S(0));
  // EM2 stopped (the hand-over) but the output still sinking: no proof either; the timeout
  // fails it there, brake_proof_timeout after the escalation all the same.
  FallArrest<S> ho = a.make();
  escalate_stuck(ho, dt);
  FallArrestInput<S> sink = falling(S(-0.2), S(0), S(0));
  S th = S(0), th_handover = S(-1), th_failed = S(-1);
  for (int i = 0; i < 1000 && th_failed < S(0); ++i) {
    sink.x0 = -S(0.2) * th;
    ho.step(sink, dt);
    th += dt;
    if (th_handover < S(0) && ho.phase() == FallPhase::kHandOver) th_handover = th;
    if (ho.brake_proof() == 2) th_failed = th;
  }
  CHECK(th_handover > S(0));
  CHECK(th_handover < a.cfg.brake_proof_timeout - S(0.1));
  CHECK(th_failed == Approx(double(a.cfg.brake_proof_timeout)).margin(2.0 * double(dt)));
  CHECK(ho.phase() == FallPhase::kHandOver);
  CHECK(!ho.brake_fault());  // the lowering runs now
  // A stalled output (5 cm above the lowering's reference, at rest) also counts as supported:
  // the proof fails (6 mm), then the output stays where it is.
  FallArrest<S> st = a.make();
  escalate_stuck(st, dt);
  FallArrestInput<S> still = falling(S(0), S(0), S(0));
  for (int j = 0; j < 200 && st.brake_proof() != 1; ++j) st.step(still, dt);
  REQUIRE(st.brake_proof() == 1);
  still.x0 = S(-0.006);
  int n = 0;
  for (; n < 5000 && !st.step(still, dt).brake_fault; ++n) {
  }
  CHECK(st.brake_proof() == 2);
  // The reference runs 5 cm below at lower_speed, then rest_time.
  const double want = 0.05 / double(a.cfg.lower_speed) + double(a.cfg.rest_time);
  CHECK(double(n * dt) == Approx(want).margin(3.0 * double(dt)));
  // A non-finite speed at a window's end counts as falling at g: escalation.
  FallArrest<S> nf = a.make();
  nf.start(S(-1.0), S(70));
  for (int j = 0; j < 500 && !nf.brake_ineffective(); ++j) {
    nf.step(falling(j > 60 ? S(kNaN) : S(-1.0)), dt);
  }
  CHECK(nf.brake_ineffective());
  // Unknown mass: no check.
  FallArrest<S> um = a.make();
  um.start(S(-1.0), S(-1));
  for (int j = 0; j < 300; ++j) um.step(falling(S(-1.0)), dt);
  CHECK(!um.brake_ineffective());
  // Off: no check.
  Arrest<S> off;
  off.cfg.brake_check = false;
  FallArrest<S> fo = off.make();
  fo.start(S(-1.0), S(70));
  for (int j = 0; j < 300; ++j) fo.step(falling(S(-1.0)), dt);
  CHECK(!fo.brake_ineffective());
}

TEMPLATE_TEST_CASE(
    "fall arrest: the brake check with non-finite samples: a window starts at a finite speed",
    "[coverage][fall][arrest]", float, double) {
  using S = TestType;
  Arrest<S> a;
  const S dt = S(0.004);
  // A clean stuck brake escalates at the end of its first window.
  FallArrest<S> clean = a.make();
  const S t_clean = escalate_stuck(clean, dt);
  REQUIRE(clean.brake_ineffective());
  // The same fall with no speed until then (the estimate engages meanwhile: it needs none), no
  // EM2 speed at all (counts as 0: no friction) and load-cell samples that are all NaN (count as
  // none: the weight stands in): the window starts at the first finite speed, one window later
  // it escalates, still the missing brake.
  FallArrest<S> fa = a.make();
  fa.start(S(-1.0), S(70));
  const int n_nan = static_cast<int>(t_clean / dt);
  S t = S(0);
  int i = 0;
  for (; i < 1000 && !fa.brake_ineffective(); ++i) {
    FallArrestInput<S> in = falling(i < n_nan ? S(kNaN) : S(-1.0) - S(9) * t, S(-700), S(kNaN));
    in.force_new = true;
    in.force = S(kNaN);
    fa.step(in, dt);
    t += dt;
  }
  REQUIRE(fa.brake_ineffective());
  CHECK(double(t) == Approx(double(n_nan * dt + a.cfg.brake_check_delay)).margin(2.0 * double(dt)));
  CHECK(fa.brake_check_value() < fa.brake_check_limit());
  CHECK(fa.phase() == FallPhase::kBraking);  // EM2's speed unknown: never counts as stopped
}

TEMPLATE_TEST_CASE(
    "fall arrest: EM1's ramp on escalation starts at the measured speed, else at its own",
    "[coverage][fall][arrest]", float, double) {
  using S = TestType;
  Arrest<S> a;
  const S dt = S(0.004);
  const S dw = a.p.em1.usable_peak_torque() / a.p.em1.inertia * dt;  // EM1 at its peak torque
  // w1 is unused while braking (EM1 follows its own reference); on escalation its ramp to rest
  // starts from the measured speed: NaN -> EM1's own reference -em1_speed(); an upward speed
  // (+500 rad/s) ramps down to 0 at the same slope.
  for (const S w1 : {S(kNaN), S(500)}) {
    INFO("w1 " << w1);
    FallArrest<S> fa = a.make();
    fa.start(S(-1.0), S(70));
    const S w_start = std::isfinite(double(w1)) ? w1 : -fa.em1_speed();
    REQUIRE(std::abs(w_start) > S(3) * dw);
    S t = S(0);
    FallArrestOutput<S> o;
    for (int i = 0; i < 500 && !o.brake_ineffective; ++i) {
      o = fa.step(falling(S(-1.0) - S(9) * t, w1), dt);
      t += dt;
    }
    REQUIRE(o.brake_ineffective);
    const S sign = w_start < S(0) ? S(1) : S(-1);
    CHECK(double(o.em1_velocity) == Approx(double(w_start + sign * dw)).epsilon(1e-5));
    o = fa.step(falling(S(-1.0) - S(9) * t, w1), dt);
    CHECK(double(o.em1_velocity) == Approx(double(w_start + S(2) * sign * dw)).epsilon(1e-5));
    // At rest once |w| < dw, after ceil(|w_start| / dw) periods in all.
    int k = 2;
    for (; k < 10000 && o.em1_velocity != S(0); ++k) o = fa.step(falling(S(-0.5), w1), dt);
    CHECK(k == static_cast<int>(std::ceil(double(std::abs(w_start) / dw) - 1e-6)));
  }
  // A period of no time after the escalation: EM2's stop gain is the full torque at 5 cm/s
  // (no period to keep stable), the request hold - (tau2_max / 0.05) v0.
  FallArrest<S> fa = a.make();
  escalate_stuck(fa, dt);
  REQUIRE(fa.brake_ineffective());
  const S v0 = S(-0.001);
  const FallArrestOutput<S> o = fa.step(falling(v0), S(0));
  const double hold = 70.0 * double(a.p.g) * double(a.p.r) / double(a.p.R2);
  CHECK(double(o.em2_feedforward) == Approx(hold).epsilon(1e-5));
  const double tau2 = double(a.p.em2.peak_torque);
  CHECK(double(o.em2_torque_request) ==
        Approx(double(o.em2_feedforward) - tau2 / 0.05 * double(v0)).epsilon(1e-5));
  CHECK(o.em2_torque == o.em2_torque_request);
  CHECK(fa.phase() == FallPhase::kBraking);
}

TEMPLATE_TEST_CASE(
    "fall arrest: the proof needs a position; the lowering's speed without one, and its floor",
    "[coverage][fall][arrest]", float, double) {
  using S = TestType;
  Arrest<S> a;
  const S dt = S(0.004);
  FallArrest<S> fa = a.make();
  escalate_stuck(fa, dt);
  REQUIRE(fa.brake_ineffective());
  // At rest but no position (or no speed): the proof, which watches the position, never starts.
  FallArrestInput<S> rest = falling(S(0), S(0), S(0));
  rest.x0 = S(kNaN);
  for (int i = 0; i < 200; ++i) fa.step(rest, dt);
  CHECK(fa.brake_proof() == 0);
  CHECK(fa.phase() == FallPhase::kHandOver);
  FallArrestInput<S> nov = rest;
  nov.v0 = S(kNaN);
  nov.x0 = S(0);
  fa.step(nov, dt);
  CHECK(fa.brake_proof() == 0);  // no speed: not at rest, the rest time restarts
  rest.x0 = S(0);
  int n = 0;
  for (; n < 200 && fa.brake_proof() != 1; ++n) fa.step(rest, dt);
  CHECK(double(n * dt) == Approx(double(a.cfg.rest_time)).margin(1.5 * double(dt)));
  REQUIRE(fa.brake_proof() == 1);
  rest.x0 = S(-0.006);  // the proof fails (6 mm > 5 mm): the lowering from here
  fa.step(rest, dt);
  REQUIRE(fa.brake_proof() == 2);
  // No position: the lowering runs at lower_speed exactly; NaN load-cell samples show nothing
  // (the patient never counts as supported): no fault.
  FallArrestInput<S> in = falling(S(-0.1), S(0), S(0));
  in.x0 = S(kNaN);
  in.force_new = true;
  in.force = S(kNaN);
  for (int i = 0; i < 2 * static_cast<int>(a.cfg.rest_time / dt); ++i) {
    const FallArrestOutput<S> o = fa.step(in, dt);
    CHECK(o.v_ref == -a.cfg.lower_speed);
    CHECK(!o.brake_fault);
  }
  // The output far above its reference (1 m) and still moving: the reference speed at its
  // floor, -5 lower_speed; moving, it does not count as stalled: no fault.
  in.x0 = S(1);
  in.force_new = false;
  for (int i = 0; i < 2 * static_cast<int>(a.cfg.rest_time / dt); ++i) {
    const FallArrestOutput<S> o = fa.step(in, dt);
    CHECK(double(o.v_ref) == Approx(-5.0 * double(a.cfg.lower_speed)).epsilon(1e-6));
    CHECK(!o.brake_fault);
  }
  // No speed there: not at rest, so not stalled either.
  in.v0 = S(kNaN);
  for (int i = 0; i < 2 * static_cast<int>(a.cfg.rest_time / dt); ++i) {
    const FallArrestOutput<S> o = fa.step(in, dt);
    CHECK(!o.brake_fault);
  }
  CHECK(!fa.brake_fault());
  // At rest there, it is stalled (> 5 cm above): the fault after rest_time.
  in.v0 = S(0);
  int k = 0;
  FallArrestOutput<S> o;
  for (; k < 200 && !o.brake_fault; ++k) o = fa.step(in, dt);
  CHECK(double(k * dt) == Approx(double(a.cfg.rest_time)).margin(1.5 * double(dt)));
  CHECK(o.brake_fault);
}

TEMPLATE_TEST_CASE(
    "fall arrest: a window ending with no speed counts a fall at g, against what EM2 did",
    "[coverage][fall][arrest]", float, double) {
  // A patient held at 1.6 m/s down after a detection at 3 m/s: EM2's speed loop (the reference
  // 3 m/s less a_d t, below the patient's speed) drives downward at its limit. The first window
  // ends without a speed sample: counted as a fall at g, its force differs from the same
  // window with the speed measured (no deceleration) by exactly (m + M2) g; with EM2 pushing
  // down, that still shows the brake: no escalation, and the next window starts at the next
  // sample with a speed.
  using S = TestType;
  Arrest<S> a;
  const S dt = S(0.004);
  const double m = 70.0;
  const double M2 = double(a.p.em2.inertia) * double(a.p.R2 / a.p.r) * double(a.p.R2 / a.p.r);
  FallArrest<S> ref = a.make();
  ref.start(S(-3), S(m));
  int i_end = -1;
  for (int i = 0; i < 500 && i_end < 0; ++i) {
    const FallArrestOutput<S> o = ref.step(falling(S(-1.6)), dt);
    CHECK(o.em2_torque == -a.p.em2.peak_torque);
    if (ref.brake_check_limit() > S(0)) i_end = i;
  }
  REQUIRE(i_end > 0);
  FallArrest<S> fa = a.make();
  fa.start(S(-3), S(m));
  for (int i = 0; i <= i_end; ++i) fa.step(falling(i == i_end ? S(kNaN) : S(-1.6)), dt);
  CHECK(fa.brake_check_limit() == ref.brake_check_limit());
  CHECK(double(ref.brake_check_value() - fa.brake_check_value()) ==
        Approx((m + M2) * double(a.p.g)).epsilon(1e-4));
  CHECK(fa.brake_check_value() > fa.brake_check_limit());
  CHECK(!fa.brake_ineffective());
  // Two more windows (no deceleration: the brake clearly there): still no escalation, and the
  // worst window stays the one without a speed.
  const S worst = fa.brake_check_value();
  for (int i = 0; i < static_cast<int>(S(2.5) * a.cfg.brake_check_delay / dt); ++i) {
    fa.step(falling(S(-1.6)), dt);
  }
  CHECK(!fa.brake_ineffective());
  CHECK(fa.brake_check_value() == worst);
  CHECK(fa.phase() == FallPhase::kBraking);
}

// --------------------------------------------------------------------------------------------
// FallArrest: start()'s defaults, the Idle and Stopped holds, the period guard

TEMPLATE_TEST_CASE("fall arrest: a non-finite or upward detection speed arrests as from -0.9 m/s",
                   "[coverage][fall][arrest]", float, double) {
  using S = TestType;
  Arrest<S> a;
  const S dt = S(0.002);
  for (const S bad : {S(kNaN), S(kInf), S(-kInf), S(0), S(0.5)}) {
    FallArrest<S> ref = a.make();
    FallArrest<S> fa = a.make();
    ref.start(S(-0.9), S(70));
    fa.start(bad, S(70));
    INFO("v_detect " << bad);
    CHECK(fa.detected_speed() == S(-0.9));
    // The whole paper-law sequence equals the one started at the paper's detection speed:
    // v_ref = -0.9 + a_d t, the brake at the law's torque.
    for (int i = 0; i < 40; ++i) {
      const FallArrestOutput<S> o = fa.step(falling(S(-0.8)), dt);
      const FallArrestOutput<S> r = ref.step(falling(S(-0.8)), dt);
      CHECK(o.v_ref == r.v_ref);
      CHECK(o.brake_torque == r.brake_torque);
      CHECK(o.em2_torque == r.em2_torque);
    }
    CHECK(fa.phase() == FallPhase::kBraking);
  }
  // Closed form of the first period: v_ref = v_det + a_d dt.
  FallArrest<S> fa = a.make();
  fa.start(S(kNaN), S(70));
  const FallArrestOutput<S> o = fa.step(falling(S(-0.8)), dt);
  CHECK(o.v_ref == Approx(-0.9 + 1.0 * 0.002).epsilon(1e-5));
}

TEST_CASE("fall arrest (planner): non-finite height arguments count as no height lost",
          "[coverage][fall][arrest][planner]") {
  using S = double;
  Arrest<S> a;
  a.cfg.method = ArrestLaw::kPlanner;
  const ArrestPlannerConfig<S> pc{};
  const S left0 = pc.budget - pc.distance_margin;
  struct Case {
    S x_det, lost, x0, height_lost;  // the last: what the plan must count
  };
  const Case cases[] = {
      {kNaN, kNaN, -0.10, 0.10},  // x_det -> 0, lost -> 0: lost = 0 - x0
      {0.50, -0.30, 0.45, 0.05},  // a negative loss counts as none
      {0.50, kInf, 0.50, 0.00},   // an infinite loss counts as none
      {-kInf, 0.05, 0.0, 0.05},   // x_det -> 0
      {0.50, 0.05, 0.40, 0.15},   // valid: lost + (x_det - x0)
  };
  for (const Case& c : cases) {
    FallArrest<S> fa = a.make();
    fa.start(-0.9, 70, c.x_det, c.lost);
    FallArrestInput<S> in = falling(-0.9);
    in.x0 = c.x0;
    const FallArrestOutput<S> o = fa.step(in, 0.001);
    INFO("x_det " << c.x_det << " lost " << c.lost << " x0 " << c.x0);
    CHECK(o.plan.budget_left == Approx(left0 - c.height_lost).margin(1e-12));
  }
}

TEMPLATE_TEST_CASE(
    "fall arrest: Idle and Stopped hold with the full brake; a bad period adds no time",
    "[coverage][fall][arrest]", float, double) {
  using S = TestType;
  Arrest<S> a;
  FallArrest<S> fa = a.make();
  // Idle (never started): the safe hold, nothing changes.
  for (int i = 0; i < 3; ++i) {
    const FallArrestOutput<S> o = fa.step(falling(S(-1)), S(0.001));
    CHECK(o.phase == FallPhase::kIdle);
    CHECK_FALSE(o.phase_changed);
    CHECK(o.brake_torque == a.cal.max_torque());
    CHECK(o.brake_angle == a.cal.angle_max);
    CHECK(o.em1_velocity == S(0));
    CHECK(o.em2_torque == S(0));
  }
  CHECK(fa.elapsed() == S(0));
  // A non-finite, zero or negative period: no time passes, EM2 stopped does not debounce.
  fa.start(S(-1), S(70));
  for (const S bad : {S(kNaN), S(0), S(-1), S(-kInf)}) {
    const FallArrestOutput<S> o = fa.step(falling(S(-1), S(-700), S(0)), bad);
    CHECK(o.phase == FallPhase::kBraking);
  }
  CHECK(fa.elapsed() == S(0));
  // Drive to Stopped: EM2 still (w2 = 0), EM1 ramp to 0, output at rest.
  const S dt = S(0.001);
  int n = 0;
  while (fa.phase() != FallPhase::kStopped && n < 20000) {
    fa.step(falling(S(0), S(0), S(0)), dt);
    ++n;
  }
  REQUIRE(fa.phase() == FallPhase::kStopped);
  const S t0 = fa.elapsed();
  for (int i = 0; i < 5; ++i) {
    const FallArrestOutput<S> o = fa.step(falling(S(-0.3), S(100), S(50)), dt);
    CHECK(o.phase == FallPhase::kStopped);
    CHECK(o.brake_torque == a.cal.max_torque());
    CHECK(o.brake_angle == a.cal.angle_max);
    CHECK(o.em1_velocity == S(0));
  }
  CHECK(fa.elapsed() == Approx(t0 + 5 * dt).epsilon(1e-5));
}

// --------------------------------------------------------------------------------------------
// FallArrest: Braking

TEMPLATE_TEST_CASE("fall arrest: a non-finite output speed gives EM2 zero torque, flagged",
                   "[coverage][fall][arrest]", float, double) {
  using S = TestType;
  Arrest<S> a;
  for (const bool planned : {false, true}) {
    a.cfg.method = planned ? ArrestLaw::kPlanner : ArrestLaw::kPaper;
    FallArrest<S> fa = a.make();
    fa.start(S(-1), S(70));
    for (const S v : {S(kNaN), S(kInf), S(-kInf)}) {
      const FallArrestOutput<S> o = fa.step(falling(v), S(0.001));
      INFO("planned " << planned << " v0 " << v);
      CHECK(o.em2_torque == S(0));  // never the clamp's downward limit
      CHECK(o.em2_saturated);
      CHECK_FALSE(std::isfinite(static_cast<double>(o.em2_torque_request)));
      CHECK(o.brake_torque > S(0));
    }
  }
}

TEST_CASE("fall arrest: EM2 never counts as stopped on a non-finite speed; the timeout closes",
          "[coverage][fall][arrest]") {
  using S = double;
  Arrest<S> a;
  a.cfg.max_braking_time = 0.1;
  const S dt = 0.004;
  // Reference: w2 = 0 hands over after stop_time (0.02 s = 5 periods).
  {
    FallArrest<S> fa = a.make();
    fa.start(-1, 70);
    int n = 0;
    while (fa.phase() == FallPhase::kBraking && n < 100) {
      fa.step(falling(-1.0, -700.0, 0.0), dt);
      ++n;
    }
    CHECK(n == 5);
  }
  FallArrest<S> fa = a.make();
  fa.start(-1, 70);
  int n = 0;
  FallArrestOutput<S> o;
  while (fa.phase() == FallPhase::kBraking && n < 100) {
    o = fa.step(falling(-1.0, -700.0, kNaN), dt);
    ++n;
    if (fa.phase() == FallPhase::kBraking) CHECK(o.brake_torque < a.cal.max_torque());
  }
  // The timeout: t >= 0.1 s after 25 periods (26 with rounding), brake fully closed.
  CHECK(n >= 25);
  CHECK(n <= 26);
  CHECK(o.phase_changed);
  CHECK(o.phase == FallPhase::kHandOver);
  CHECK(o.brake_torque == a.cal.max_torque());
  CHECK(o.brake_angle == a.cal.angle_max);
}

TEST_CASE("fall arrest: the servo estimate passed in predicts the brake torque without moving",
          "[coverage][fall][arrest]") {
  using S = double;
  Arrest<S> a;
  for (const bool planned : {false, true}) {
    a.cfg.method = planned ? ArrestLaw::kPlanner : ArrestLaw::kPaper;
    FallArrest<S> fa = a.make();
    fa.start(-1, 70);
    const ServoTracker<S> servo(a.cal.angle_max, a.cal.servo.max_speed);
    FallArrestInput<S> in = falling(-1.0);
    in.servo = &servo;
    const S h = 0.002;
    const FallArrestOutput<S> o = fa.step(in, h);
    ServoTracker<S> copy = servo;
    const S predicted = copy.step(o.brake_angle, h);
    // Closed form of the servo: from angle_max towards the command at max_speed.
    const S want_angle = std::max(o.brake_angle, a.cal.angle_max - a.cal.servo.max_speed * h);
    CHECK(predicted == Approx(want_angle));
    CHECK(o.brake_torque_estimate == Approx(a.cal.torque_at(predicted)));
    CHECK(servo.angle() == a.cal.angle_max);  // the controller steps it, not the block
    if (planned) {
      // The planner sees the brake fully closed: EM2 has nothing to add; from an open brake
      // (the block's own estimate) it fills the gap.
      CHECK(o.plan.em2_force == 0.0);
      FallArrest<S> own = a.make();
      own.start(-1, 70);
      CHECK(own.step(falling(-1.0), h).plan.em2_force > 0.0);
    }
  }
}

TEST_CASE("fall arrest (planner): an invalid mass closes the brake fully, no feedforward",
          "[coverage][fall][arrest][planner]") {
  using S = double;
  Arrest<S> a;
  a.cfg.method = ArrestLaw::kPlanner;
  for (const S mass : {kNaN, 0.0, -5.0, kInf}) {
    FallArrest<S> fa = a.make();
    fa.start(-1, mass);
    for (int i = 0; i < 20; ++i) {
      const FallArrestOutput<S> o = fa.step(falling(-1.0), 0.002);
      INFO("mass " << mass << " period " << i);
      CHECK(o.plan.status == ArrestStatus::kInvalidInput);
      CHECK(o.brake_torque == a.cal.max_torque());
      CHECK(o.em2_feedforward == 0.0);
      // No deceleration is planned, so the reference stays at the detection speed.
      CHECK(o.v_ref == -1.0);
    }
  }
}

TEST_CASE("fall arrest (planner): past the budget the brake is saturated at full effort",
          "[coverage][fall][arrest][planner]") {
  using S = double;
  Arrest<S> a;
  a.cfg.method = ArrestLaw::kPlanner;
  const ArrestPlannerConfig<S> pc{};
  FallArrest<S> fa = a.make();
  fa.start(-1.5, 90, 0.0, 0.35);  // 0.35 m of the 0.38 m left already lost at 1.5 m/s
  const FallArrestOutput<S> o = fa.step(falling(-1.5), 0.001);
  CHECK(o.plan.status == ArrestStatus::kCannotKeepBudget);
  CHECK(o.brake_saturated);
  CHECK(o.plan.brake_torque == Approx(pc.brake_torque_max));
  CHECK(o.plan.em2_force == Approx(pc.em2_force_max()));
  CHECK(o.plan.stop_distance_from_onset > pc.budget - pc.distance_margin);
}

TEST_CASE("fall arrest: the hand-over ramp of EM1 (closed forms of each law and start speed)",
          "[coverage][fall][arrest]") {
  using S = double;
  const S h = 0.001;
  struct Case {
    ArrestLaw law;
    bool max_force;
    S w1;  // EM1 speed at the hand-over (NaN: unknown)
  };
  const Case cases[] = {
      {ArrestLaw::kPaper, false, -700.0},   {ArrestLaw::kPaper, false, kNaN},
      {ArrestLaw::kPaper, false, 60.0},     {ArrestLaw::kPaper, true, -700.0},
      {ArrestLaw::kPlanner, false, -700.0},
  };
  for (const Case& c : cases) {
    Arrest<S> a;
    a.cfg.method = c.law;
    a.cfg.law.max_force = c.max_force;
    FallArrest<S> fa = a.make();
    const Kinematics<S> kin(a.p);
    fa.start(-1, 70);
    FallArrestOutput<S> last;
    int n = 0;
    while (fa.phase() == FallPhase::kBraking && n < 1000) {
      last = fa.step(falling(-0.5, c.w1, 0.0), h);
      ++n;
    }
    REQUIRE(fa.phase() == FallPhase::kHandOver);
    // The rate: as fast as EM1 can (max-force mode), or R1 a / r with the law's (planner: the
    // last plan's) deceleration, whichever is lower.
    S a_d = c.law == ArrestLaw::kPlanner ? last.plan.a_d : a.cfg.law.a_d;
    S rate = fa.em1_max_accel();
    if (!c.max_force) rate = std::min(rate, kin.R1 * a_d / kin.r);
    const S w0 = std::isfinite(c.w1) ? c.w1 : -fa.em1_speed();
    INFO("law " << dualmotor::to_string(c.law) << " max_force " << c.max_force << " w1 " << c.w1);
    S w = w0;
    for (int i = 0; i < 5; ++i) {
      const FallArrestOutput<S> o = fa.step(falling(-0.5, c.w1, 0.0), h);
      w = w < 0 ? std::min(w + rate * h, 0.0) : std::max(w - rate * h, 0.0);
      CHECK(o.em1_velocity == Approx(w).epsilon(1e-9));
      CHECK(o.v_ref == Approx(kin.em1_contribution(w)).epsilon(1e-9));
      CHECK(o.brake_torque == a.cal.max_torque());
    }
    // The ramp ends exactly at 0 (no overshoot), then a non-finite speed never counts as rest.
    for (int i = 0; i < 100000 && w != 0.0; ++i) {
      w = fa.step(falling(-0.5, c.w1, 0.0), h).em1_velocity;
    }
    CHECK(w == 0.0);
    for (int i = 0; i < 500; ++i) fa.step(falling(kNaN, c.w1, 0.0), h);
    CHECK(fa.phase() == FallPhase::kHandOver);
    int k = 0;
    while (fa.phase() == FallPhase::kHandOver && k < 1000) {
      fa.step(falling(0.0, 0.0, 0.0), h);
      ++k;
    }
    CHECK(fa.phase() == FallPhase::kStopped);
    CHECK(k * h == Approx(a.cfg.rest_time).margin(1.5 * h));
  }
}

// --------------------------------------------------------------------------------------------
// predict_stop

TEST_CASE("predict_stop: every piece and exit against a fine-step integration",
          "[coverage][arrest][oracle]") {
  const double M = 80.0, W = 70.0 * 9.80665;
  struct Case {
    const char* what;
    double u;
    ForceProfile<double> p;
    bool stops;
  };
  const Case cases[] = {
      {"stops during the dead time", 0.9, {W + 400, 0.5, W + 900, 1e4}, true},
      {"through the dead time, then the ramp up", 0.9, {W + 100, 0.05, W + 900, 1e4}, true},
      {"weight not held during the dead time, then up", 0.9, {W - 300, 0.04, W + 800, 2e4}, true},
      {"a step (infinite rate): straight to f_final", 0.9, {W, 0.03, W + 500, kInf}, true},
      {"no dead time, a step", 1.2, {W + 50, 0.0, W + 500, kInf}, true},
      {"brake slewing down, stops in the ramp", 0.5, {W + 1500, 0.0, W + 100, 2e3}, true},
      {"brake slewing down, stops after the ramp", 1.5, {W + 600, 0.0, W + 100, 2e4}, true},
      {"slewing down below the weight: never stops", 1.5, {W + 200, 0.0, W - 50, 2e4}, false},
      {"ramping, but the final force does not exceed the weight",
       1.0,
       {W - 500, 0.02, W, 1e4},
       false},
      {"down-ramp from below the weight", 0.6, {W - 100, 0.01, W - 400, 1e4}, false},
      {"flat, no rate: the one force throughout", 0.9, {W + 300, 0.02, W + 300, 0.0}, true},
      {"flat, a NaN rate: the one force throughout", 0.9, {W + 300, 0.02, W + 300, kNaN}, true},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    const StopPrediction<double> got = dualmotor::predict_stop(c.u, W, M, c.p);
    const double want = integrate_profile(c.u, W, M, c.p);
    CHECK(got.stops == c.stops);
    if (c.stops) {
      CHECK(got.distance == Approx(want).margin(1e-5));
      CHECK(std::isfinite(got.time));
    } else {
      CHECK(std::isinf(got.distance));
      CHECK(std::isinf(got.time));
      CHECK(std::isinf(want));
    }
  }
  // Closed forms: inside the dead time u^2 / (2 dA) and u / dA; with a step, the hold's part
  // plus u_A^2 / (2 dC).
  const ForceProfile<double> hold{W + 400, 0.5, W + 900, 1e4};
  const StopPrediction<double> a = dualmotor::predict_stop(0.9, W, M, hold);
  CHECK(a.distance == Approx(0.81 / (2 * 400 / M)));
  CHECK(a.time == Approx(0.9 / (400 / M)));
  const ForceProfile<double> step{W + 100, 0.03, W + 500, kInf};
  const double dA = 100 / M, uA = 0.9 - dA * 0.03;
  const StopPrediction<double> b = dualmotor::predict_stop(0.9, W, M, step);
  CHECK(b.distance == Approx(0.9 * 0.03 - 0.5 * dA * 0.03 * 0.03 + uA * uA / (2 * 500 / M)));
  // A flat profile whatever its rate: u^2 / (2 d), d = (f - W) / M.
  for (const double rate : {0.0, -5.0, kNaN}) {
    const ForceProfile<double> flat{W + 300, 0.02, W + 300, rate};
    CHECK(dualmotor::predict_stop(0.9, W, M, flat).distance == Approx(0.81 / (2 * 300 / M)));
  }
  // Not falling (or a NaN speed): nothing to stop.
  for (const double u : {0.0, -0.4, kNaN}) {
    const StopPrediction<double> z = dualmotor::predict_stop(u, W, M, hold);
    CHECK(z.distance == 0.0);
    CHECK(z.time == 0.0);
    CHECK(z.stops);
  }
}

TEST_CASE("predict_stop: random profiles of every shape agree with the integration",
          "[coverage][arrest][oracle]") {
  Rng rng(1313u);
  const int n = dualmotor::test::random_cases(200);
  int up = 0, down = 0, never = 0;
  for (int i = 0; i < n; ++i) {
    const double M = rng.uniform(40.0, 200.0);
    const double W = rng.uniform(0.6, 1.0) * M * 9.80665;
    ForceProfile<double> p;
    p.f_hold = W + rng.uniform(-600.0, 1500.0);
    p.hold_time = rng.uniform(0.0, 1.0) < 0.3 ? 0.0 : rng.uniform(0.0, 0.1);
    p.f_final = W + rng.uniform(-300.0, 1500.0);
    p.rate = rng.uniform(0.0, 1.0) < 0.1 ? kInf : rng.uniform(500.0, 3e4);
    const double u = rng.uniform(0.05, 1.5);
    const StopPrediction<double> got = dualmotor::predict_stop(u, W, M, p);
    const double want = integrate_profile(u, W, M, p, 10.0, 2e-5);
    INFO("case " << i << ": u " << u << " W " << W << " M " << M << " hold " << p.f_hold << " for "
                 << p.hold_time << " final " << p.f_final << " rate " << p.rate);
    if (!std::isfinite(want)) {
      CHECK((!got.stops || got.time > 9.9));
      ++never;
      continue;
    }
    (p.f_final > p.f_hold ? up : down)++;
    REQUIRE(got.stops);
    CHECK(got.distance == Approx(want).margin(2e-5 + 1e-4 * want));
  }
  CHECK(up > n / 5);
  CHECK(down > n / 5);
  CHECK(never > 0);
}

// --------------------------------------------------------------------------------------------
// ArrestPlanner::plan() and step()

TEST_CASE("arrest planner: invalid inputs fail closed, each one", "[coverage][arrest][planner]") {
  const ArrestPlanner<double> planner;
  const ArrestPlannerConfig<double>& c = planner.config();
  struct Case {
    double v0, lost, mass;
  };
  const Case cases[] = {{kNaN, 0.0, 70},   {kInf, 0.0, 70},  {-1.0, kNaN, 70}, {-1.0, kInf, 70},
                        {-1.0, 0.0, kNaN}, {-1.0, 0.0, 0.0}, {-1.0, 0.0, -3},  {-1.0, 0.0, kInf}};
  for (const Case& k : cases) {
    const ArrestPlan<double> p = planner.plan(k.v0, k.lost, k.mass, 0.0, 0.0);
    INFO("v0 " << k.v0 << " lost " << k.lost << " mass " << k.mass);
    CHECK(p.status == ArrestStatus::kInvalidInput);
    CHECK(p.brake_torque == c.brake_torque_max);
    CHECK(p.brake_force == Approx(c.brake_force_max()));
    CHECK(std::isinf(p.stop_distance));
    CHECK(std::isinf(p.stop_distance_from_onset));
    CHECK(std::isinf(p.stop_time));
  }
}

TEST_CASE("arrest planner: unknown brake force and clock count as open and at detection",
          "[coverage][arrest][planner]") {
  const ArrestPlanner<double> planner;
  const double dead = planner.config().dead_time();
  const ArrestPlan<double> ref = planner.plan(-0.9, 0.04, 80, 0.0, 0.0);
  for (const double fb : {kNaN, -kInf, -100.0}) {
    for (const double t : {kNaN, -1.0, 0.0}) {
      const ArrestPlan<double> p = planner.plan(-0.9, 0.04, 80, fb, t);
      CHECK(p.a_d == ref.a_d);
      CHECK(p.stop_distance == ref.stop_distance);
    }
  }
  // Past the dead time the remaining dead time is 0, whatever the time: the same plan.
  const ArrestPlan<double> late = planner.plan(-0.9, 0.04, 80, 500.0, dead);
  for (const double t : {dead + 0.01, dead + 5.0, kInf}) {
    const ArrestPlan<double> p = planner.plan(-0.9, 0.04, 80, 500.0, t);
    CHECK(p.a_d == late.a_d);
    CHECK(p.stop_distance == late.stop_distance);
  }
  // A brake force above the capacity counts as the capacity.
  const ArrestPlan<double> full =
      planner.plan(-0.9, 0.04, 80, planner.config().brake_force_max(), 0.0);
  const ArrestPlan<double> over = planner.plan(-0.9, 0.04, 80, 1e9, 0.0);
  CHECK(over.stop_distance == full.stop_distance);
  CHECK(over.em2_force == full.em2_force);
}

TEST_CASE("arrest planner: the status follows the lowest deceleration that keeps the budget",
          "[coverage][arrest][planner]") {
  Rng rng(1314u);
  const int n = dualmotor::test::random_cases(300);
  int count[4] = {0, 0, 0, 0};
  for (int i = 0; i < n; ++i) {
    ArrestPlannerConfig<double> c;
    // A stiff strap or a rigid one (a soft strap's stretch grows with the deceleration faster
    // than the stop shortens at low speeds, and "lowest" is then not unique).
    c.strap_stiffness = rng.uniform(0.0, 1.0) < 0.5 ? 0.0 : rng.uniform(1e5, 1e6);
    const ArrestPlanner<double> planner(c);
    const double mass = rng.uniform(40.0, 160.0);
    const double u = rng.uniform(0.0, 1.8);
    const double lost = rng.uniform(0.0, 0.3);
    const double fb = rng.uniform(0.0, 1.0) < 0.3 ? rng.uniform(0.0, c.brake_force_max()) : 0.0;
    const ArrestPlan<double> p = planner.plan(-u, lost, mass, fb, 0.0);
    INFO("case " << i << ": u " << u << " lost " << lost << " mass " << mass << " fb " << fb);
    const double mp = mass * (1 + c.mass_margin);
    const double hold = c.dead_time();
    const double left = c.budget - c.distance_margin - lost;
    REQUIRE(p.status != ArrestStatus::kInvalidInput);
    count[static_cast<int>(p.status)]++;
    CHECK(p.budget_left == Approx(left));
    CHECK(p.planning_mass == Approx(mp));
    if (p.status == ArrestStatus::kCannotKeepBudget) {
      CHECK(planner.drop_to_stop(p.a_max, u, mp, fb, hold) > left);
      CHECK(p.a_d == p.a_max);
      CHECK(p.brake_force == Approx(c.brake_force_max()));
      CHECK(p.em2_force == Approx(c.em2_force_max()));
      CHECK(std::isinf(p.a_required));
      continue;
    }
    // The oracle: a_required keeps the budget and 0.2 % less does not (or it is 0).
    CHECK(planner.drop_to_stop(p.a_required, u, mp, fb, hold) <= left + 1e-9);
    if (p.a_required > 1e-6) {
      CHECK(planner.drop_to_stop(p.a_required * 0.998 - 1e-9, u, mp, fb, hold) > left);
    }
    const ArrestStatus want = p.a_required <= c.a_preferred   ? ArrestStatus::kWithinBudget
                              : p.a_required <= c.a_tolerable ? ArrestStatus::kNeedsTolerable
                                                              : ArrestStatus::kNeedsAboveTolerable;
    CHECK(p.status == want);
    CHECK(p.a_d == Approx(std::min(std::max(p.a_required, c.a_min), p.a_max)));
    CHECK(p.stop_distance_from_onset == Approx(lost + p.stop_distance + p.strap_stretch));
    CHECK(p.stop_distance_from_onset <= c.budget - c.distance_margin + 1e-9);
  }
  for (int s = 0; s < 4; ++s) {
    INFO("status " << dualmotor::to_string(static_cast<ArrestStatus>(s)));
    CHECK(count[s] > 0);
  }
}

TEST_CASE("arrest planner: standing still needs no deceleration; a_d never exceeds the capacity",
          "[coverage][arrest][planner]") {
  const ArrestPlanner<double> planner;
  const ArrestPlannerConfig<double>& c = planner.config();
  // Not falling: the budget is kept at a = 0, planned at a_min.
  for (const double v0 : {0.0, 0.3}) {
    const ArrestPlan<double> p = planner.plan(v0, 0.0, 70, 0.0, 0.0);
    CHECK(p.status == ArrestStatus::kWithinBudget);
    CHECK(p.a_required == 0.0);
    CHECK(p.a_d == c.a_min);
    CHECK(p.stop_distance == 0.0);
  }
  // A mass whose capacity leaves less than a_min (a_cap = (F_max - m_p g) / M): a_d = a_max.
  const double reach = c.brake_factor() * c.brake_force_max() + c.em2_force_max();
  for (const double mass : {345.0, 360.0, 400.0}) {
    const double mp = mass * (1 + c.mass_margin);
    const double a_cap = (reach - mp * c.g) / (mp + c.moving_mass);
    REQUIRE(a_cap < c.a_min);
    const ArrestPlan<double> p = planner.plan(0.0, 0.0, mass, 0.0, 0.0);
    INFO("mass " << mass);
    CHECK(p.a_max == Approx(a_cap));
    CHECK(p.a_d == Approx(a_cap));  // negative beyond the capacity, as documented
    CHECK(p.force_target == Approx(reach));
  }
}

TEST_CASE("arrest planner: the brake lag model holds for the dead time, then slews at its rate",
          "[coverage][arrest][planner]") {
  ArrestPlanner<double> planner;
  const ArrestPlannerConfig<double>& c = planner.config();
  const double dead = c.dead_time(), rate = c.force_rate(), h = 0.003;
  ArrestPlannerInput<double> in;
  in.v0 = -1.0;
  in.mass = 80;
  in.brake_torque = -1;            // the planner's own model
  in.time_since_detection = kNaN;  // the planner's own clock
  planner.reset(0.0);
  double t = 0.0, model = 0.0;
  for (int i = 0; i < 200; ++i) {
    const ArrestPlan<double> p = planner.step(in, h);
    // The closed form of the model: 0 until the dead time, then at most rate per second
    // towards the command (the period straddling the dead time counts its active part).
    const double active = std::min(std::max(t + h - dead, 0.0), h);
    const double d = p.brake_force - model;
    model += std::min(std::max(d, -rate * active), rate * active);
    t += h;
    INFO("period " << i);
    CHECK(planner.state().brake_force_model == Approx(model).margin(1e-9));
    CHECK(planner.state().time == Approx(t));
    CHECK(planner.state().periods == i + 1);
    CHECK(planner.state().brake_force_command == p.brake_force);
    if (t <= dead) CHECK(model == 0.0);
  }
  CHECK(model == Approx(planner.state().brake_force_command));  // reached the command
  // From a brake above the target (the patient at rest): slews down at the rate.
  planner.reset(c.brake_force_max());
  in.v0 = 0.0;
  const double t_in = dead + 0.1;
  in.time_since_detection = t_in;  // given: the dead time is over
  const ArrestPlan<double> p = planner.step(in, h);
  CHECK(p.brake_force < c.brake_force_max() - rate * h);
  CHECK(planner.state().brake_force_model == Approx(c.brake_force_max() - rate * h));
  // A bad period: the clock and the model do not move.
  const double m0 = planner.state().brake_force_model, t0 = planner.state().time;
  for (const double bad : {kNaN, 0.0, -0.1}) planner.step(in, bad);
  CHECK(planner.state().brake_force_model == m0);
  CHECK(planner.state().time == t0);
  // A given brake torque and time are what the plan uses.
  in.v0 = -0.8;
  in.brake_torque = 2.0;
  in.time_since_detection = 0.01;
  const ArrestPlan<double> given = planner.step(in, h);
  const ArrestPlan<double> direct = planner.plan(-0.8, 0.0, 80, c.R2 * 2.0 / c.r, 0.01);
  CHECK(given.a_d == direct.a_d);
  CHECK(given.stop_distance == direct.stop_distance);
}

// --------------------------------------------------------------------------------------------
// max_arrestable_mass, arrest_feasibility and its message

TEST_CASE("largest arrestable mass: the feasibility boundary; 0 for bad or hopeless input",
          "[coverage][arrest][planner]") {
  const ArrestPlannerConfig<double> c;
  for (const double v : {0.9, -0.9, 0.6}) {
    const double m = dualmotor::max_arrestable_mass(c, v, 0.041, c.a_tolerable);
    INFO("speed " << v << " max mass " << m);
    REQUIRE(m > 20.0);
    CHECK(dualmotor::arrest_feasibility(c, 0.995 * m, v, 0.041).feasible);
    CHECK_FALSE(dualmotor::arrest_feasibility(c, 1.005 * m, v, 0.041).feasible);
  }
  CHECK(dualmotor::max_arrestable_mass(c, 0.9, 0.041, c.a_tolerable) ==
        dualmotor::max_arrestable_mass(c, -0.9, 0.041, c.a_tolerable));
  for (const double bad : {kNaN, kInf}) {
    CHECK(dualmotor::max_arrestable_mass(c, bad, 0.0, 2.0) == 0.0);
    CHECK(dualmotor::max_arrestable_mass(c, 0.9, bad, 2.0) == 0.0);
    CHECK(dualmotor::max_arrestable_mass(c, 0.9, 0.0, bad) == 0.0);
  }
  // More height already lost than the budget: not even a vanishing mass fits.
  CHECK(dualmotor::max_arrestable_mass(c, 0.9, c.budget, 2.0) == 0.0);
}

TEST_CASE("arrest feasibility: each verdict's message, and a truncated buffer",
          "[coverage][arrest][planner]") {
  const ArrestPlannerConfig<double> c;
  char buf[400];
  // Invalid: the mass or the detection state.
  for (const double mass : {kNaN, 0.0, -1.0}) {
    const ArrestFeasibility<double> f = dualmotor::arrest_feasibility(c, mass, -0.9, 0.041);
    CHECK_FALSE(f.feasible);
    CHECK(f.status == ArrestStatus::kInvalidInput);
    f.format(buf, sizeof buf);
    CHECK(std::string(buf).find("invalid mass") != std::string::npos);
  }
  for (const double bad : {kNaN, kInf}) {
    CHECK(dualmotor::arrest_feasibility(c, 70.0, bad, 0.041).status == ArrestStatus::kInvalidInput);
    CHECK(dualmotor::arrest_feasibility(c, 70.0, -0.9, bad).status == ArrestStatus::kInvalidInput);
  }
  // Too heavy for the brake to hold: the static capacity 1.2 x 2700 N holds 330 kg with g.
  const double hold_mass = c.brake_factor() * c.brake_hold_force() / (c.g * (1 + c.mass_margin));
  const ArrestFeasibility<double> heavy =
      dualmotor::arrest_feasibility(c, 1.01 * hold_mass, -0.3, 0.0);
  CHECK_FALSE(heavy.holds);
  CHECK_FALSE(heavy.feasible);
  heavy.format(buf, sizeof buf);
  CHECK(std::string(buf).find("cannot hold") != std::string::npos);
  const ArrestFeasibility<double> held =
      dualmotor::arrest_feasibility(c, 0.99 * hold_mass, -0.3, 0.0);
  CHECK(held.holds);
  // Feasible and infeasible: the verdict word and the numbers.
  const ArrestFeasibility<double> ok = dualmotor::arrest_feasibility(c, 68.0, -0.9, 0.041);
  const ArrestFeasibility<double> no = dualmotor::arrest_feasibility(c, 150.0, -0.9, 0.041);
  CHECK(ok.feasible);
  CHECK_FALSE(no.feasible);
  const int n = ok.format(buf, sizeof buf);
  CHECK(std::string(buf).rfind("fall arrest feasible for 68.0 kg", 0) == 0);
  no.format(buf, sizeof buf);
  CHECK(std::string(buf).rfind("fall arrest infeasible for 150.0 kg", 0) == 0);
  // A short buffer: truncated, terminated, and the return value is the full length.
  ok.format(buf, sizeof buf);
  // (The size is read at run time: the compiler is not to see the deliberate truncation.)
  char small[12];
  const volatile std::size_t small_size = sizeof small;
  std::memset(small, 'x', sizeof small);
  CHECK(ok.format(small, small_size) == n);
  CHECK(std::strlen(small) == sizeof small - 1);
  CHECK(std::string(small) == std::string(buf).substr(0, sizeof small - 1));
  CHECK(ok.format(nullptr, 0) == n);
}

// --------------------------------------------------------------------------------------------
// ModeFsm: every refusal arm

namespace {

using dualmotor::Event;
using dualmotor::FsmLimits;
using dualmotor::Guard;
using dualmotor::GuardInputs;
using dualmotor::Mode;
using dualmotor::ModeFsm;
using dualmotor::RefusalCode;

/// Inputs that pass every guard of the default configuration (a 70 kg patient at rest).
GuardInputs<double> passing() {
  GuardInputs<double> in;
  in.strap_force = 100;
  in.mass = 70;
  in.mass_known = true;
  in.value = 100;
  return in;
}

/// An FSM driven into `m` through the table's own transitions.
ModeFsm<double> fsm_in(Mode m) {
  ModeFsm<double> f;
  const GuardInputs<double> in = passing();
  auto go = [&](Event e) { REQUIRE(f.handle(e, in).accepted); };
  switch (m) {
    case Mode::kTransfer:
      break;
    case Mode::kAssistance:
      go(Event::kSwitchToAssistance);
      break;
    case Mode::kFallArrest:
      go(Event::kSwitchToAssistance);
      go(Event::kFallDetected);
      break;
    case Mode::kFallRecovery:
      go(Event::kSwitchToAssistance);
      go(Event::kFallDetected);
      go(Event::kAtRest);
      break;
    case Mode::kFault:
      go(Event::kFaultRaised);
      break;
  }
  REQUIRE(f.mode() == m);
  return f;
}

}  // namespace

TEST_CASE("mode FSM: an event without a row is refused, a switch to the mode as already in it",
          "[coverage][fsm]") {
  constexpr int kEvents = 13;  // kUp .. kFaultRaised
  int already = 0, not_allowed = 0;
  for (int mi = 0; mi < dualmotor::kModeCount; ++mi) {
    const Mode m = static_cast<Mode>(mi);
    for (int ei = 0; ei < kEvents; ++ei) {
      const Event e = static_cast<Event>(ei);
      bool listed = false;
      for (const dualmotor::Transition& t : dualmotor::kTransitions) {
        listed = listed || (t.from == m && t.event == e);
      }
      if (listed) continue;
      ModeFsm<double> f = fsm_in(m);
      const dualmotor::FsmOutcome o = f.handle(e, passing());
      INFO(dualmotor::to_string(m) << " / " << dualmotor::to_string(e));
      CHECK_FALSE(o.accepted);
      CHECK(f.mode() == m);
      CHECK(o.to == m);
      CHECK(o.refusal.mode == m);
      CHECK(o.refusal.event == e);
      const bool same = (m == Mode::kAssistance && e == Event::kSwitchToAssistance) ||
                        (m == Mode::kTransfer && e == Event::kSwitchToTransfer);
      CHECK(o.refusal.code ==
            (same ? RefusalCode::kAlreadyInMode : RefusalCode::kNotAllowedInMode));
      (same ? already : not_allowed)++;
    }
  }
  CHECK(already == 2);
  CHECK(not_allowed > 30);
}

TEST_CASE("mode FSM: each guard refuses with its code and numbers, NaN included",
          "[coverage][fsm]") {
  FsmLimits<double> lim;  // the prototype's
  dualmotor::FsmConfig<double> cfg;
  const ModeFsm<double> f(cfg, lim);
  const Event e = Event::kSwitchToAssistance;
  auto code = [&](Guard g, const GuardInputs<double>& in) { return f.check(g, e, in).code; };
  const GuardInputs<double> ok = passing();
  for (const Guard g : {Guard::kNone, Guard::kAssistanceAllowed, Guard::kTransferAllowed,
                        Guard::kUnloadingInRange, Guard::kMassInRange, Guard::kFaultCleared}) {
    CHECK(code(g, ok) == RefusalCode::kNone);
  }
  // Assistance, in the order of the checks.
  GuardInputs<double> in = ok;
  for (const double F : {lim.hs_capacity + 1, kNaN}) {
    in.strap_force = F;
    const dualmotor::Refusal r = f.check(Guard::kAssistanceAllowed, e, in);
    CHECK(r.code == RefusalCode::kStrapLoadExceedsHs);
    CHECK(r.limit == static_cast<float>(lim.hs_capacity));
  }
  in = ok;
  in.mass_known = false;
  CHECK(code(Guard::kAssistanceAllowed, in) == RefusalCode::kMassUnknown);
  for (const double m : {cfg.mass_min - 1, lim.mass_max + 1, kNaN}) {
    in = ok;
    in.mass = m;
    const dualmotor::Refusal r = f.check(Guard::kAssistanceAllowed, e, in);
    INFO("mass " << m);
    CHECK(r.code == RefusalCode::kMassOutOfRange);
    CHECK(r.limit == static_cast<float>(lim.mass_max));
    CHECK(r.lo == static_cast<float>(cfg.mass_min));
  }
  // A brake weaker than the mass range: m g above the brake's force.
  FsmLimits<double> weak = lim;
  weak.brake_force = 150 * lim.g;
  const ModeFsm<double> fw(cfg, weak);
  in = ok;
  in.mass = 151;
  const dualmotor::Refusal rb = fw.check(Guard::kAssistanceAllowed, e, in);
  CHECK(rb.code == RefusalCode::kMassExceedsBrake);
  CHECK(rb.value == Approx(151 * lim.g));
  CHECK(rb.limit == Approx(150 * lim.g));
  in.mass = 149;
  CHECK(fw.check(Guard::kAssistanceAllowed, e, in).code == RefusalCode::kNone);
  for (const double v : {cfg.max_switch_speed * 1.01, -cfg.max_switch_speed * 1.01, kNaN}) {
    in = ok;
    in.v0 = v;
    CHECK(code(Guard::kAssistanceAllowed, in) == RefusalCode::kOutputMoving);
  }
  in = ok;
  in.v0 = -cfg.max_switch_speed;  // the limit itself is allowed
  CHECK(code(Guard::kAssistanceAllowed, in) == RefusalCode::kNone);
  // The fall-arrest interlock: only when it evaluated the mass.
  in = ok;
  in.arrest_feasible = false;
  CHECK(code(Guard::kAssistanceAllowed, in) == RefusalCode::kNone);
  in.arrest_checked = true;
  in.arrest_max_mass = 65;
  in.arrest_distance = 0.45;
  const dualmotor::Refusal ra = f.check(Guard::kAssistanceAllowed, e, in);
  CHECK(ra.code == RefusalCode::kArrestInfeasible);
  CHECK(ra.value == 70.0f);
  CHECK(ra.limit == 65.0f);
  CHECK(ra.lo == Approx(0.45));
  in.arrest_feasible = true;
  CHECK(code(Guard::kAssistanceAllowed, in) == RefusalCode::kNone);
  // Transfer, the set-points, the reset.
  for (const double F : {lim.hold_capacity + 1, kNaN}) {
    in = ok;
    in.strap_force = F;
    CHECK(code(Guard::kTransferAllowed, in) == RefusalCode::kLoadExceedsHold);
  }
  for (const double v : {-1.0, lim.hs_capacity + 1, kNaN}) {
    in = ok;
    in.value = v;
    CHECK(code(Guard::kUnloadingInRange, in) == RefusalCode::kUnloadingOutOfRange);
  }
  for (const double v : {0.0, lim.hs_capacity}) {
    in = ok;
    in.value = v;
    CHECK(code(Guard::kUnloadingInRange, in) == RefusalCode::kNone);
  }
  for (const double v : {cfg.mass_min - 0.1, lim.mass_max + 0.1, kNaN}) {
    in = ok;
    in.value = v;
    CHECK(code(Guard::kMassInRange, in) == RefusalCode::kMassOutOfRange);
  }
  in = ok;
  in.fault_present = true;
  in.fault_value = 12.5;
  in.fault_limit = 10;
  const dualmotor::Refusal rf = f.check(Guard::kFaultCleared, Event::kReset, in);
  CHECK(rf.code == RefusalCode::kFaultPersists);
  CHECK(rf.value == 12.5f);
  CHECK(rf.limit == 10.0f);
  CHECK(rf.event == Event::kReset);
}

TEST_CASE("mode FSM: the Mermaid text in a short buffer is a terminated prefix, length exact",
          "[coverage][fsm]") {
  const int n = dualmotor::write_mermaid(nullptr, 0);
  REQUIRE(n > 200);
  std::string full(static_cast<std::size_t>(n) + 1, '\0');
  CHECK(dualmotor::write_mermaid(&full[0], full.size()) == n);
  full.resize(static_cast<std::size_t>(n));
  CHECK(full.find("stateDiagram-v2") != std::string::npos);
  // Every size from 1 to past the end, read at run time: each line's snprintf is cut somewhere.
  volatile std::size_t step = 7;
  for (std::size_t size = 1; size < full.size() + 3; size += step) {
    std::string buf(size, 'x');
    CHECK(dualmotor::write_mermaid(&buf[0], size) == n);
    const std::size_t len = std::strlen(buf.c_str());
    INFO("size " << size);
    CHECK(len == std::min(size - 1, full.size()));
    CHECK(buf.substr(0, len) == full.substr(0, len));
  }
}

// --------------------------------------------------------------------------------------------
// SafetyMonitor::supervise(): tracking, slack, which wins, the latch

namespace {

using dualmotor::FaultCause;
using dualmotor::SafetyConfig;
using dualmotor::SafetyFault;
using dualmotor::SafetyMonitor;
using dualmotor::Supervision;

}  // namespace

TEST_CASE("safety supervise: EM1 tracking and strap slack need their time; tracking wins",
          "[coverage][safety]") {
  const auto p = dualmotor::prototype_params<double>();
  const SafetyConfig<double> cfg;
  const double track = cfg.em1_tracking_fraction * p.em1.no_load_speed();
  const double dt = 0.004;  // em1_tracking_time / dt = 62.5: no tie with the limit
  // Tracking: only in the HF modes, only beyond the limit, for longer than the time.
  Supervision<double> s;
  s.em1_supervised = true;
  s.w1_command = 0;
  s.w1 = 1.01 * track;
  {
    SafetyMonitor<double> mon(cfg, p);
    int n = 0;
    while (!mon.latched() && n < 1000) {
      mon.supervise(s, dt);
      ++n;
    }
    CHECK(mon.fault().cause == FaultCause::kEm1Tracking);
    CHECK(mon.fault().limit == Approx(track));
    // More than em1_tracking_time: the first period after it.
    CHECK(n == static_cast<int>(std::ceil(cfg.em1_tracking_time / dt)));
  }
  for (const double bad_dt : {kNaN, 0.0, -1.0}) {
    SafetyMonitor<double> mon(cfg, p);
    for (int i = 0; i < 200; ++i) mon.supervise(s, bad_dt);
    CHECK_FALSE(mon.latched());  // no time passes
  }
  {
    SafetyMonitor<double> mon(cfg, p);
    Supervision<double> t = s;
    t.em1_supervised = false;  // Assistance: EM1 is not the one holding
    for (int i = 0; i < 200; ++i) mon.supervise(t, dt);
    CHECK_FALSE(mon.latched());
    t.em1_supervised = true;
    t.w1 = 0.99 * track;
    for (int i = 0; i < 200; ++i) mon.supervise(t, dt);
    CHECK_FALSE(mon.latched());
  }
  // Slack: assisting, set-point >= 2x slack_force, below slack_force, long enough, over enough
  // new samples.
  Supervision<double> k;
  k.assisting = true;
  k.force_desired = 2 * cfg.slack_force;
  k.force = 0.5 * cfg.slack_force;
  {
    SafetyMonitor<double> mon(cfg, p);
    // One new sample, then held ones: never slack, however long.
    k.force_new = true;
    mon.supervise(k, dt);
    k.force_new = false;
    for (int i = 0; i < 100; ++i) mon.supervise(k, dt);
    CHECK_FALSE(mon.latched());
    // Two more new samples make slack_samples (3): it latches at once (time is long past).
    k.force_new = true;
    mon.supervise(k, dt);
    CHECK_FALSE(mon.latched());
    mon.supervise(k, dt);
    CHECK(mon.fault().cause == FaultCause::kStrapSlack);
    CHECK(mon.fault().value == Approx(0.5 * cfg.slack_force));
  }
  for (const bool assisting : {false, true}) {
    SafetyMonitor<double> mon(cfg, p);
    Supervision<double> q = k;
    q.assisting = assisting;
    q.force_desired = assisting ? 1.99 * cfg.slack_force : k.force_desired;
    for (int i = 0; i < 100; ++i) mon.supervise(q, dt);
    CHECK_FALSE(mon.latched());
  }
  // Both in the same period: the tracking fault is the period's cause. The slack check gets
  // its third new sample exactly in the period the tracking time runs out.
  {
    SafetyMonitor<double> mon(cfg, p);
    Supervision<double> both = k;
    both.em1_supervised = true;
    both.w1 = 2 * track;
    const int fire = static_cast<int>(std::ceil(cfg.em1_tracking_time / dt));
    for (int i = 1; i <= fire; ++i) {
      both.force_new = i > fire - cfg.slack_samples;
      mon.supervise(both, dt);
      if (i < fire) REQUIRE_FALSE(mon.latched());
    }
    CHECK(mon.fault().cause == FaultCause::kEm1Tracking);
    CHECK(mon.current().cause == FaultCause::kEm1Tracking);
    // Without the tracking error the same samples give the slack fault.
    SafetyMonitor<double> only(cfg, p);
    Supervision<double> slack = both;
    slack.em1_supervised = false;
    for (int i = 1; i <= fire; ++i) {
      slack.force_new = i > fire - cfg.slack_samples;
      only.supervise(slack, dt);
    }
    CHECK(only.fault().cause == FaultCause::kStrapSlack);
  }
  // A taut strap (at slack_force or above) is never slack.
  {
    SafetyMonitor<double> mon(cfg, p);
    Supervision<double> taut = k;
    taut.force = cfg.slack_force;
    for (int i = 0; i < 100; ++i) mon.supervise(taut, dt);
    CHECK_FALSE(mon.latched());
  }
  // A latched fault stays the first cause (raised or supervised).
  {
    SafetyMonitor<double> mon(cfg, p);
    SafetyFault f;
    f.cause = FaultCause::kInternal;
    mon.raise(f);
    SafetyFault g;
    g.cause = FaultCause::kStrapSlack;
    mon.raise(g);
    CHECK(mon.fault().cause == FaultCause::kInternal);
    for (int i = 0; i < 100; ++i) mon.supervise(s, dt);
    CHECK(mon.fault().cause == FaultCause::kInternal);
    CHECK(mon.current().cause == FaultCause::kEm1Tracking);
  }
}

// --------------------------------------------------------------------------------------------
// The remaining small arms of the planner's helpers

TEST_CASE("arrest planner helpers: stretch, status names, the hold-limited largest mass",
          "[coverage][arrest][planner]") {
  ArrestPlannerConfig<double> c;
  // A strap is not compressed: no stretch without tension, F / k with it, none when rigid.
  c.strap_stiffness = 5e4;
  CHECK(c.stretch(1000.0) == Approx(0.02));
  CHECK(c.stretch(0.0) == 0.0);
  CHECK(c.stretch(-300.0) == 0.0);
  c.strap_stiffness = 0;
  CHECK(c.stretch(1000.0) == 0.0);
  // Every status has its own name; a raw value outside the set is "?".
  CHECK(std::string(dualmotor::to_string(ArrestStatus::kInvalidInput)) == "InvalidInput");
  CHECK(std::string(dualmotor::to_string(ArrestStatus::kCannotKeepBudget)) == "CannotKeepBudget");
  CHECK(std::string(dualmotor::to_string(static_cast<ArrestStatus>(5))) == "?");
  CHECK(std::string(dualmotor::to_string(static_cast<ArrestStatus>(200))) == "?");
  // From rest (nothing to stop) the largest mass is what the force limits allow: the smaller of
  // the reach (brake + EM2, F - m g > 0) and the static hold, over g (1 + mass_margin).
  for (const double em2 : {0.0, 2.18, 8.0}) {
    for (const double ratio : {1.0, 1.2, 2.0}) {
      ArrestPlannerConfig<double> k;
      k.em2_peak_torque = em2;
      k.brake_static_ratio = ratio;
      const double reach = k.brake_force_max() + k.em2_force_max();
      const double hold = k.brake_hold_force();
      const double want = std::min(reach, hold) / (k.g * (1 + k.mass_margin));
      INFO("EM2 " << em2 << " N m, static ratio " << ratio);
      CHECK(dualmotor::max_arrestable_mass(k, 0.0, 0.0, k.a_tolerable) ==
            Approx(want).epsilon(1e-9));
    }
  }
}

TEST_CASE("arrest planner step: a negative time or a NaN torque fall back to the own model",
          "[coverage][arrest][planner]") {
  ArrestPlanner<double> a, b;
  ArrestPlannerInput<double> in;
  in.v0 = -0.9;
  in.mass = 75;
  ArrestPlannerInput<double> own = in;  // brake_torque -1 and time -1: the documented defaults
  in.brake_torque = kNaN;
  in.time_since_detection = -0.5;
  for (int i = 0; i < 60; ++i) {
    const ArrestPlan<double> pa = a.step(in, 0.002);
    const ArrestPlan<double> pb = b.step(own, 0.002);
    CHECK(pa.a_d == pb.a_d);
    CHECK(pa.brake_force == pb.brake_force);
    CHECK(a.state().brake_force_model == b.state().brake_force_model);
  }
  CHECK(a.state().brake_force_model > 0.0);  // the model moved after the dead time
}

// --------------------------------------------------------------------------------------------
// SafetyMonitor: screen()'s first sample, both encoders at once, the slow clock, the reset

namespace {

// One healthy period at 250 Hz with the strap at 300 N (fresh sample).
template <typename S = double>
Measurements<S> healthy(int k) {
  Measurements<S> m;
  m.time = 4000 * (k + 1);
  m.encoder_stamp = m.time;
  m.force = S(300);
  m.force_stamp = m.time;
  return m;
}

// screen() then step(), as the controller calls them.
template <typename S>
const SafetyFault& period(SafetyMonitor<S>& mon, const Measurements<S>& raw, S dt) {
  return mon.step(mon.screen(raw), dt);
}

}  // namespace

TEST_CASE("safety screen: a non-finite first load-cell sample has nothing to stand in for it",
          "[coverage][safety]") {
  const auto p = dualmotor::prototype_params<double>();
  SafetyMonitor<double> mon(SafetyConfig<double>{}, p);
  Measurements<double> m = healthy(0);
  m.force = kNaN;
  const Measurements<double> s = mon.screen(m);
  CHECK(std::isnan(s.force));  // passed through: no good sample to hold
  CHECK(mon.step(s, 0.004).cause == FaultCause::kNonFinite);
  // After a good sample the same NaN is held (up to force_nonfinite_samples).
  SafetyMonitor<double> held(SafetyConfig<double>{}, p);
  CHECK_FALSE(period(held, healthy(0), 0.004).active());
  Measurements<double> bad = healthy(1);
  bad.force = kNaN;
  CHECK(held.screen(bad).force == 300.0);
}

TEMPLATE_TEST_CASE(
    "safety screen: both encoders inconsistent in the same sample, EM1's is reported",
    "[coverage][safety]", float, double) {
  using S = TestType;
  const auto p = dualmotor::prototype_params<S>();
  const SafetyConfig<S> cfg;
  const S h = S(0.004);
  // Positions that move while the speeds say 0: beyond mismatch_fraction x no-load speed, but
  // a position step below the spike threshold (spike_speed at the output), so not a spike.
  const S w1_mis = cfg.mismatch_fraction * p.em1.no_load_speed();
  const S w2_mis = cfg.mismatch_fraction * p.em2.no_load_speed();
  const S step1 = 2 * w1_mis * h, step2 = 2 * w2_mis * h;
  REQUIRE(step1 < cfg.spike_speed * p.R1 / p.r * h);
  REQUIRE(step2 < cfg.spike_speed * p.R2 / p.r * h);
  for (const int which : {1, 2, 3}) {  // EM1 only, EM2 only, both
    SafetyMonitor<S> mon(cfg, p);
    REQUIRE_FALSE(period(mon, healthy<S>(0), h).active());
    int n = 0;
    for (int k = 1; k < 40 && !mon.latched(); ++k) {
      Measurements<S> m = healthy<S>(k);
      m.theta1 = (which & 1) ? S(k) * step1 : S(0);
      m.theta2 = (which & 2) ? S(k) * step2 : S(0);
      period(mon, m, h);
      ++n;
    }
    INFO("encoders " << which);
    CHECK(mon.fault().cause == FaultCause::kEncoderMismatch);
    CHECK(mon.fault().field == (which == 2 ? dualmotor::MeasurementField::kTheta2
                                           : dualmotor::MeasurementField::kTheta1));
    CHECK(n == cfg.mismatch_periods);
  }
}

TEST_CASE("safety: a clock slower than the period is a clock fault too", "[coverage][safety]") {
  const auto p = dualmotor::prototype_params<double>();
  const SafetyConfig<double> cfg;
  SafetyMonitor<double> mon(cfg, p);
  // dt says 16 ms, the clock advances 4 ms: skew -12 ms beyond max_time_skew (10 ms).
  REQUIRE(0.016 <= cfg.dt_max);
  REQUIRE(0.012 > cfg.max_time_skew);
  CHECK_FALSE(period(mon, healthy(0), 0.016).active());
  const SafetyFault& f = period(mon, healthy(1), 0.016);
  CHECK(f.cause == FaultCause::kClock);
  CHECK(f.field == dualmotor::MeasurementField::kTime);
  CHECK(f.value == Approx(-0.012));
}

TEST_CASE("safety: a reset is refused while supervise() still sees the cause",
          "[coverage][safety]") {
  const auto p = dualmotor::prototype_params<double>();
  const SafetyConfig<double> cfg;
  SafetyMonitor<double> mon(cfg, p);
  Supervision<double> s;
  s.em1_supervised = true;
  s.w1 = 2 * cfg.em1_tracking_fraction * p.em1.no_load_speed();
  int k = 0;
  for (; k < 200 && !mon.latched(); ++k) {
    period(mon, healthy(k), 0.004);
    mon.supervise(s, 0.004);
  }
  REQUIRE(mon.fault().cause == FaultCause::kEm1Tracking);
  // step()'s checks pass, supervise()'s cause persists: refused.
  period(mon, healthy(k++), 0.004);
  mon.supervise(s, 0.004);
  CHECK_FALSE(mon.current().cause == FaultCause::kNone);
  CHECK_FALSE(mon.request_reset());
  CHECK(mon.latched());
  // EM1 follows again: accepted.
  s.w1 = 0;
  period(mon, healthy(k++), 0.004);
  mon.supervise(s, 0.004);
  CHECK(mon.request_reset());
  CHECK_FALSE(mon.latched());
  // step()'s own cause persisting (a non-finite EM2 speed, period after period): refused too.
  Measurements<double> bad = healthy(k++);
  bad.w2 = kNaN;
  REQUIRE(period(mon, bad, 0.004).cause == FaultCause::kNonFinite);
  bad = healthy(k++);
  bad.w2 = kNaN;
  period(mon, bad, 0.004);
  mon.supervise(s, 0.004);
  CHECK_FALSE(mon.request_reset());
  CHECK(mon.fault().cause == FaultCause::kNonFinite);
  period(mon, healthy(k++), 0.004);
  mon.supervise(s, 0.004);
  CHECK(mon.request_reset());
}

// --------------------------------------------------------------------------------------------
// FallArrest: a calibration weaker than the law; the planner's hand-over without a plan

TEST_CASE("fall arrest: a brake calibration that cannot give the law's torque is saturated",
          "[coverage][fall][arrest]") {
  Arrest<double> a;
  a.cal.k *= 0.5;  // the calibration's full torque: half the brake's 6 N m
  const double cal_max = a.cal.max_torque();
  FallArrest<double> fa = a.make();
  // 150 kg at a_d = 1: (r/R2) m (g + a_d) = 3.6 N m, within the brake's 6 N m (the law is not
  // saturated), beyond the calibration's 3 N m (the angle is).
  const double law = 0.04 / 18 * 150 * (a.p.g + 1.0);
  REQUIRE(law < a.p.brake.max_torque);
  REQUIRE(law > cal_max);
  fa.start(-1, 150);
  const FallArrestOutput<double> o = fa.step(falling(-1.0), 0.001);
  CHECK(o.brake_saturated);
  CHECK(o.brake_torque == Approx(law));
  CHECK(o.brake_angle == Approx(a.cal.angle_max));
  // 60 kg (1.44 N m) fits both: not saturated.
  FallArrest<double> light = a.make();
  light.start(-1, 60);
  CHECK_FALSE(light.step(falling(-1.0), 0.001).brake_saturated);
}

TEST_CASE("fall arrest (planner): without a valid plan the hand-over ramps EM1 at its limit",
          "[coverage][fall][arrest][planner]") {
  Arrest<double> a;
  a.cfg.method = ArrestLaw::kPlanner;
  a.cfg.max_braking_time = 0.01;
  FallArrest<double> fa = a.make();
  fa.start(-1, kNaN);  // no plan: no deceleration to ramp at
  const double h = 0.001;
  while (fa.phase() == FallPhase::kBraking) fa.step(falling(-1.0), h);
  const double w0 = -700.0;
  const FallArrestOutput<double> o = fa.step(falling(-1.0), h);
  CHECK(o.em1_velocity == Approx(std::min(w0 + fa.em1_max_accel() * h, 0.0)));
}

namespace {

// Independent oracle of SafetyMonitor::step()'s documented checks in their order (class
// comment), for a second period at `m` after a healthy first one at time `t0` (encoder stamp
// t0), with no screening fault and no fall allowance: the first failing check's cause.
template <typename S>
FaultCause expected_cause(const SafetyConfig<S>& c, const SafetyMonitor<S>& mon, S full_scale,
                          bool tolerated, dualmotor::Tick t0, const Measurements<S>& m, S dt) {
  using dualmotor::kNoStamp;
  using dualmotor::Tick;
  using dualmotor::to_ticks;
  const auto fin = [](S x) { return std::isfinite(static_cast<double>(x)); };
  if (!fin(m.theta1) || !fin(m.theta2) || !fin(m.w1) || !fin(m.w2) || !fin(m.force) || !fin(dt)) {
    return FaultCause::kNonFinite;
  }
  if (m.faults != 0u) return FaultCause::kDeviceFault;
  if (dt < c.dt_min || dt > c.dt_max) return FaultCause::kDtOutOfRange;
  const Tick step = m.time - t0;  // small values: no wrap in this test
  if (step < 0 || step > to_ticks(c.max_time_jump)) return FaultCause::kClock;
  const Tick skew = step - to_ticks(dt);
  const Tick max_skew = to_ticks(c.max_time_skew);
  if (skew > max_skew || skew < -max_skew) return FaultCause::kClock;
  const Tick tol = to_ticks(c.clock_tolerance);
  if (m.encoder_stamp == kNoStamp || m.encoder_stamp - m.time > tol) return FaultCause::kClock;
  if (m.force_stamp != kNoStamp && m.force_stamp - m.time > tol) return FaultCause::kClock;
  if (std::abs(m.w1) > mon.w1_limit()) return FaultCause::kEm1Overspeed;
  if (m.w2 > mon.w2_limit() || -m.w2 > mon.w2_limit()) return FaultCause::kEm2Overspeed;
  if (m.force < -c.force_margin) return FaultCause::kForceLow;
  if (m.force >= full_scale) {
    if (!(m.force <= full_scale * S(1.01) && tolerated)) return FaultCause::kForceHigh;
  } else if (m.force > mon.force_limit()) {
    return FaultCause::kForceHigh;
  }
  if (m.time - m.encoder_stamp > to_ticks(c.encoder_max_age)) return FaultCause::kEncoderStale;
  if (!(m.encoder_stamp > t0) && 1 >= c.encoder_stale_periods) return FaultCause::kEncoderStale;
  if (m.force_stamp == kNoStamp) return FaultCause::kLoadCellStale;
  if (m.time - m.force_stamp > to_ticks(c.load_cell_max_age)) return FaultCause::kLoadCellStale;
  return FaultCause::kNone;
}

}  // namespace

TEMPLATE_TEST_CASE(
    "safety step: every check's boundary, alone and combined, gives the documented first cause",
    "[coverage][safety]", float, double) {
  // step() decides "all pass" with one combined test and searches the ordered checks only
  // otherwise: each window's edges (one tick or one ulp inside and outside) and random
  // combinations of them must give what the documented order gives.
  using S = TestType;
  using dualmotor::kNoStamp;
  using dualmotor::Tick;
  using dualmotor::to_ticks;
  const auto p = dualmotor::prototype_params<S>();
  const SafetyConfig<S> c;
  const S inf = std::numeric_limits<S>::infinity();
  const auto up = [inf](S x) { return std::nextafter(x, inf); };
  const auto down = [inf](S x) { return std::nextafter(x, -inf); };
  const SafetyMonitor<S> probe(c, p);
  const S w1 = probe.w1_limit(), w2 = probe.w2_limit(), fmax = probe.force_limit();
  const Tick tol = to_ticks(c.clock_tolerance), enc_age = to_ticks(c.encoder_max_age);
  const Tick lc_age = to_ticks(c.load_cell_max_age), skew = to_ticks(c.max_time_skew);
  const Tick jump = to_ticks(c.max_time_jump);
  // A full scale that is not finite and positive counts as unknown: +inf.
  const S scales[] = {inf, S(2000), fmax, up(fmax), down(fmax), S(0), S(-5)};
  const S dts[] = {S(0.004), c.dt_min, down(c.dt_min), c.dt_max, up(c.dt_max), S(0.016)};
  Rng rng(20261223u);
  const int n = dualmotor::test::random_cases(20000);
  int faults = 0;
  for (int k = 0; k < n; ++k) {
    const S dt = dts[rng.integer(0, 5)];
    const Tick dt_ticks = to_ticks(dt);
    const Tick steps[] = {
        dt_ticks, dt_ticks - skew, dt_ticks - skew - 1, dt_ticks + skew, dt_ticks + skew + 1, 0, -1,
        jump,     jump + 1};
    const Tick encs[] = {0, -tol, -tol - 1, enc_age, enc_age + 1, dt_ticks};
    const Tick lcs[] = {0, -tol, -tol - 1, lc_age, lc_age + 1, 5000};
    const S w1s[] = {S(0), w1, -w1, up(w1), down(-w1)};
    const S w2s[] = {S(0), w2, -w2, up(w2), down(-w2)};
    const S set_scale = scales[rng.integer(0, 6)];
    const S full_scale = set_scale > S(0) ? set_scale : inf;
    const S forces[] = {S(300),
                        -c.force_margin,
                        down(-c.force_margin),
                        fmax,
                        up(fmax),
                        down(fmax),
                        full_scale,
                        down(full_scale),
                        full_scale * S(1.01),
                        up(full_scale * S(1.01))};
    const bool tolerated = rng.integer(0, 1) == 1;
    // Mostly healthy values, so that a single boundary is often the only failing check.
    const auto pick = [&rng](int size) {
      return rng.integer(0, 2) == 0 ? rng.integer(0, size - 1) : 0;
    };
    const Tick t0 = Tick(30) * 86400 * 1000000 + 4000 * rng.integer(0, 1000);
    SafetyMonitor<S> mon(c, p);
    mon.set_force_full_scale(set_scale);
    mon.tolerate_force_saturation(tolerated);
    Measurements<S> m0;
    m0.time = t0;
    m0.encoder_stamp = t0;
    m0.force = S(300);
    m0.force_stamp = t0;
    REQUIRE_FALSE(mon.step(m0, S(0.004)).active());
    Measurements<S> m;
    m.time = t0 + steps[pick(9)];
    m.encoder_stamp = m.time - encs[pick(6)];
    m.force_stamp = rng.integer(0, 40) == 0 ? kNoStamp : m.time - lcs[pick(6)];
    if (rng.integer(0, 40) == 0) m.encoder_stamp = kNoStamp;
    m.w1 = w1s[pick(5)];
    m.w2 = w2s[pick(5)];
    m.force = forces[pick(10)];
    if (rng.integer(0, 60) == 0) m.theta2 = std::numeric_limits<S>::quiet_NaN();
    if (rng.integer(0, 60) == 0) m.faults = dualmotor::kFaultEm2Driver;
    const FaultCause want = expected_cause(c, probe, full_scale, tolerated, t0, m, dt);
    mon.step(m, dt);
    // (kNoStamp is the most negative tick: an age computed from it would overflow.)
    const std::string enc_text = m.encoder_stamp == kNoStamp
                                     ? std::string("none")
                                     : std::to_string(m.time - m.encoder_stamp);
    INFO("case " << k << ": step " << m.time - t0 << ", enc " << enc_text << ", force " << m.force
                 << ", scale " << full_scale << ", w1 " << m.w1 << ", w2 " << m.w2 << ", dt "
                 << dt);
    REQUIRE(mon.current().cause == want);
    faults += want != FaultCause::kNone ? 1 : 0;
  }
  // Both verdicts were exercised often.
  CHECK(faults > n / 10);
  CHECK(faults < n - n / 10);
}

TEMPLATE_TEST_CASE(
    "safety step: a clock window left empty by max_time_jump faults every step as the order says",
    "[coverage][safety]", float, double) {
  // max_time_jump below the period less max_time_skew (which validate() refuses: it must be at
  // least dt_max) leaves no step that passes both clock checks: every step is a clock fault,
  // as the ordered checks give it, although dt itself is within [dt_min, dt_max].
  using S = TestType;
  using dualmotor::Tick;
  const auto p = dualmotor::prototype_params<S>();
  SafetyConfig<S> c;
  c.max_time_jump = S(0.005);
  const S dt = S(0.016);
  REQUIRE(dt <= c.dt_max);
  REQUIRE(dt - c.max_time_skew > c.max_time_jump);
  CHECK_FALSE(c.validate().ok());
  const SafetyMonitor<S> probe(c, p);
  const Tick t0 = Tick(1000000);
  for (Tick step = 0; step <= 30000; step += 500) {
    SafetyMonitor<S> mon(c, p);
    Measurements<S> m0;
    m0.time = t0;
    m0.encoder_stamp = t0;
    m0.force = S(300);
    m0.force_stamp = t0;
    REQUIRE_FALSE(mon.step(m0, S(0.004)).active());  // 4 ms: a window that is not empty
    Measurements<S> m = m0;
    m.time = t0 + step;
    m.encoder_stamp = m.time;
    m.force_stamp = m.time;
    INFO("step " << step);
    const FaultCause want =
        expected_cause(c, probe, std::numeric_limits<S>::infinity(), false, t0, m, dt);
    CHECK(want == FaultCause::kClock);
    CHECK(mon.step(m, dt).cause == want);
  }
}
