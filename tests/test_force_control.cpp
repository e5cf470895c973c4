// SPDX-License-Identifier: MIT
// The assistance force controllers (paper Fig. "controller" a-e) against plants written here:
// a static line `F = (R2/r) tau2 - D` with a slow, delayed load cell (PID and DOB: closed-form
// observer response at the sample instants), a 1-DOF HS rig built on Dynamics' HS model with a
// strap spring (friction compensation, composition b+c+e), and the 2-DOF model's first row for
// EM1's nullspace ramp reaction. Presets, validation, stale samples, random robustness.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <type_traits>

#include <dualmotor/control/force_control.hpp>
#include <dualmotor/core/dynamics.hpp>

#include "support/alloc_counter.hpp"
#include "support/random.hpp"

using dualmotor::ActuatorParams;
using dualmotor::Dynamics;
using dualmotor::ForceAlgorithm;
using dualmotor::ForceControlConfig;
using dualmotor::ForceControlInput;
using dualmotor::ForceController;
using dualmotor::ForceControlOutput;
using dualmotor::Kinematics;
using dualmotor::TanhFriction;
using dualmotor::test::AllocationGuard;
using dualmotor::test::counted;
using dualmotor::test::Rng;

namespace {

constexpr double kPi = 3.14159265358979323846;

const ForceAlgorithm kAllAlgorithms[] = {
    ForceAlgorithm::kOpenLoop, ForceAlgorithm::kFrictionComp, ForceAlgorithm::kFrictionCompOffset,
    ForceAlgorithm::kPid,      ForceAlgorithm::kDob,          ForceAlgorithm::kFrictionOffsetDob};

// A load cell sampling every `period` control steps, delivering each sample `latency` steps
// later (0 < latency < period) with its age.
struct LoadCell {
  int period = 25;
  int latency = 2;
  bool has_pending = false;
  double pending_value = 0;
  int pending_step = 0;
  // Called after the plant update of control step k (1-based) with the plant force.
  void sample(int k, double force) {
    if (k % period == 0) {
      has_pending = true;
      pending_value = force;
      pending_step = k;
    }
  }
  // Fills the controller input for control step k.
  template <typename S>
  void deliver(int k, double dt, ForceControlInput<S>& in) {
    in.force_new = false;
    if (has_pending && k == pending_step + latency) {
      in.force_new = true;
      in.force_measured = S(pending_value);
      in.force_age = S(latency * dt);
      has_pending = false;
    }
  }
};

}  // namespace

TEMPLATE_TEST_CASE("a) open loop: tau2 = F_d r / R2 exactly, limited", "[force][open-loop]", float,
                   double) {
  using S = TestType;
  const auto p = dualmotor::prototype_params<S>();
  const auto cfg = ForceControlConfig<S>::preset(ForceAlgorithm::kOpenLoop, p);
  REQUIRE(cfg.validate().ok());
  ForceController<S> fc(cfg, Kinematics<S>(p));
  Rng rng(301);
  std::size_t allocs = 0;
  const int n = dualmotor::test::random_cases(2000);
  for (int k = 0; k < n; ++k) {
    ForceControlInput<S> in;
    in.force_desired = S(rng.uniform(-1500, 1500));
    in.w2 = S(rng.uniform(-300, 300));
    in.force_measured = S(rng.uniform(0, 1000));
    in.force_new = rng.uniform(0, 1) < 0.1;
    const auto out = counted(allocs, [&] { return fc.step(in, S(0.004)); });
    const S expected = in.force_desired * p.r / p.R2;
    INFO("F_d " << in.force_desired << " tau2 " << out.em2_torque << " expected " << expected);
    if (std::abs(double(expected)) <= double(p.em2.peak_torque)) {
      CHECK(out.em2_torque == expected);
      CHECK_FALSE(out.saturated);
    } else {
      CHECK(std::abs(out.em2_torque) == p.em2.peak_torque);
      CHECK(out.saturated);
    }
    CHECK(out.em1_velocity == S(0));
    CHECK(out.friction_torque == S(0));
    CHECK(out.feedback_force == S(0));
  }
  CHECK(allocs == 0);
}

