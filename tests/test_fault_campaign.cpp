// SPDX-License-Identifier: MIT
// The fault-injection campaign, controller/simulator part (issue 13, cases 1-7, 9, 10, 17, 18,
// 22, 24, 25). Every case runs the real LiftController through the one ControlLoop over the
// simulated lift behind the Actuator seam; faults are injected as the sensors would produce
// them (a SampleTap between the SimulatedActuator and the loop edits the samples the loop
// reads) or in the simulated devices (driver bridge, servo, power). Each case is a row of data
// (tests/support/fault_case.hpp): a failing case prints what was expected and what came, and
// with DUALMOTOR_FAULT_TABLE=<file> each case appends its measured row (scripts/fault_table.sh).
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <dualmotor/control/config_checksum.hpp>
#include <dualmotor/control/lift_controller.hpp>
#include <dualmotor/control/lift_task.hpp>
#include <dualmotor/loop.hpp>
#include <dualmotor/sim/runner.hpp>
#include <dualmotor/sim/scenario.hpp>
#include <dualmotor/sim/sim_params.hpp>
#include <dualmotor/sim/simulated_actuator.hpp>
#include <dualmotor_sim/experiments.hpp>
#include <dualmotor_sim/scenario_io.hpp>

#include "support/fault_case.hpp"

namespace {

using dualmotor::Command;
using dualmotor::FaultCause;
using dualmotor::LiftConfig;
using dualmotor::LiftController;
using dualmotor::Measurements;
using dualmotor::Mode;
using dualmotor::OperatorInput;
using dualmotor::Request;
using dualmotor::Tick;
using dualmotor::test::FaultCase;
using dualmotor::test::FaultOutcome;
using dualmotor::test::FaultTrace;
using dualmotor::test::kNoLimit;
using dualmotor::test::within;
namespace sim = dualmotor::sim;

// Edits the samples between the simulated sensors and the loop: what a faulty sensor, cable or
// amplifier would deliver. The function sees the simulation time of the read.
template <typename S>
class SampleTap final : public dualmotor::Actuator<S> {
 public:
  explicit SampleTap(sim::SimulatedActuator<S>& a) : a_(a) {
    this->force_state(dualmotor::LifecycleState::kActive);
  }
  std::function<void(double, Measurements<S>&)> edit;
  std::uint32_t faults() const noexcept override { return a_.faults(); }
  bool truth(dualmotor::ActuatorTruth& out) const noexcept override { return a_.truth(out); }

 protected:
  dualmotor::IoStatus do_read(Measurements<S>& out) noexcept override {
    const dualmotor::IoStatus s = a_.read(out);
    if (edit) edit(a_.time(), out);
    return s;
  }
  dualmotor::IoStatus do_write(const Command<S>& c) noexcept override { return a_.write(c); }

 private:
  sim::SimulatedActuator<S>& a_;
};

// One closed-loop run: a scenario's lift (simulator, controller from the identified
// prototype), the loop over the tap, the operator schedule of the scenario plus timed extra
// requests, a per-period hook for device-level injection, and the FaultTrace.
template <typename S>
class Rig final : private dualmotor::OperatorSource<S> {
 public:
  struct Timed {
    double t;
    Request r;
    S value;
  };

  // `checksum` >= 0: the controller is built with that released configuration checksum.
  Rig(const sim::Scenario& s, const LiftConfig<S>& lift, const sim::SimConfig& sc,
      long long checksum = -1)
      : sc_(s),
        act_(sc),
        tap_(act_),
        clock_(act_),
        ctrl_(checksum < 0 ? LiftController<S>(lift)
                           : LiftController<S>(lift, static_cast<std::uint32_t>(checksum))),
        task_(ctrl_, this),
        loop_(tap_, clock_, loop_cfg(s)) {
    for (std::size_t i = 0; i < s.event_count; ++i) {
      const sim::OperatorEvent& e = s.events[i];
      switch (e.action) {
        case sim::OperatorAction::kAssist:
          at(e.time, Request::kSetUnloadingForce, S(e.value));
          at(e.time, Request::kSwitchToAssistance);
          break;
        case sim::OperatorAction::kTransfer:
          at(e.time, Request::kSwitchToTransfer);
          break;
        case sim::OperatorAction::kMove:
          jogs_.push_back({e.time, Request::kNone, S(e.value) / lift.transfer_speed});
          break;
        case sim::OperatorAction::kStop:
          jogs_.push_back({e.time, Request::kNone, S(0)});
          at(e.time, Request::kStop);
          break;
        case sim::OperatorAction::kSetMass:
          at(e.time, Request::kSetPatientMass, S(e.value));
          break;
        case sim::OperatorAction::kReset:
          at(e.time, Request::kReset);
          break;
      }
    }
    // Power-up as ScenarioRunner: the controller starts once the load cell has a sample.
    Measurements<S> m;
    act_.measure(m);
    for (int k = 0; k < 1000 && m.force_stamp == dualmotor::kNoStamp; ++k) {
      act_.advance_to(act_.now() + loop_.config().period);
      act_.measure(m);
    }
    loop_.start();
  }

  // A request at time t (queued: at most one per period, in order).
  void at(double t, Request r, S value = S(0)) { reqs_.push_back({t, r, value}); }
  // A jog from time t on.
  void jog_at(double t, S jog) { jogs_.push_back({t, Request::kNone, jog}); }

  // Runs to time t_end [s]; `hook(t)` runs before each period (device-level injection).
  void run_until(double t_end, const std::function<void(double)>& hook = {}) {
    while (act_.time() < t_end - 1e-9) {
      const double t = act_.time();
      if (hook) hook(t);
      if (inject_on_arrest_ && !injected_ && ctrl_.status().mode == Mode::kFallArrest) {
        inject_at_ = t;
      }
      if (inject_at_ >= 0 && !injected_ && t >= inject_at_) {
        trace.inject(t);
        injected_ = true;
      }
      dualmotor::ActuatorTruth tr;
      act_.truth(tr);
      loop_.period(task_);
      const Command<S>& c = loop_.last().command;
      const bool finite = std::isfinite(double(c.em1_velocity)) &&
                          std::isfinite(double(c.em2_torque)) &&
                          std::isfinite(double(c.brake_angle));
      const bool safe = dualmotor::test::is_safe_command(c, ctrl_.config());
      // Height from the strap (what the lift let go), deceleration from the patient's body.
      trace.period(t, safe, finite, tr.x0, tr.patient_yd);
      ++modes_[static_cast<int>(ctrl_.status().mode)];
      if (observe) observe(t, c);
    }
  }

  // The injection instant [s] (the trace's reference).
  void inject_at(double t) { inject_at_ = t; }
  // The trace's reference is the first period in FallArrest (the detection).
  void inject_on_arrest() { inject_on_arrest_ = true; }
  bool visited(Mode m) const { return modes_[static_cast<int>(m)] > 0; }

  FaultOutcome outcome() const { return trace.outcome(ctrl_.status()); }

  sim::SimulatedActuator<S>& actuator() { return act_; }
  SampleTap<S>& tap() { return tap_; }
  LiftController<S>& controller() { return ctrl_; }
  const dualmotor::ControlLoop<S>& loop() const { return loop_; }

