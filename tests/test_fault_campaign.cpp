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

  Rig(const sim::Scenario& s, const LiftConfig<S>& lift, const sim::SimConfig& sc)
      : sc_(s),
        act_(sc),
        tap_(act_),
        clock_(act_),
        ctrl_(lift),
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
      trace.period(t, safe, finite, tr.x0, tr.v0);
      ++modes_[static_cast<int>(ctrl_.status().mode)];
      if (observe) observe(t, c);
    }
  }

  // The injection instant [s] (the trace's reference).
  void inject_at(double t) { inject_at_ = t; }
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

// ---------------------------------------------------------------------------------------------
// 01: a non-finite load-cell value.
TEST_CASE("01 load cell NaN: safe state, the value never reaches a command", "[fault]") {
  FaultCase c{
      "01 load cell NaN", "load cell reads NaN from t = 3.0 s, mid-assistance (sit-to-stand)", {}};
  c.expect.end_mode = Mode::kFault;
  c.expect.cause = FaultCause::kNonFinite;
  c.expect.max_time_to_safe = 0.02;
  c.expect.max_height_lost = 0.03;
  c.expect.safe_held_to_end = true;
  Setup s = setup("sit_to_stand");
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