namespace {

// 1-DOF HS rig: the drum/strap/EM2 (Dynamics' HS model, m + I2 R2^2/r^2) pulled by a strap
// spring to a patient moving at v_p. EM1 follows its set-point ideally; the EM2 line carries
// a "true" friction torque tau_true(w2, F). Viscous terms of the params are zeroed so that the
// only friction is the one given here.
struct HsRig {
  ActuatorParams<double> p;
  Dynamics<double> dyn;
  std::function<double(double, double)> tau_true;
  double k = 2e4;  // strap stiffness [N/m]
  double c;        // strap damping [N s/m]
  double x0 = 0, v0 = 0, xp = 0, vp = 0, w1 = 0, F = 0;
  double pre = 0;  // strap pre-tension at x0 = xp [N]

  static ActuatorParams<double> params() {
    auto q = dualmotor::prototype_params<double>();
    q.em2.damping = 0;
    q.em1.damping = 0;
    q.b0 = 0;
    return q;
  }
  HsRig() : p(params()), dyn(p) { c = 2 * 0.5 * std::sqrt(k * dyn.hs_mass()); }
  double w2() const { return p.R2 * (v0 / p.r - w1 / p.R1); }
  // Advances one control period dt with EM2 torque tau2 and EM1 set-point w1_cmd.
  void advance(double tau2, double w1_cmd, double dt) {
    const int sub = 40;
    const double h = dt / sub;
    const double w1_start = w1;
    for (int i = 0; i < sub; ++i) {
      w1 = w1_start + (w1_cmd - w1_start) * (i + 1.0) / sub;
      F = pre + k * (x0 - xp) + c * (v0 - vp);
      const double wt = w2();
      const double a = dyn.hs_acceleration(v0, wt, tau2 - tau_true(wt, F), 0.0, F);
      v0 += a * h;  // semi-implicit Euler; x0 and xp advance together
      x0 += v0 * h;
      xp += vp * h;
    }
    F = pre + k * (x0 - xp) + c * (v0 - vp);
  }
};

// Runs `algorithm` on the rig for `duration` s at rate fs; returns the mean |F - F_d| over the
// last `window` s.
double run_rig(HsRig& rig, const ForceControlConfig<double>& cfg, double F_d, double fs,
               double duration, double window, std::size_t& allocs, int lc_period = 25) {
  ForceController<double> fc(cfg, Kinematics<double>(rig.p));
  REQUIRE(fc.valid());
  LoadCell lc;
  lc.period = lc_period;
  const double dt = 1.0 / fs;
  // Start in equilibrium for the friction-free line: strap at F_d, moving with the patient.
  rig.pre = F_d;
  rig.v0 = rig.vp;
  rig.F = F_d;
  const int n = static_cast<int>(duration * fs);
  const int nw = static_cast<int>(window * fs);
  double sum = 0;
  for (int k = 1; k <= n; ++k) {
    ForceControlInput<double> in;
    in.force_desired = F_d;
    in.v0 = rig.v0;
    in.w1 = rig.w1;
    in.w2 = rig.w2();
    lc.deliver(k, dt, in);
    const auto out = counted(allocs, [&] { return fc.step(in, dt); });
    rig.advance(out.em2_torque, out.em1_velocity, dt);
    lc.sample(k, rig.F);
    if (k > n - nw) sum += std::abs(rig.F - F_d);
  }
  return sum / nw;
}

}  // namespace