  FaultTrace trace{};
  std::function<void(double, const Command<S>&)> observe;

 private:
  static dualmotor::LoopConfig loop_cfg(const sim::Scenario& s) {
    dualmotor::LoopConfig c;
    c.period = static_cast<Tick>(std::llround(1e6 / s.sim.control_rate));
    return c;
  }

  OperatorInput<S> next(const Measurements<S>&) noexcept override {
    const double t = act_.time() + 0.5 / sc_.sim.control_rate;
    OperatorInput<S> op;
    while (next_jog_ < jogs_.size() && jogs_[next_jog_].t <= t) jog_ = jogs_[next_jog_++].value;
    if (next_req_ < reqs_.size() && reqs_[next_req_].t <= t) {
      op.request = reqs_[next_req_].r;
      op.value = reqs_[next_req_].value;
      ++next_req_;
    }
    op.jog = jog_;
    return op;
  }

  sim::Scenario sc_;
  sim::SimulatedActuator<S> act_;
  SampleTap<S> tap_;
  sim::SimulatedClock<S> clock_;
  LiftController<S> ctrl_;
  dualmotor::LiftTask<S> task_;
  dualmotor::ControlLoop<S> loop_;
  std::vector<Timed> reqs_, jogs_;
  std::size_t next_req_ = 0, next_jog_ = 0;
  S jog_ = S(0);
  double inject_at_ = -1;
  bool inject_on_arrest_ = false;
  bool injected_ = false;
  long modes_[dualmotor::kModeCount] = {};
};

struct Setup {
  sim::Scenario scenario;
  sim::SimConfig sim;
  LiftConfig<double> lift;
};

Setup setup(const char* name) {
  Setup s;
  const sim::ScenarioLoad l = sim::builtin_scenario(name);
  REQUIRE(l.ok);
  s.scenario = l.scenario;
  REQUIRE(sim::make_sim_config(s.scenario, sim::prototype_sim_config(), s.sim));
  s.lift = sim::lift_config_for(s.scenario, sim::prototype_identification());
  return s;
}

// Checks a case's outcome, prints it, emits its row and fails with the checker's message.
void conclude(const FaultCase& c, const FaultOutcome& o) {
  INFO(dualmotor::test::describe(c, o));
  const std::string err = dualmotor::test::check(c, o);
  CHECK(dualmotor::test::emit_row(c, o, err.empty()));
  if (!err.empty()) FAIL(err);
  SUCCEED(dualmotor::test::describe(c, o));
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

// Derived bounds used below (from the configuration, not from the runs).
namespace {
double period_of(const Setup& s) { return 1.0 / s.scenario.sim.control_rate; }
double cell_period(const Setup& s) { return 1.0 / s.sim.load_cell.sample_rate; }
// A stand-to-sit at peak speed `v` [m/s] (minimum jerk: peak = 1.875 height / duration).
Setup fast_sit_down(double v) {
  Setup s = setup("stand_to_sit");
  sim::Phase& p = s.scenario.phases[1];
  REQUIRE(p.kind == sim::PhaseKind::kStandToSit);
  p.duration = 1.875 * p.height / v;
  REQUIRE(sim::make_sim_config(s.scenario, sim::prototype_sim_config(), s.sim));
  return s;
}
}  // namespace

// ---------------------------------------------------------------------------------------------
TEST_CASE("01 load cell NaN: dropped, N in a row -> safe state; never in a command", "[fault]") {
  Setup s = setup("sit_to_stand");
  const int n = s.lift.safety.force_nonfinite_samples;
  FaultCase c{"01 load cell NaN", "load cell reads NaN from t = 3.0 s, mid sit-to-stand", {}};
  c.expect.cause = FaultCause::kNonFinite;
  // n samples of the load cell, plus the period that sees the n-th.
  c.expect.max_time_to_safe = n * cell_period(s) + period_of(s) + 1e-6;
  c.expect.max_height_lost = 0.02;
  c.expect.safe_held_to_end = true;
  Rig<double> rig(s.scenario, s.lift, s.sim);
  rig.inject_at(3.0);
  rig.tap().edit = [](double t, Measurements<double>& m) {
    if (t >= 3.0) m.force = kNaN;
  };
  rig.run_until(5.0);
  CHECK(rig.visited(Mode::kAssistance));
  FaultOutcome o = rig.outcome();
  CHECK(o.fault.field == dualmotor::MeasurementField::kForce);
  conclude(c, o);
}

TEST_CASE("01 load cell NaN: one bad sample is dropped, no fault, no NaN command", "[fault]") {
  Setup s = setup("sit_to_stand");
  Rig<double> rig(s.scenario, s.lift, s.sim);
  const double t0 = 3.0, t1 = 3.0 + cell_period(s);  // exactly one conversion
  rig.tap().edit = [&](double t, Measurements<double>& m) {
    if (t >= t0 && t < t1) m.force = kNaN;
  };
  bool finite = true;
  rig.observe = [&](double, const Command<double>& cmd) {
    finite = finite && std::isfinite(cmd.em2_torque) && std::isfinite(cmd.em1_velocity);
  };
  rig.run_until(5.0);
  CHECK(finite);
  CHECK(rig.controller().status().mode == Mode::kAssistance);
  CHECK(rig.controller().status().fault.cause == FaultCause::kNone);
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("02 load cell stale: safe state in Assistance and in Transfer", "[fault]") {
  Setup s = setup("sit_to_stand");
  FaultCase c{"02 load cell stale",
              "load cell stops converting at t = 3.0 s, mid sit-to-stand (Assistance)",
              {}};
  c.expect.cause = FaultCause::kLoadCellStale;
  c.expect.limit =
      within(s.lift.safety.load_cell_max_age - 1e-6, s.lift.safety.load_cell_max_age + 1e-6);
  // The last sample can be one conversion old at the freeze; then the age limit, one period.
  c.expect.max_time_to_safe =
      s.lift.safety.load_cell_max_age + cell_period(s) + 2 * period_of(s) + 1e-6;
  c.expect.max_height_lost = 0.05;
  c.expect.safe_held_to_end = true;
  Rig<double> rig(s.scenario, s.lift, s.sim);
  rig.inject_at(3.0);
  rig.run_until(6.0, [&](double t) {
    if (t >= 3.0) rig.actuator().freeze_sensor(sim::SensorId::kLoadCell, true);
  });
  conclude(c, rig.outcome());

  // Transfer (decided: hold, see docs/reliability.md): same cause, the lift stops and holds.
  Setup tr = setup("transfer_lift");
  FaultCase d{"02 load cell stale (transfer)", "load cell frozen at t = 4.0 s while lifting", {}};
  d.expect.end_mode = Mode::kFault;
  d.expect.cause = FaultCause::kLoadCellStale;
  d.expect.max_time_to_safe = c.expect.max_time_to_safe;
  // Lifting at transfer_speed until the safe command: at most that far up.
  d.expect.max_rise = tr.lift.transfer_speed * (d.expect.max_time_to_safe + 0.1);
  d.expect.safe_held_to_end = true;
  Rig<double> r2(tr.scenario, tr.lift, tr.sim);
  r2.inject_at(4.0);
  r2.run_until(7.0, [&](double t) {
    if (t >= 4.0) r2.actuator().freeze_sensor(sim::SensorId::kLoadCell, true);
  });
  const FaultOutcome o2 = r2.outcome();
  INFO(dualmotor::test::describe(d, o2));
  CHECK(dualmotor::test::check(d, o2).empty());
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("03 load cell saturated: no upward motion, slow lowering only", "[fault]") {
  Setup s = setup("transfer_lift");
  const double full = s.sim.load_cell.range;
  REQUIRE(s.lift.load_cell_full_scale == full);  // the controller knows the cell's scale
  FaultCase c{"03 load cell saturated",
              "load cell pinned at its full scale (+5000 N) from t = 4.0 s while lifting; the "
              "schedule lowers from 11 s",
              {}};
  c.expect.end_mode = Mode::kTransfer;
  c.expect.cause = FaultCause::kNone;
  // Upward motion stops at once: the hold (the safe command) within two periods.
  c.expect.max_time_to_safe = 2 * period_of(s) + 1e-6;
  c.expect.max_rise = s.lift.transfer_speed * 0.1;  // the lift's own stop, no further rise
  Rig<double> rig(s.scenario, s.lift, s.sim);
  rig.inject_at(4.0);
  rig.tap().edit = [&](double t, Measurements<double>& m) {
    if (t >= 4.0) m.force = full;
  };
  bool flagged = true, lowered = false;
  double v_low = 0.0;
  rig.observe = [&](double t, const Command<double>&) {
    const auto& st = rig.controller().status();
    if (t >= 4.01) flagged = flagged && (st.saturation & dualmotor::kSatLoadCellSaturated) != 0;
    if (t >= 12.0 && t < 14.0) {
      v_low = std::min(v_low, double(st.v0));
      lowered = true;
    }
  };
  rig.run_until(14.0);
  CHECK(flagged);  // reported every period while saturated
  REQUIRE(lowered);
  // Lowering at saturated_speed_fraction x transfer_speed (the slow speed), not faster.
  const double v_slow = s.lift.saturated_speed_fraction * s.lift.transfer_speed;
  CHECK(v_low == Approx(-v_slow).margin(0.1 * v_slow));
  CHECK(rig.controller().status().v0 == Approx(-v_slow).margin(0.1 * v_slow));
  FaultOutcome o = rig.outcome();
  o.note = "upward refused (load_cell_saturated), lowered at " +
           dualmotor::test::detail::fixed(-v_low * 1000, 1, " mm/s");
  conclude(c, o);

  // In Assistance force control is impossible: the safe state (force_high, value the reading).
  Setup a = setup("sit_to_stand");
  FaultCase d{"03 load cell saturated (assistance)",
              "load cell pinned at its full scale from t = 3.0 s, mid sit-to-stand",
              {}};
  d.expect.cause = FaultCause::kForceHigh;
  d.expect.value = within(full - 1e-3, full + 1e-3);
  d.expect.max_time_to_safe = 2 * period_of(a) + 1e-6;
  d.expect.max_height_lost = 0.02;
  d.expect.safe_held_to_end = true;
  Rig<double> r2(a.scenario, a.lift, a.sim);
  r2.inject_at(3.0);
  r2.tap().edit = [&](double t, Measurements<double>& m) {
    if (t >= 3.0) m.force = full;
  };
  r2.run_until(5.0);
  CHECK(r2.visited(Mode::kAssistance));
  conclude(d, r2.outcome());
  // In Transfer a reading more than 1 % above the full scale is no saturated cell: force_high.
  Rig<double> r3(s.scenario, s.lift, s.sim);
  r3.tap().edit = [&](double t, Measurements<double>& m) {
    if (t >= 4.0) m.force = 1.02 * full;
  };
  r3.run_until(4.1);
  CHECK(r3.controller().status().fault.cause == FaultCause::kForceHigh);
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("04 strap slack in Assistance: stop and brake, no upward wind-up", "[fault]") {
  Setup s = setup("sit_to_stand");
  FaultCase c{"04 strap slack mid-lift",
              "load cell reads 2 N (strap slack) from t = 4.5 s, standing, 200 N set-point",
              {}};
  c.expect.cause = FaultCause::kStrapSlack;
  c.expect.max_time_to_safe = s.lift.safety.slack_time + cell_period(s) + 2 * period_of(s);
  c.expect.max_rise = 0.01;
  // EM2's torque goes to 0 at once while the servo closes (20 ms delay + travel): the standing
  // patient's legs carry the load; 2 cm of strap paid out is the bound.
  c.expect.max_height_lost = 0.02;
  c.expect.safe_held_to_end = true;
  Rig<double> rig(s.scenario, s.lift, s.sim);
  rig.inject_at(4.5);
  rig.tap().edit = [](double t, Measurements<double>& m) {
    if (t >= 4.5) m.force = 2.0;
  };
  rig.run_until(6.0);
  conclude(c, rig.outcome());
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("05 overload 1.25x and 1.5x the rating: upward refused, static hold, lowering",
          "[fault]") {
  for (const double factor : {1.25, 1.5}) {
    Setup s = setup("transfer_lift");
    const double rating = s.lift.fsm.mass_max;  // the transfer requirement, 272 kg
    s.scenario.patient.mass = factor * rating;
    REQUIRE(sim::make_sim_config(s.scenario, sim::prototype_sim_config(), s.sim));
    const std::string name = factor < 1.3 ? "05 overload 1.25x" : "05 overload 1.5x";
    const std::string what = "patient of " + std::to_string(int(factor * rating)) +
                             " kg on the bed, operator lifts at 0.04 m/s; lowers from 11 s";
    FaultCase c{name.c_str(), what.c_str(), {}};
    // The overload refusal (kSatOverload) stops the upward motion once the strap carries more
    // than overload_factor x the rated load: no fault latches, the lift holds still, lowering
    // follows without a reset.
    c.expect.end_mode = Mode::kTransfer;
    c.expect.cause = FaultCause::kNone;
    Rig<double> rig(s.scenario, s.lift, s.sim);
    rig.inject_at(0.5);  // the operator's lift command
    double max_patient_rise = 0.0, f_peak = 0.0, t_refused = -1.0, v_hold = 0.0;
    bool faulted = false;
    // The patient rests on the bed, compressed into it by its weight: leaving the bed is rising
    // above the contact height.
    const double y0 = s.sim.plant.patient.contact_height;
    rig.observe = [&](double t, const Command<double>&) {
      const auto& st = rig.controller().status();
      max_patient_rise = std::max(max_patient_rise, rig.actuator().plant().patient().y() - y0);
      f_peak = std::max(f_peak, double(st.force_measured));
      if (t_refused < 0 && (st.saturation & dualmotor::kSatOverload) != 0) t_refused = t;
      faulted = faulted || st.mode == Mode::kFault || st.fault.cause != FaultCause::kNone;
      if (t > 7.0 && t < 8.5) v_hold = std::max(v_hold, std::abs(double(st.v0)));
    };
    rig.run_until(10.0);
    CHECK(t_refused > 0);  // the refusal, not a fault, stopped the lift
    CHECK(!faulted);
    CHECK(v_hold < 0.002);            // static hold while Up is still asked for
    CHECK(max_patient_rise < 0.005);  // the patient never left the bed (5 mm above it at most)
    // The strap never carried more than the threshold plus one load-cell period of winding.
    const double threshold = s.lift.overload_factor * rating * s.lift.actuator.g;
    CHECK(f_peak < threshold + 0.02 * threshold);
    // Lowering stays allowed (the schedule lowers from t = 11 s): the strap pays out.
    rig.run_until(14.0);
    CHECK(!faulted);
    CHECK(rig.controller().status().mode == Mode::kTransfer);
    CHECK(rig.controller().status().v0 < -0.5 * s.lift.transfer_speed);
    FaultOutcome o = rig.outcome();
    o.note = "upward refused (overload) " +
             dualmotor::test::detail::fixed(t_refused - 0.5, 2, " s") + " after Up at " +
             dualmotor::test::detail::fixed(f_peak, 0, " N") +
             " peak strap load, patient above the bed " +
             dualmotor::test::detail::fixed(max_patient_rise * 1000, 1, " mm") + "; lowered";
    conclude(c, o);
  }
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("06 one-sample encoder spike: rejected, no false fall, no velocity kick", "[fault]") {
  Setup s = setup("walking");
  FaultCase c{"06 encoder spike",
              "one EM2 encoder sample at t = 4.0 s jumps by -0.9 m/s (output) in speed and "
              "position, walking in Assistance",
              {}};
  c.expect.end_mode = Mode::kAssistance;
  c.expect.cause = FaultCause::kNone;
  c.expect.never_safe = true;
  Rig<double> rig(s.scenario, s.lift, s.sim);
  const double k = s.lift.actuator.R2 / s.lift.actuator.r;  // output m/s -> w2 rad/s
  dualmotor::Tick spike_stamp = dualmotor::kNoStamp;
  rig.inject_at(4.0);
  rig.tap().edit = [&](double t, Measurements<double>& m) {
    if (t >= 4.0 && spike_stamp == dualmotor::kNoStamp) spike_stamp = m.encoder_stamp;
    if (m.encoder_stamp == spike_stamp) {
      m.w2 -= 0.9 * k;
      m.theta2 -= 0.9 * k * 0.004;
    }
  };
  double max_v0_error = 0.0;
  rig.observe = [&](double, const Command<double>&) {
    dualmotor::ActuatorTruth tr;
    rig.actuator().truth(tr);
    max_v0_error = std::max(max_v0_error, std::abs(double(rig.controller().status().v0) - tr.v0));
  };
  rig.run_until(6.0);
  FaultOutcome o = rig.outcome();
  o.note = "largest controller v0 error " + dualmotor::test::detail::fixed(max_v0_error, 3, " m/s");
  CHECK(rig.controller().status().fall_phase == dualmotor::FallPhase::kIdle);
  CHECK(max_v0_error < 0.1);  // the spike never reached the controller's speed
  conclude(c, o);
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("07 encoder disagreement: position vs the driver's speed -> safe state", "[fault]") {
  Setup s = setup("transfer_lift");
  FaultCase c{"07 encoders disagree",
              "EM1 encoder position stops counting (slipping coupling) at t = 3.0 s while "
              "its driver's speed estimate goes on, lifting",
              {}};
  c.expect.cause = FaultCause::kEncoderMismatch;
  c.expect.max_time_to_safe = (s.lift.safety.mismatch_periods + 2) * period_of(s);
  c.expect.max_height_lost = 0.005;
  c.expect.max_rise = s.lift.transfer_speed * (c.expect.max_time_to_safe + 0.1);
  c.expect.safe_held_to_end = true;
  Rig<double> rig(s.scenario, s.lift, s.sim);
  double frozen = kNaN;
  rig.inject_at(3.0);
  rig.tap().edit = [&](double t, Measurements<double>& m) {
    if (t < 3.0) return;
    if (std::isnan(frozen)) frozen = m.theta1;
    m.theta1 = frozen;
  };
  rig.run_until(5.0);
  FaultOutcome o = rig.outcome();
  CHECK(o.fault.field == dualmotor::MeasurementField::kTheta1);
  conclude(c, o);

  // The other direction: EM2's driver reports a speed 100 rad/s off while walking.
  Setup w = setup("walking");
  Rig<double> r2(w.scenario, w.lift, w.sim);
  r2.inject_at(4.0);
  r2.tap().edit = [](double t, Measurements<double>& m) {
    if (t >= 4.0) m.w2 += 100.0;
  };
  r2.run_until(5.0);
  CHECK(r2.controller().status().fault.cause == FaultCause::kEncoderMismatch);
  CHECK(r2.controller().status().fault.field == dualmotor::MeasurementField::kTheta2);
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("09 real fall: arrested within the budget", "[fault]") {
  // The configuration issue 14 certified for the budget: the planner law with the predictive
  // detector. SPEC §8: 0.40 m from the detection at <= 1 m/s^2 (2 tolerable).
  Setup s = setup("fall");
  s.lift.arrest.method = dualmotor::ArrestLaw::kPlanner;
  s.lift.detector_kind = dualmotor::FallDetectorKind::kPredictive;
  REQUIRE(s.lift.validate().ok());
  FaultCase c{"09 real fall",
              "legs give way at t = 6.17 s in Assistance (70 kg; planner law, predictive "
              "detector); figures from the detection",
              {}};
  c.expect.end_mode = Mode::kTransfer;  // arrest, recovery, back to Transfer
  c.expect.cause = FaultCause::kNone;
  c.expect.max_height_lost = 0.40;  // the requirement itself, not a regression guard
  // The achieved 3.14 m/s^2 (20 ms mean of the body) + 10 %: a regression guard; SPEC §8's
  // 2 m/s^2 "tolerable" is exceeded for a 20 ms moment (docs/reliability.md).
  c.expect.max_peak_decel = 3.45;
  Rig<double> rig(s.scenario, s.lift, s.sim);
  rig.inject_on_arrest();
  rig.run_until(s.scenario.sim.duration + 8.0);
  CHECK(rig.visited(Mode::kFallArrest));
  CHECK(rig.visited(Mode::kFallRecovery));
  CHECK((rig.controller().status().saturation & dualmotor::kSatBrakeIneffective) == 0);
  FaultOutcome o = rig.outcome();
  o.note =
      "detected " +
      dualmotor::test::detail::fixed(rig.controller().status().detection_height_lost, 3, " m") +
      " below the onset";
  conclude(c, o);
}

TEST_CASE("09 real fall, the paper's law (documented figure, not the budget)", "[fault]") {
  Setup s = setup("fall");
  FaultCase c{"09p real fall, paper law",
              "the same fall with the default paper law (1 m/s^2) and speed detector: the "
              "paper law's figure",
              {}};
  c.expect.end_mode = Mode::kTransfer;
  c.expect.cause = FaultCause::kNone;
  // The paper's law achieves 0.405 m and a 2.8 m/s^2 peak (20 ms mean of the body): these
  // bounds are that achievement with 5 % / 10 % margin, a regression guard; the budget is met
  // by the planner law (case 09 above), docs/reliability.md states the paper law's miss.
  c.expect.hazard = "paper law: 0.405 m, just over the 0.40 m budget (the planner law keeps it)";
  c.expect.max_height_lost = 0.425;
  c.expect.max_peak_decel = 3.1;
  Rig<double> rig(s.scenario, s.lift, s.sim);
  rig.inject_on_arrest();
  rig.run_until(s.scenario.sim.duration + 8.0);
  CHECK(rig.visited(Mode::kFallArrest));
  CHECK(rig.visited(Mode::kFallRecovery));
  conclude(c, rig.outcome());
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("10 fast sit-down at 0.5 m/s: no false fall", "[fault]") {
  Setup s = fast_sit_down(0.5);
  FaultCase c{"10 fast sit-down",
              "stand-to-sit 0.40 m at 0.5 m/s peak, in Assistance (injected: the motion)",
              {}};
  c.expect.end_mode = Mode::kAssistance;
  c.expect.cause = FaultCause::kNone;
  c.expect.never_safe = true;
  Rig<double> rig(s.scenario, s.lift, s.sim);
  rig.inject_at(s.scenario.phase_start(1));
  double peak = 0.0;
  rig.observe = [&](double, const Command<double>&) {
    peak = std::max(peak, -rig.actuator().plant().patient().yd());
  };
  rig.run_until(s.scenario.sim.duration);
  CHECK(peak > 0.49);
  CHECK(!rig.visited(Mode::kFallArrest));
  FaultOutcome o = rig.outcome();
  o.note = "peak descent " + dualmotor::test::detail::fixed(peak, 2, " m/s");
  conclude(c, o);
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("17 brake servo stuck during a fall: escalation, then the safe state", "[fault]") {
  Setup s = setup("fall");
  REQUIRE(s.lift.arrest.brake_check);  // on by default
  FaultCase c{"17 brake servo stuck",
              "brake servo loses drive silently 0.1 s before the fall (stays open)",
              {}};
  // The arrest's brake check finds the brake force missing and escalates (EM2 full torque
  // against the motion, EM1 to rest at its limit, alarm kSatBrakeIneffective); the arrest
  // never hands over to an HF mode (whose safe command relies on the brake). EM2 holds the
  // patient; the brake proof fails, EM2 lowers the patient onto what is below (lower_speed)
  // and the arrest ends in the latched fault brake_ineffective, SPEC §9's safe command (EM2
  // torque 0), within brake_proof_timeout + lower_time of the escalation.
  c.expect.end_mode = Mode::kFault;
  c.expect.cause = FaultCause::kBrakeIneffective;
  c.expect.hazard =
      "no brake: EM2 and EM1 alone after the escalation, beyond the 0.40 m budget; the patient "
      "comes to rest on what is below the harness";
  c.expect.max_height_lost = 0.494;  // the achieved 0.470 m (lowered onto the floor) + 5 %
  Rig<double> rig(s.scenario, s.lift, s.sim);
  const double tf = s.scenario.fall_time();
  rig.inject_on_arrest();
  double t_alarm = -1.0, t_detect = -1.0, t_fault = -1.0, em2_peak_after = 0.0;
  bool safe_after = true;
  int proof = 0;
  rig.observe = [&](double t, const Command<double>& cmd) {
    const auto& st = rig.controller().status();
    if (t_detect < 0 && st.mode == Mode::kFallArrest) t_detect = t;
    if (t_alarm < 0 && (st.saturation & dualmotor::kSatBrakeIneffective) != 0) t_alarm = t;
    if (t_fault < 0 && st.mode == Mode::kFault) t_fault = t;
    if (t_fault >= 0) {
      safe_after = safe_after && dualmotor::test::is_safe_command(cmd, s.lift);
      em2_peak_after = std::max(em2_peak_after, std::abs(double(cmd.em2_torque)));
    }
  };
  rig.run_until(tf + 6.0, [&](double t) {
    if (t >= tf - 0.1) {
      sim::PlantPower p;
      p.servo = false;
      rig.actuator().plant().set_power(p);
    }
  });
  REQUIRE(t_alarm > 0);
  // The alarm comes at the end of the check's first window: the servo estimate's travel to the
  // law's angle, the servo's transport delay, then brake_check_delay (a bound from the
  // configuration, plus a period's rounding).
  const auto& cal = s.lift.brake;
  const double travel = (cal.angle_max - cal.angle_open) / cal.servo.max_speed;
  CHECK(t_alarm - t_detect <= cal.servo.delay + travel + s.lift.arrest.brake_check_delay + 0.02);
  const auto& arr = rig.controller().arrest_block().arrest();
  CHECK(arr.brake_check_value() < arr.brake_check_limit());
  // The end state is bounded: the fault within brake_proof_timeout + lower_time of the alarm
  // (the stated bound), latched, and from then on SPEC §9's safe command every period (EM2
  // torque 0). The proof failed (the output moved as EM2 let go).
  REQUIRE(t_fault > 0);
  CHECK(t_fault - t_alarm <= s.lift.arrest.brake_proof_timeout + s.lift.arrest.lower_time + 0.004);
  proof = arr.brake_proof();
  CHECK(proof == 2);
  CHECK(arr.brake_fault());
  CHECK(safe_after);
  CHECK(em2_peak_after == 0.0);
  const auto& st = rig.controller().status();
  CHECK(st.fault.value == Approx(arr.brake_check_value()).epsilon(1e-6));
  CHECK(st.fault.limit == Approx(arr.brake_check_limit()).epsilon(1e-6));
  FaultOutcome o = rig.outcome();
  o.note = "brake_ineffective alarm " +
           dualmotor::test::detail::fixed(t_alarm - t_detect, 3, " s") +
           " after the detection (braking seen " +
           dualmotor::test::detail::fixed(arr.brake_check_value(), 0, " N") + ", required " +
           dualmotor::test::detail::fixed(arr.brake_check_limit(), 0, " N") + "); brake proof " +
           (proof == 2 ? "failed" : "not passed") + ", lowered by EM2; fault " +
           dualmotor::test::detail::fixed(t_fault - t_alarm, 3, " s") + " after the alarm";
  conclude(c, o);
}

TEST_CASE("18 brake servo slow (200 ms delay): the fall budget", "[fault]") {
  Setup s = setup("fall");
  s.sim.plant.brake.delay = 0.2;
  FaultCase c{"18 brake servo slow",
              "brake servo transport delay 200 ms (nominal 20 ms), same fall as case 09",
              {}};
  // The brake check sees the late braking and escalates (EM2 full torque, EM1 to rest):
  // 0.24 m instead of 0.44 m without the escalation, a harder stop (12.4 m/s^2 for 20 ms
  // instead of 6.7). The brake then closes, the proof passes, the arrest goes on to Transfer.
  c.expect.end_mode = Mode::kTransfer;
  c.expect.cause = FaultCause::kNone;
  c.expect.max_height_lost = 0.249;  // the achieved 0.237 m + 5 % (regression guard)
  c.expect.max_peak_decel = 14.4;    // the achieved 13.07 m/s^2 + 10 %
  Rig<double> rig(s.scenario, s.lift, s.sim);
  rig.inject_on_arrest();
  bool alarm = false;
  int proof = 0;
  rig.observe = [&](double, const Command<double>&) {
    alarm = alarm || (rig.controller().status().saturation & dualmotor::kSatBrakeIneffective);
    if (rig.controller().status().mode == Mode::kFallArrest)
      proof = rig.controller().arrest_block().arrest().brake_proof();
  };
  rig.run_until(s.scenario.sim.duration + 8.0);
  CHECK(alarm);
  CHECK(proof == 3);  // the brake proved to hold before the hand-over
  CHECK(rig.visited(Mode::kFallRecovery));
  FaultOutcome o = rig.outcome();
  o.note = "brake_ineffective alarm, escalated; brake proof passed";
  conclude(c, o);
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("22 bad operator input: clamped or refused with a reason, Stop wins", "[fault]") {
  Setup s = setup("transfer_lift");
  // A top travel limit the schedule's lift (0.32 m at 0.04 m/s from 0.5 s to 8.5 s) reaches.
  s.lift.top_travel = 0.15;
  REQUIRE(s.lift.validate().ok());
  FaultCase c{"22 bad operator input",
              "NaN / negative / huge unloading force, NaN mass, Up then Down, Assistance while "
              "lifting, jog 5 and NaN, an unknown request code, Up and jog up at the top limit "
              "(0.15 m)",
              {}};
  c.expect.end_mode = Mode::kTransfer;
  c.expect.cause = FaultCause::kNone;
  c.expect.never_safe = false;
  Rig<double> rig(s.scenario, s.lift, s.sim);
  double x_max = -1.0;
  bool top_flagged = false;
  rig.observe = [&](double, const Command<double>&) {
    const auto& st = rig.controller().status();
    x_max = std::max(x_max, double(st.x0));
    top_flagged = top_flagged || (st.saturation & dualmotor::kSatTopLimit) != 0;
  };
  rig.inject_at(1.0);
  rig.at(1.0, Request::kSetUnloadingForce, kNaN);
  rig.at(1.1, Request::kSetUnloadingForce, -10.0);
  rig.at(1.2, Request::kSetUnloadingForce, 1e30);
  rig.at(1.3, Request::kSetPatientMass, kNaN);
  rig.at(1.4, Request::kSwitchToAssistance);
  rig.at(1.5, static_cast<Request>(200));
  rig.run_until(1.6);
  CHECK(rig.controller().status().force_target == Approx(s.lift.unloading_force));
  CHECK(!rig.controller().state().mass_valid);
  CHECK(rig.controller().status().mode == Mode::kTransfer);
  CHECK(rig.controller().status().refusal.code == dualmotor::RefusalCode::kInvalidRequest);
  // The jog upward stopped at the top limit (within one period's travel), reported.
  rig.run_until(8.5);
  CHECK(top_flagged);
  // EM1's drive stops within 50 ms of the zero command: at most that far beyond the limit.
  const double overshoot = s.lift.transfer_speed * 0.05;
  CHECK(x_max <= s.lift.top_travel + overshoot);
  CHECK(x_max >= s.lift.top_travel);
  CHECK(rig.controller().status().v0 == Approx(0.0).margin(0.002));
  // Up at the limit: accepted as a request, but no upward motion (kSatTopLimit).
  rig.at(8.6, Request::kUp);
  rig.run_until(8.9);
  CHECK((rig.controller().status().saturation & dualmotor::kSatTopLimit) != 0);
  CHECK(rig.controller().status().v0 == Approx(0.0).margin(0.002));
  CHECK(x_max <= s.lift.top_travel + overshoot);
  // Up then Down then Stop: Stop wins, the lift stops (lowering from the limit is allowed).
  rig.run_until(9.0);  // the schedule holds from 8.5 s to 11 s (no jog)
  rig.at(9.0, Request::kUp);
  rig.at(9.0, Request::kDown);  // the next period: the later request replaces the first
  rig.run_until(9.5);
  CHECK(rig.controller().status().v0 < -0.5 * s.lift.transfer_speed);
  rig.at(9.5, Request::kStop);
  rig.run_until(10.5);
  CHECK(rig.controller().status().v0 == Approx(0.0).margin(0.002));
  FaultOutcome o = rig.outcome();
  conclude(c, o);
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("24 one motor silently loses torque: divergence -> safe state", "[fault]") {
  Setup s = setup("transfer_lift");
  FaultCase c{"24 EM1 loses torque",
              "EM1's driver silently off (no fault bit) at t = 4.0 s while lifting 100 kg",
              {}};
  c.expect.cause = FaultCause::kEm1Tracking;
  c.expect.max_time_to_safe = s.lift.safety.em1_tracking_time + 0.1;
  c.expect.hazard = "EM1 holds nothing once off: the HF line back-drives";
  Rig<double> rig(s.scenario, s.lift, s.sim);
  rig.inject_at(4.0);
  rig.run_until(8.0, [&](double t) {
    if (t >= 4.0) {
      sim::PlantPower p;
      p.em1 = false;
      rig.actuator().plant().set_power(p);
    }
  });
  conclude(c, rig.outcome());
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("25 counter and clock wraps: no false trip across a 32-bit wrap", "[fault]") {
  Setup s = setup("sit_to_stand");
  s.sim.clock_wrap32 = true;
  s.sim.clock_offset = (Tick(1) << 32) - 3000000;  // wraps 3 s in, mid sit-to-stand
  FaultCase c{
      "25 clock wrap", "32-bit microsecond counter wraps at t = 3.0 s, mid sit-to-stand", {}};
  c.expect.end_mode = Mode::kAssistance;
  c.expect.cause = FaultCause::kNone;
  c.expect.never_safe = true;
  Rig<double> rig(s.scenario, s.lift, s.sim);
  rig.inject_at(3.0);
  rig.run_until(s.scenario.sim.duration);
  conclude(c, rig.outcome());
}

// ---------------------------------------------------------------------------------------------
// Plausibility: a clock jump larger than the period, and an old encoder sample.
TEST_CASE("plausibility: a clock jump beyond the period and an old encoder sample fault",
          "[fault]") {
  Setup s = setup("walking");
  {
    Rig<double> rig(s.scenario, s.lift, s.sim);
    rig.tap().edit = [](double t, Measurements<double>& m) {
      if (t >= 4.0) m.time += 50000;  // the stamp clock jumps 50 ms ahead of the loop's
    };
    rig.run_until(4.1);
    const auto& f = rig.controller().status().fault;
    CHECK(f.cause == FaultCause::kClock);
    CHECK(f.field == dualmotor::MeasurementField::kTime);
    CHECK(f.value == Approx(0.05).margin(1e-4));
  }
  {
    Rig<double> rig(s.scenario, s.lift, s.sim);
    rig.tap().edit = [](double t, Measurements<double>& m) {
      if (t >= 4.0) m.encoder_stamp -= 100000;  // samples 100 ms old, still advancing
    };
    rig.run_until(4.1);
    const auto& f = rig.controller().status().fault;
    CHECK(f.cause == FaultCause::kEncoderStale);
    CHECK(f.value == Approx(0.1).margin(2e-3));
  }
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("25 configuration checksum: a corrupted configuration is refused", "[fault]") {
  Setup s = setup("transfer_lift");
  const std::uint32_t released = dualmotor::config_checksum(s.lift);
  // Every single change is seen (one field each from several parts).
  for (int k = 0; k < 4; ++k) {
    LiftConfig<double> c = s.lift;
    if (k == 0) c.brake.k *= 1.01;
    if (k == 1) c.safety.force_max_factor = 2.0;
    if (k == 2) c.actuator.R2 = 19;
    if (k == 3) c.fsm.mass_max = 300;
    CAPTURE(k);
    CHECK(dualmotor::config_checksum(c) != released);
  }
  LiftConfig<double> bad = s.lift;
  bad.safety.force_max_factor = 3.0;  // a guard weakened in storage (1.25 -> 3)
  REQUIRE(bad.validate().ok());       // within its range: validation cannot see it
  FaultCase c{
      "25 config checksum",
      "safety.force_max_factor 1.25 -> 3 in storage (still in range), released CRC-32 kept; "
      "power-up",
      {}};
  c.expect.cause = FaultCause::kInvalidConfig;
  c.expect.max_time_to_safe = 0.0;
  c.expect.safe_held_to_end = true;
  c.expect.max_height_lost = 0.001;
  // The controller built with the released checksum: run the transfer scenario's power-up.
  Rig<double> rig(s.scenario, bad, s.sim, released);
  rig.inject_at(0.0);
  rig.run_until(3.0);
  CHECK(!rig.controller().status().config_valid);
  REQUIRE(rig.controller().issues().size() == 1);
  CHECK(std::string(rig.controller().issues()[0].field) == "checksum");
  conclude(c, rig.outcome());
  // The genuine configuration with its checksum runs.
  Rig<double> good(s.scenario, s.lift, s.sim, released);
  good.run_until(1.0);
  CHECK(good.controller().status().config_valid);
  CHECK(good.controller().status().mode == Mode::kTransfer);
}

// ---------------------------------------------------------------------------------------------
// Transfer's refusals, unit level (float and double): the top travel limit and a saturated load
// cell refuse upward motion with their flag; lowering stays allowed (slow when saturated).
TEMPLATE_TEST_CASE("transfer: top limit and saturated load cell, unit level", "[fault][transfer]",
                   float, double) {
  using S = TestType;
  LiftConfig<S> cfg = LiftConfig<S>::prototype();
  const auto model = dualmotor::LiftModel<S>::derive(cfg);
  typename dualmotor::TransferMode<S>::Config tc;
  tc.transfer_speed = cfg.transfer_speed;
  tc.top_travel = cfg.top_travel;
  tc.load_cell_full_scale = cfg.load_cell_full_scale;
  tc.saturated_speed_fraction = cfg.saturated_speed_fraction;
  dualmotor::TransferMode<S> tm(tc, model, cfg.brake);
  tm.enter(Mode::kTransfer, S(0));
  const S w_full = cfg.transfer_speed * model.kin.R1 / model.kin.r;  // EM1 at jog 1
  Measurements<S> m;
  m.force = S(700);
  dualmotor::ModeInput<S> in;
  in.m = &m;
  in.h = S(0.004);
  const auto step = [&](S x0, S jog) {
    in.x0 = x0;
    in.jog = jog;
    return tm.step(in);
  };
  // Below the limit: up at full speed, no flag.
  auto o = step(cfg.top_travel - S(0.01), S(1));
  CHECK(o.command.em1_velocity == Approx(w_full).epsilon(1e-5));
  CHECK((o.saturation & dualmotor::kSatTopLimit) == 0);
  // At and above it: refused with the flag; lowering allowed at full speed.
  for (const S x : {cfg.top_travel, cfg.top_travel + S(0.5)}) {
    o = step(x, S(1));
    CHECK(o.command.em1_velocity == S(0));
    CHECK((o.saturation & dualmotor::kSatTopLimit) != 0);
    o = step(x, S(-1));
    CHECK(o.command.em1_velocity == Approx(-w_full).epsilon(1e-5));
    CHECK((o.saturation & dualmotor::kSatTopLimit) == 0);
  }
  // A latched Up at the limit: refused the same way.
  tm.set_direction(1);
  o = step(cfg.top_travel, S(0));
  CHECK(o.command.em1_velocity == S(0));
  CHECK((o.saturation & dualmotor::kSatTopLimit) != 0);
  tm.set_direction(0);
  // A NaN position: no upward motion either.
  o = step(std::numeric_limits<S>::quiet_NaN(), S(1));
  CHECK(o.command.em1_velocity == S(0));
  // Saturated: never up, down at saturated_speed_fraction x transfer speed, reported.
  m.force = cfg.load_cell_full_scale;
  o = step(S(0), S(1));
  CHECK(o.command.em1_velocity == S(0));
  CHECK((o.saturation & dualmotor::kSatLoadCellSaturated) != 0);
  o = step(S(0), S(-1));
  CHECK(o.command.em1_velocity == Approx(-cfg.saturated_speed_fraction * w_full).epsilon(1e-5));
  CHECK((o.saturation & dualmotor::kSatLoadCellSaturated) != 0);
  // Just below the full scale: not saturated (an overload refuses the upward motion instead).
  m.force = cfg.load_cell_full_scale * S(0.999);
  o = step(S(0), S(-1));
  CHECK(o.command.em1_velocity == Approx(-w_full).epsilon(1e-5));
  CHECK((o.saturation & dualmotor::kSatLoadCellSaturated) == 0);
  // The range checks of the new fields.
  LiftConfig<S> bad = cfg;
  bad.top_travel = S(0);
  CHECK(!bad.validate().ok());
  bad = cfg;
  bad.saturated_speed_fraction = S(1.5);
  CHECK(!bad.validate().ok());
  bad = cfg;
  bad.load_cell_full_scale = std::numeric_limits<S>::quiet_NaN();
  CHECK(!bad.validate().ok());
}

// ---------------------------------------------------------------------------------------------
// The new checks of the safety monitor, unit level (float and double): screen() and supervise().
TEMPLATE_TEST_CASE("safety monitor: screening and supervision, unit level", "[fault][safety]",
                   float, double) {
  using S = TestType;
  using dualmotor::SafetyMonitor;
  const auto cfg = LiftConfig<S>::prototype();
  const auto& p = cfg.actuator;
  const S k2 = p.R2 / p.r;  // output m/s -> w2
  // A still lift sampled every 4 ms.
  const auto sample = [](int i) {
    Measurements<S> m;
    m.time = 1000000 + Tick(i) * 4000;
    m.encoder_stamp = m.time;
    m.force = S(200);
    m.force_stamp = m.time;
    return m;
  };
  SECTION("a one-sample spike is replaced once; a real step is one sample late") {
    SafetyMonitor<S> mon(cfg.safety, p);
    for (int i = 0; i < 5; ++i) mon.screen(sample(i));
    Measurements<S> m = sample(5);
    m.w2 = S(-0.9) * k2;
    CHECK(mon.screen(m).w2 == S(0));  // held
    CHECK(mon.screen(sample(6)).w2 == S(0));
    // A step that persists: accepted at the second sample.
    Measurements<S> a = sample(7), b = sample(8);
    a.w2 = b.w2 = S(-0.9) * k2;
    CHECK(mon.screen(a).w2 == S(0));
    CHECK(mon.screen(b).w2 == a.w2);
    // Beyond the overspeed limit: never hidden.
    SafetyMonitor<S> m2(cfg.safety, p);
    for (int i = 0; i < 5; ++i) m2.screen(sample(i));
    Measurements<S> o = sample(5);
    o.w2 = m2.w2_limit() * S(1.01);
    CHECK(m2.screen(o).w2 == o.w2);
  }
  SECTION("non-finite load-cell samples: dropped, the N-th passes and faults") {
    SafetyMonitor<S> mon(cfg.safety, p);
    mon.step(mon.screen(sample(0)), S(0.004));
    const int n = cfg.safety.force_nonfinite_samples;
    for (int i = 1; i <= n; ++i) {
      Measurements<S> m = sample(i);
      m.force = std::numeric_limits<S>::quiet_NaN();
      const Measurements<S> z = mon.screen(m);
      mon.step(z, S(0.004));
      CAPTURE(i);
      if (i < n) {
        CHECK(z.force == S(200));
        CHECK(z.force_stamp == sample(0).force_stamp);  // its age keeps growing
        CHECK(!mon.latched());
      } else {
        CHECK(mon.fault().cause == FaultCause::kNonFinite);
      }
    }
  }
  SECTION("position against speed: mismatch_periods samples in a row fault") {
    SafetyMonitor<S> mon(cfg.safety, p);
    const int n = cfg.safety.mismatch_periods;
    for (int i = 0; i < 3 + n; ++i) {
      Measurements<S> m = sample(i);
      m.w1 = S(600);  // the driver says 600 rad/s, the position stands still
      if (i == 0) m.w1 = S(0);
      mon.step(mon.screen(m), S(0.004));
      if (i < n) CHECK(!mon.latched());
    }
    CHECK(mon.fault().cause == FaultCause::kEncoderMismatch);
    CHECK(mon.fault().field == dualmotor::MeasurementField::kTheta1);
  }
  SECTION("EM1 tracking and strap slack need their time") {
    SafetyMonitor<S> mon(cfg.safety, p);
    dualmotor::Supervision<S> sv;
    sv.em1_supervised = true;
    sv.w1_command = S(600);
    sv.w1 = S(0);
    const int periods = static_cast<int>(cfg.safety.em1_tracking_time / S(0.004));
    for (int i = 0; i < periods - 1; ++i) mon.supervise(sv, S(0.004));
    CHECK(!mon.latched());
    for (int i = 0; i < 3; ++i) mon.supervise(sv, S(0.004));
    CHECK(mon.fault().cause == FaultCause::kEm1Tracking);
    CHECK(!mon.request_reset());  // the cause is present
    SafetyMonitor<S> s2(cfg.safety, p);
    dualmotor::Supervision<S> sl;
    sl.assisting = true;
    sl.force_desired = S(200);
    sl.force = S(2);
    for (int i = 0; i < 20; ++i) s2.supervise(sl, S(0.004));
    CHECK(!s2.latched());  // 80 ms < slack_time
    for (int i = 0; i < 10; ++i) s2.supervise(sl, S(0.004));
    CHECK(s2.fault().cause == FaultCause::kStrapSlack);
    // A 10 Hz load cell: one low sample is held for 100 ms (25 periods). Slack is decided over
    // slack_samples samples, so one or two low samples are not enough, the third is.
    SafetyMonitor<S> s4(cfg.safety, p);
    REQUIRE(cfg.safety.slack_samples == 3);
    for (int cell = 1; cell <= 3; ++cell) {
      for (int i = 0; i < 25; ++i) {
        sl.force_new = i == 0;
        s4.supervise(sl, S(0.004));
        CAPTURE(cell, i);
        CHECK(s4.latched() == (cell == 3));
      }
    }
    sl.force_new = true;
    // A low set-point (ramping in, or a patient who needs no help) is not slack.
    SafetyMonitor<S> s3(cfg.safety, p);
    sl.force_desired = S(30);
    for (int i = 0; i < 100; ++i) s3.supervise(sl, S(0.004));
    CHECK(!s3.latched());
  }
  SECTION("every fault cause has a name and a message") {
    for (int c = 0; c <= static_cast<int>(FaultCause::kBrakeIneffective); ++c) {
      dualmotor::SafetyFault f;
      f.cause = static_cast<FaultCause>(c);
      char buf[160];
      CHECK(std::string(dualmotor::to_string(f.cause)) != "?");
      CHECK(f.format(buf, sizeof buf) > 0);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The new checks never trip on the embedded scenarios (the 272 kg transfer requirement, the
// complete trial, the get-up-and-go course, the falls): no fault of any kind latches.
TEST_CASE("no false trip: every embedded scenario runs without a fault", "[fault]") {
  for (const std::string& name : sim::builtin_scenario_names()) {
    Setup s = setup(name.c_str());
    Rig<double> rig(s.scenario, s.lift, s.sim);
    rig.run_until(s.scenario.sim.duration);
    CAPTURE(name, dualmotor::to_string(rig.controller().status().fault.cause));
    CHECK(rig.controller().status().fault.cause == FaultCause::kNone);
    CHECK(!rig.visited(Mode::kFault));
  }
}

// Assisted walking at the campaign's lowest unloading force (50 N) for light and heavy
// patients: the strap-slack check (20 N for 0.1 s at a set-point of at least 40 N) stays quiet.
TEST_CASE("no false trip: assisted walking at 50 N unloading", "[fault]") {
  for (const double mass : {40.0, 70.0, 120.0}) {
    Setup s = setup("walking");
    s.scenario.patient.mass = mass;
    s.scenario.patient.initial_strap_force = 50.0;
    for (std::size_t i = 0; i < s.scenario.event_count; ++i) {
      if (s.scenario.events[i].action == sim::OperatorAction::kAssist)
        s.scenario.events[i].value = 50;
      if (s.scenario.events[i].action == sim::OperatorAction::kSetMass)
        s.scenario.events[i].value = mass;
    }
    REQUIRE(sim::make_sim_config(s.scenario, sim::prototype_sim_config(), s.sim));
    Rig<double> rig(s.scenario, s.lift, s.sim);
    double fmin = 1e9;
    rig.observe = [&](double t, const Command<double>&) {
      if (t > 2.0) fmin = std::min(fmin, double(rig.controller().status().force_measured));
    };
    rig.run_until(s.scenario.sim.duration);
    CAPTURE(mass, fmin, dualmotor::to_string(rig.controller().status().fault.cause));
    CHECK(rig.controller().status().mode == Mode::kAssistance);
  }
}