TEST_CASE("b) friction compensation cancels the friction when the plant has the model's",
          "[force][friction]") {
  std::size_t allocs = 0;
  const auto p = HsRig::params();
  auto cfg_b = ForceControlConfig<double>::preset(ForceAlgorithm::kFrictionComp, p);
  auto cfg_a = ForceControlConfig<double>::preset(ForceAlgorithm::kOpenLoop, p);
  const TanhFriction<double> model = cfg_b.friction;
  for (double fs : {250.0, 1000.0}) {
    for (double vp : {-0.3, -0.1, -0.02, 0.02, 0.1, 0.3}) {
      const double F_d = 200;
      HsRig rig_b;
      rig_b.vp = vp;
      rig_b.tau_true = [&](double w, double load) { return model.torque(w, load); };
      const double err_b = run_rig(rig_b, cfg_b, F_d, fs, 3.0, 0.5, allocs);
      HsRig rig_a;
      rig_a.vp = vp;
      rig_a.tau_true = rig_b.tau_true;
      const double err_a = run_rig(rig_a, cfg_a, F_d, fs, 3.0, 0.5, allocs);
      // Oracle for the open loop: at the steady EM2 speed the strap force is the fixed point
      // of F = F_d - (R2/r) tau_f(w2, F) (the true friction depends on the actual load).
      const double w2 = p.R2 * vp / p.r;
      double F_ss = F_d;
      for (int i = 0; i < 200; ++i) F_ss = F_d - p.R2 / p.r * model.torque(w2, F_ss);
      const double expected_a = std::abs(F_ss - F_d);
      INFO("fs " << fs << " v_p " << vp << ": |F - F_d| open loop " << err_a << " N (expected "
                 << expected_a << "), compensated " << err_b << " N");
      CHECK(err_b < 1e-3);
      CHECK(err_a == Approx(expected_a).epsilon(1e-3));
    }
  }
  CHECK(allocs == 0);
}

TEST_CASE("c) the nullspace offset: ramp respected, output unmoved, reaction bounded",
          "[force][nullspace]") {
  // EM1 follows the ramped set-point; the output's equation is the first row of the 2-DOF
  // model, H00 v0' + H01 w1' = -(D q)_0 + (R2/r) tau2 - F, with the matrices from Dynamics.
  // Quasi-static reaction of EM1's acceleration at the strap: |H01| |w1'| = I2 R2^2 |w1'|/(r R1).
  // A step of that force on the damped strap oscillator overshoots by less than 2x: bound 2x.
  auto p = HsRig::params();
  const Dynamics<double> dyn(p);
  const auto cfg = ForceControlConfig<double>::preset(ForceAlgorithm::kFrictionCompOffset, p);
  auto cfg_nf = cfg;
  cfg_nf.friction_compensation = false;  // isolate the reaction (the line has no friction here)
  REQUIRE(cfg_nf.validate().ok());
  const double ramp = cfg.em1_offset_ramp;
  const double reaction = p.em2.inertia * p.R2 * p.R2 * ramp / (p.r * p.R1);
  CHECK(std::abs(dyn.H()(0, 1)) * ramp == Approx(reaction).epsilon(1e-12));
  CHECK(reaction < 0.25);  // stated in the docs: 0.20 N for the prototype
  std::size_t allocs = 0;
  for (double fs : {250.0, 1000.0}) {
    const double dt = 1.0 / fs;
    ForceController<double> fc(cfg_nf, Kinematics<double>(p));
    const double F_d = 200, k = 2e4;
    const double m = dyn.H()(0, 0);
    const double c = 2 * 0.5 * std::sqrt(k * m);
    double x0 = 0, v0 = 0, w1 = 0, F = F_d, max_dev = 0, max_dx = 0, prev_cmd = 0;
    bool ramp_ok = true;
    const int n = static_cast<int>(3.0 * fs);
    for (int step = 1; step <= n; ++step) {
      if (step == static_cast<int>(2.0 * fs)) fc.set_offset_active(false);  // ramp back
      ForceControlInput<double> in;
      in.force_desired = F_d;
      in.v0 = v0;
      in.w1 = w1;
      in.w2 = p.R2 * (v0 / p.r - w1 / p.R1);
      const auto out = counted(allocs, [&] { return fc.step(in, dt); });
      ramp_ok = ramp_ok && std::abs(out.em1_velocity - prev_cmd) <= ramp * dt * (1 + 1e-12);
      const double w1_dot = (out.em1_velocity - prev_cmd) / dt;
      prev_cmd = out.em1_velocity;
      const int sub = 50;
      const double h = dt / sub;
      for (int i = 0; i < sub; ++i) {
        w1 += w1_dot * h;
        F = F_d + k * x0 + c * v0;
        const Dynamics<double>::Vec2 q(v0, w1);
        const double dq0 = (dyn.D() * q)(0);
        const double v0_dot =
            (p.R2 / p.r * out.em2_torque - F - dq0 - dyn.H()(0, 1) * w1_dot) / dyn.H()(0, 0);
        v0 += v0_dot * h;
        x0 += v0 * h;
        max_dev = std::max(max_dev, std::abs(F - F_d));
        max_dx = std::max(max_dx, std::abs(x0));
      }
      if (step == static_cast<int>(1.5 * fs)) {
        // Offset reached: EM1 at the offset, EM2 turning R2/R1 * 600 = 18 rad/s faster, while
        // the output speed (kinematics) is still ~0.
        CHECK(out.em1_velocity == Approx(cfg.em1_offset_speed).epsilon(1e-12));
        const Dynamics<double>::Vec2 q(v0, w1);
        CHECK(dyn.w2(q) == Approx(-p.R2 / p.R1 * cfg.em1_offset_speed).epsilon(1e-6));
        CHECK(std::abs(dyn.kinematics().output_speed(w1, dyn.w2(q))) < 1e-6);
      }
    }
    INFO("fs " << fs << ": max |F - F_d| " << max_dev << " N, bound " << 2 * reaction
               << " N; max |x0| " << max_dx << " m");
    CHECK(ramp_ok);
    CHECK(prev_cmd == 0.0);  // ramped back to zero
    CHECK(max_dev <= 2 * reaction);
    CHECK(max_dev >= 0.5 * reaction);  // the reaction is really there (the check can bite)
    CHECK(max_dx <= 2 * reaction / k);
  }
  CHECK(allocs == 0);
}

namespace {

// Static line F = (R2/r) tau2 - D with a load cell; returns the controller after n steps and
// fills the observed estimate at each accepted sample.
template <typename S>
struct StaticLineResult {
  double final_error = 0;
  double max_dob_dev = 0;  // max |d_hat(t_k) - D (1 - e^{-t_k/tau})| at accepted samples
  int samples = 0;
};

template <typename S>
StaticLineResult<S> run_static_line(ForceAlgorithm a, double fs, int lc_period, int latency,
                                    double D, double duration, std::size_t& allocs) {
  const auto p = dualmotor::prototype_params<S>();
  const auto cfg = ForceControlConfig<S>::preset(a, p);
  ForceController<S> fc(cfg, Kinematics<S>(p));
  LoadCell lc;
  lc.period = lc_period;
  lc.latency = latency;
  const double dt = 1.0 / fs;
  const double tau_q = 1.0 / (2 * kPi * double(cfg.dob_cutoff));
  const double F_d = 200;
  StaticLineResult<S> res;
  double F = 0;
  const int n = static_cast<int>(duration * fs);
  for (int k = 1; k <= n; ++k) {
    ForceControlInput<S> in;
    in.force_desired = S(F_d);
    lc.deliver(k, dt, in);
    const int stamp_step = lc.pending_step;
    const auto out = counted(allocs, [&] { return fc.step(in, S(dt)); });
    if (out.feedback_updated && a == ForceAlgorithm::kDob) {
      const double t_k = stamp_step * dt;
      res.max_dob_dev = std::max(
          res.max_dob_dev, std::abs(double(out.feedback_force) - D * (1 - std::exp(-t_k / tau_q))));
      ++res.samples;
    }
    F = double(p.R2 / p.r) * double(out.em2_torque) - D;
    lc.sample(k, F);
  }
  res.final_error = std::abs(F - F_d);
  return res;
}

}  // namespace

TEMPLATE_TEST_CASE("d) PID and e) DOB remove a constant disturbance; DOB with Q's time constant",
                   "[force][feedback]", float, double) {
  using S = TestType;
  const bool is_float = std::is_same_v<S, float>;
  std::size_t allocs = 0;
  const double D = 50.0;  // constant force deficit at the strap [N] (friction, ...)
  for (double fs : {250.0, 1000.0}) {
    for (double lc_rate : {10.0, 80.0}) {
      const int period = static_cast<int>(std::lround(fs / lc_rate));
      const auto pid = run_static_line<S>(ForceAlgorithm::kPid, fs, period, 2, D, 20.0, allocs);
      const auto dob = run_static_line<S>(ForceAlgorithm::kDob, fs, period, 2, D, 20.0, allocs);
      const auto open =
          run_static_line<S>(ForceAlgorithm::kOpenLoop, fs, period, 2, D, 2.0, allocs);
      INFO("fs " << fs << " load cell " << lc_rate << " Hz: final |F - F_d| open "
                 << open.final_error << ", PID " << pid.final_error << ", DOB " << dob.final_error
                 << "; DOB vs D(1 - exp(-t/tau)) max dev " << dob.max_dob_dev << " over "
                 << dob.samples << " samples");
      CHECK(open.final_error == Approx(D).epsilon(1e-5));
      CHECK(pid.final_error < (is_float ? 1e-3 : 1e-8));
      CHECK(dob.final_error < (is_float ? 1e-3 : 1e-8));
      CHECK(dob.samples > 100);
      CHECK(dob.max_dob_dev < (is_float ? 2e-4 : 1e-10));
    }
  }
  CHECK(allocs == 0);
}

TEST_CASE("b+c+e composes: DOB removes the friction-model mismatch at the offset EM2 speed",
          "[force][compose]") {
  std::size_t allocs = 0;
  const auto p = HsRig::params();
  const auto cfg_bce = ForceControlConfig<double>::preset(ForceAlgorithm::kFrictionOffsetDob, p);
  const auto cfg_bc = ForceControlConfig<double>::preset(ForceAlgorithm::kFrictionCompOffset, p);
  REQUIRE(cfg_bce.friction_compensation);
  REQUIRE(cfg_bce.nullspace_offset);
  REQUIRE(cfg_bce.feedback == ForceControlConfig<double>::Feedback::kDob);
  const TanhFriction<double> model = cfg_bce.friction;
  for (double fs : {250.0, 1000.0}) {
    for (double vp : {0.0, 0.1}) {
      // The true line friction is 30 % stronger than the model plus 0.02 N m more Coulomb.
      auto truth = [&](double w, double load) {
        return 1.3 * model.torque(w, load) + 0.02 * std::tanh(w);
      };
      HsRig rig1;
      rig1.vp = vp;
      rig1.tau_true = truth;
      const double err_bce =
          run_rig(rig1, cfg_bce, 200, fs, 12.0, 1.0, allocs, static_cast<int>(fs / 80));
      HsRig rig2;
      rig2.vp = vp;
      rig2.tau_true = truth;
      const double err_bc =
          run_rig(rig2, cfg_bc, 200, fs, 12.0, 1.0, allocs, static_cast<int>(fs / 80));
      // Oracle for b + c alone: the fixed point of F = F_d + (R2/r)(model(w2, F_d) -
      // truth(w2, F)) at the steady EM2 speed (offset included).
      const double w2 = p.R2 * (vp / p.r - cfg_bc.em1_offset_speed / p.R1);
      double F_ss = 200;
      for (int i = 0; i < 200; ++i) {
        F_ss = 200 + p.R2 / p.r * (model.torque(w2, 200) - truth(w2, F_ss));
      }
      const double expected_bc = std::abs(F_ss - 200);
      INFO("fs " << fs << " v_p " << vp << ": b+c " << err_bc << " N (expected " << expected_bc
                 << "), b+c+e " << err_bce << " N");
      CHECK(err_bc == Approx(expected_bc).epsilon(1e-3));
      CHECK(err_bce < 0.01 * expected_bc);
    }
  }
  CHECK(allocs == 0);
}

TEMPLATE_TEST_CASE("every preset validates; invalid configs name the field", "[force][validation]",
                   float, double) {
  using S = TestType;
  const auto p = dualmotor::prototype_params<S>();
  for (auto a : kAllAlgorithms) {
    const auto cfg = ForceControlConfig<S>::preset(a, p);
    char buf[1024];
    cfg.validate().format(buf, sizeof buf);
    INFO("algorithm " << static_cast<int>(a) << ": " << buf);
    CHECK(cfg.validate().ok());
    CHECK(ForceController<S>(cfg, Kinematics<S>(p)).valid());
  }
  // Default controller: open loop, prototype.
  ForceController<S> def;
  CHECK(def.valid());
  CHECK(def.config().feedback == ForceControlConfig<S>::Feedback::kNone);
  CHECK_FALSE(def.config().friction_compensation);

  auto cfg = ForceControlConfig<S>::preset(ForceAlgorithm::kFrictionOffsetDob, p);
  cfg.em1_offset_speed = S(-2000);  // beyond EM1's 795 rad/s
  auto v = cfg.validate();
  REQUIRE(v.size() == 1);
  CHECK(std::strcmp(v[0].field, "em1_offset_speed") == 0);
  CHECK(v[0].lo == Approx(-double(p.em1.no_load_speed())).epsilon(1e-6));
  // An invalid configuration makes every step safe and flagged.
  ForceController<S> bad(cfg, Kinematics<S>(p));
  CHECK_FALSE(bad.valid());
  ForceControlInput<S> in;
  in.force_desired = S(200);
  const auto out = bad.step(in, S(0.004));
  CHECK(out.invalid_input);
  CHECK(out.em2_torque == S(0));
  CHECK(out.em1_velocity == S(0));

  cfg = ForceControlConfig<S>::preset(ForceAlgorithm::kPid, p);
  cfg.pid.kp = S(-1);
  cfg.dob_cutoff = S(0);
  cfg.friction.w_s = S(0);
  v = cfg.validate();
  REQUIRE(v.size() == 3);
  CHECK(std::strcmp(v[0].section, "force_control.friction") == 0);
  CHECK(std::strcmp(v[0].field, "w_s") == 0);
  CHECK(std::strcmp(v[1].section, "force_control.pid") == 0);
  CHECK(std::strcmp(v[1].field, "kp") == 0);
  CHECK(std::strcmp(v[2].field, "dob_cutoff") == 0);
  cfg = ForceControlConfig<S>::preset(ForceAlgorithm::kDob, p);
  cfg.em2_torque_limit = std::numeric_limits<S>::quiet_NaN();
  cfg.max_force_age = S(0);
  v = cfg.validate();
  REQUIRE(v.size() == 2);
  CHECK(std::strcmp(v[0].field, "em2_torque_limit") == 0);
  CHECK(std::strcmp(v[1].field, "max_force_age") == 0);
}

TEST_CASE("feedback ignores stale samples and holds the last correction", "[force][stale]") {
  const auto p = dualmotor::prototype_params<double>();
  for (auto a : {ForceAlgorithm::kPid, ForceAlgorithm::kDob}) {
    const auto cfg = ForceControlConfig<double>::preset(a, p);
    ForceController<double> fc(cfg, Kinematics<double>(p));
    ForceControlInput<double> in;
    in.force_desired = 200;
    // Fresh samples at 10 Hz showing a 50 N deficit.
    ForceControlOutput<double> out;
    for (int k = 1; k <= 250; ++k) {
      in.force_new = k % 25 == 0;
      in.force_age = 0.008;
      in.force_measured = 150;
      out = fc.step(in, 0.004);
    }
    const double held = fc.correction();
    CHECK(held > 1.0);
    // A sample older than max_force_age is ignored, flagged, the correction held.
    in.force_new = true;
    in.force_age = cfg.max_force_age * 1.01;
    in.force_measured = 0;  // would change the correction a lot if used
    out = fc.step(in, 0.004);
    CHECK(out.force_stale);
    CHECK_FALSE(out.feedback_updated);
    CHECK(out.feedback_force == held);
    // No new sample for a long time: still held (the lift controller watches the age).
    in.force_new = false;
    for (int k = 0; k < 1000; ++k) out = fc.step(in, 0.004);
    CHECK(out.feedback_force == held);
    CHECK(out.em2_torque == Approx((200 + held) * p.r / p.R2).epsilon(1e-14));
    // A sample with a negative age (clock error) is refused too.
    in.force_new = true;
    in.force_age = -0.001;
    CHECK(fc.step(in, 0.004).force_stale);
  }
}

TEMPLATE_TEST_CASE("random inputs incl. NaN/inf/huge: outputs finite and within limits",
                   "[force][robustness]", float, double) {
  using S = TestType;
  const auto p = dualmotor::prototype_params<S>();
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  const S huge = std::numeric_limits<S>::max();
  Rng rng(302);
  const int n = dualmotor::test::random_cases(4000);
  std::size_t allocs = 0;
  for (auto a : kAllAlgorithms) {
    const auto cfg = ForceControlConfig<S>::preset(a, p);
    ForceController<S> fc(cfg, Kinematics<S>(p));
    auto pick = [&](double lo, double hi) -> S {
      switch (rng.integer(0, 9)) {
        case 0:
          return nan;
        case 1:
          return rng.uniform(0, 1) < 0.5 ? inf : -inf;
        case 2:
          return S(rng.uniform(-1, 1)) * huge;
        default:
          return S(rng.uniform(lo, hi));
      }
    };
    for (int k = 0; k < n; ++k) {
      ForceControlInput<S> in;
      const bool clean = rng.uniform(0, 1) < 0.5;  // half the steps fully valid
      in.force_desired = clean ? S(rng.uniform(0, 600)) : pick(-2000, 2000);
      in.force_measured = clean ? S(rng.uniform(0, 600)) : pick(-2000, 2000);
      in.force_age = clean ? S(rng.uniform(0, 0.2)) : pick(-0.1, 1);
      in.force_new = rng.uniform(0, 1) < 0.2;
      in.v0 = clean ? S(rng.uniform(-1, 1)) : pick(-1, 1);
      in.w1 = clean ? S(rng.uniform(-800, 800)) : pick(-800, 800);
      in.w2 = clean ? S(rng.uniform(-300, 300)) : pick(-300, 300);
      const S dt = clean || rng.uniform(0, 1) < 0.7 ? S(0.004) : pick(-0.01, 0.01);
      const auto out = counted(allocs, [&] { return fc.step(in, dt); });
      const bool finite_in = std::isfinite(in.force_desired) && std::isfinite(in.force_measured) &&
                             std::isfinite(in.force_age) && std::isfinite(in.v0) &&
                             std::isfinite(in.w1) && std::isfinite(in.w2) && std::isfinite(dt) &&
                             dt > S(0);
      INFO("algorithm " << static_cast<int>(a) << " step " << k << " F_d " << in.force_desired
                        << " F_m " << in.force_measured << " age " << in.force_age << " w2 "
                        << in.w2 << " dt " << dt);
      REQUIRE(std::isfinite(out.em2_torque));
      REQUIRE(std::abs(out.em2_torque) <= cfg.em2_torque_limit);
      REQUIRE(std::isfinite(out.em1_velocity));
      REQUIRE(std::abs(out.em1_velocity) <= cfg.em1_speed_limit);
      REQUIRE(std::isfinite(out.friction_torque));
      REQUIRE(std::isfinite(out.feedback_force));
      REQUIRE(std::abs(out.feedback_force) <= cfg.max_feedback_force);
      REQUIRE(out.invalid_input == !finite_in);
      if (!finite_in) {
        REQUIRE(out.feedback_force == S(0));
        REQUIRE(out.friction_torque == S(0));
      }
    }
  }
  CHECK(allocs == 0);
}
