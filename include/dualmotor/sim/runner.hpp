// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Closed-loop runner: a scenario's simulated lift (SimulatedActuator + SimulatedClock) driven
/// by the real LiftController through the one ControlLoop, the operator's schedule fed in as
/// OperatorInput, every period recorded. One control period per step() call; allocation-free
/// once constructed (the Recorder reserves ahead).
///
///     ControlLoop::period: read(m) -> LiftTask: LiftController::step(m, schedule input, dt)
///       -> write(command) -> record -> SimulatedClock::sleep_until (physics sub-steps)

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "dualmotor/control/lift_controller.hpp"
#include "dualmotor/control/lift_task.hpp"
#include "dualmotor/loop.hpp"
#include "dualmotor/sim/recorder.hpp"
#include "dualmotor/sim/scenario.hpp"
#include "dualmotor/sim/sim_params.hpp"

namespace dualmotor::sim {

/// Extra Recorder columns written by ScenarioRunner (after the recorder's fixed columns).
/// @ingroup sim
enum RunnerColumn : std::size_t {
  kRunForceDesired = 0,    ///< unloading force set-point in use (ramped) [N]
  kRunForceTarget,         ///< unloading force requested [N]
  kRunFallPhase,           ///< FallPhase of the arrest [-]
  kRunVRef,                ///< FallArrest EM2 loop speed reference [m/s]
  kRunFrictionTorque,      ///< Assistance: friction compensation in the EM2 torque [N m]
  kRunFeedbackForce,       ///< Assistance: PID correction / DOB estimate [N]
  kRunBrakeTorqueDesired,  ///< brake torque the controller wants [N m]
  kRunBrakeAngleEstimate,  ///< controller's servo angle estimate [rad]
  kRunV0Measured,          ///< output speed from the encoders [m/s]
  kRunX0Measured,          ///< output position from the encoders, relative to reset [m]
  kRunMass,                ///< patient mass in use by the controller [kg]
  kRunEngaging,            ///< 1 while a mode change's brake sequence runs [-]
  kRunSaturation,          ///< SaturationFlag bits [-]
  kRunColumnCount          ///< number of runner columns
};

/// The column list of ScenarioRunner's extra Recorder columns: `v(column, name, unit, doc,
/// value)` once per column, in column order, where `value(const LiftStatus<S>&)` computes the
/// row's value from the controller's status. The runner names and fills its columns from this
/// one list (see visit_recorder_columns() for the fixed columns before them).
/// @ingroup sim
template <typename S, typename V>
constexpr void visit_runner_columns(V&& v) {
  using St = LiftStatus<S>;
  v(kRunForceDesired, "force_desired", "N", "unloading force set-point in use (ramped)",
    [](const St& st) noexcept { return st.force_desired; });
  v(kRunForceTarget, "force_target", "N", "unloading force requested",
    [](const St& st) noexcept { return st.force_target; });
  v(kRunFallPhase, "fall_phase", "-", "FallPhase of the arrest",
    [](const St& st) noexcept { return S(static_cast<int>(st.fall_phase)); });
  v(kRunVRef, "v_ref", "m/s", "FallArrest EM2 loop speed reference",
    [](const St& st) noexcept { return st.v_ref; });
  v(kRunFrictionTorque, "friction_torque", "N m",
    "Assistance: friction compensation in the EM2 torque",
    [](const St& st) noexcept { return st.em2_friction_torque; });
  v(kRunFeedbackForce, "feedback_force", "N", "Assistance: PID correction / DOB estimate",
    [](const St& st) noexcept { return st.em2_feedback_force; });
  v(kRunBrakeTorqueDesired, "brake_torque_desired", "N m", "brake torque the controller wants",
    [](const St& st) noexcept { return st.brake_torque_desired; });
  v(kRunBrakeAngleEstimate, "brake_angle_estimate", "rad", "controller's servo angle estimate",
    [](const St& st) noexcept { return st.brake_angle_estimate; });
  v(kRunV0Measured, "v0_measured", "m/s", "output speed from the encoders",
    [](const St& st) noexcept { return st.v0; });
  v(kRunX0Measured, "x0_measured", "m", "output position from the encoders, relative to reset",
    [](const St& st) noexcept { return st.x0; });
  v(kRunMass, "mass", "kg", "patient mass in use by the controller",
    [](const St& st) noexcept { return st.patient_mass; });
  v(kRunEngaging, "engaging", "-", "1 while a mode change's brake sequence runs",
    [](const St& st) noexcept { return st.engaging ? S(1) : S(0); });
  v(kRunSaturation, "saturation", "-", "SaturationFlag bits",
    [](const St& st) noexcept { return S(static_cast<double>(st.saturation)); });
}

namespace detail {
/// True when visit_runner_columns() lists every RunnerColumn once, in order.
constexpr bool runner_columns_in_order() noexcept {
  std::size_t next = 0;
  bool ok = true;
  visit_runner_columns<double>([&](std::size_t col, const char*, const char*, const char*,
                                   const auto&) { ok = ok && col == next++; });
  return ok && next == kRunColumnCount;
}
static_assert(runner_columns_in_order(),
              "visit_runner_columns must list every RunnerColumn once, in order");
}  // namespace detail

/// The simulator configuration for scenario `s` on top of `base` (rates, seed, patient,
/// imposed trajectory, fall instant, contact, initial strap tension). A hanging patient resting
/// on a contact starts at its static equilibrium there. @return false when the trajectory does
/// not fit (see build_trajectory()). Not real-time (O(knots)), allocation-free.
/// @ingroup sim
inline bool make_sim_config(const Scenario& s, const SimConfig& base, SimConfig& out) noexcept {
  out = base;
  out.seed = s.sim.seed;
  PlantConfig& pc = out.plant;
  pc.dt = 1.0 / s.sim.physics_rate;
  PatientConfig& p = pc.patient;
  p.mass = s.patient.mass;
  p.initial_mode = s.patient.hanging ? PatientMode::kFree : PatientMode::kImposed;
  p.contact_enabled = s.patient.contact;
  p.contact_height = s.patient.contact_height;
  p.initial_height = s.patient.initial_height;
  pc.initial_tension = s.patient.initial_strap_force;
  const double weight = p.mass * p.g;
  if (s.patient.hanging && s.patient.contact && s.patient.initial_height <= p.contact_height &&
      p.contact_stiffness > 0.0) {
    const double t0 = pc.initial_tension < 0.0 ? weight : pc.initial_tension;
    const double carried = weight > t0 ? weight - t0 : 0.0;
    p.initial_height = p.contact_height - carried / p.contact_stiffness;
  }
  p.fall_time = s.fall_time();
  if (const Phase* f = s.fall_phase()) {
    p.residual_support = f->residual_support;
    p.residual_time_constant = f->residual_time_constant;
  }
  return build_trajectory(s, pc.trajectory).ok;
}

/// Runs a scenario closed-loop: SimulatedActuator + LiftController + Recorder.
///
/// The controller's first period is the first one in which every sensor has a sample (the
/// simulated load cell publishes its first conversion after one sample period); before that
/// the lift sits in its initial state (brake closed). Event times are simulation times.
/// Operator events are turned into OperatorInput requests, at most one per control period, in
/// schedule order: `assist` = SetUnloadingForce(value) then SwitchToAssistance (unless already in
/// Assistance); `transfer` = SwitchToTransfer; `move` = a dead-man jog of value / transfer_speed
/// held until the next move/stop; `stop` = Stop; `set_mass` = SetPatientMass(value); `reset` =
/// Reset. A request the controller refuses is not retried (see LiftStatus::refusal).
/// @ingroup sim
template <typename S = double>
class ScenarioRunner final : private OperatorSource<S>, private LoopObserver<S> {
 public:
  /// Builds the lift for `s` (simulator from `sim`, controller from `lift`) and a recorder of
  /// `record_capacity` rows (0: one per control period of the scenario, plus one). The control
  /// period is `1 / control_rate` rounded to whole microseconds.
  ScenarioRunner(const Scenario& s, const SimConfig& sim, const LiftConfig<S>& lift,
                 std::size_t record_capacity = 0)
      : scenario_(s),
        sim_(sim),
        clock_(sim_),
        ctrl_(lift),
        task_(ctrl_, this),
        loop_(sim_, clock_, loop_config(s)),
        rec_(record_capacity > 0
                 ? record_capacity
                 : static_cast<std::size_t>(std::ceil(s.sim.duration * s.sim.control_rate)) + 1,
             kRunColumnCount) {
    visit_runner_columns<S>([this](std::size_t col, const char* name, const char*, const char*,
                                   const auto&) { rec_.set_extra_name(col, name); });
    dt_ = to_seconds<S>(loop_.config().period);
    steps_total_ = static_cast<long>(std::lround(s.sim.duration * s.sim.control_rate));
    // Power-up: the controller starts once every sensor has published a sample (a HX711-class
    // load cell needs up to one conversion period), with the lift in its initial state.
    Measurements<S> m;
    sim_.measure(m);
    for (int k = 0; k < 1000 && m.force_stamp == kNoStamp; ++k) {
      sim_.advance_to(sim_.now() + loop_.config().period);
      sim_.measure(m);
      ++warmup_;
    }
    loop_.start();
  }

  /// Runs one control period. @return false once the scenario's duration is reached. @rt_safe
  bool step() noexcept {
    if (steps_ + warmup_ >= steps_total_) return false;
    loop_.period(task_, this);
    ++steps_;
    return true;
  }

  /// Runs to the end. @rt_safe
  void run() noexcept {
    while (step()) {
    }
  }

  long steps() const noexcept { return steps_; }  ///< controller periods run
  /// Controller periods in the scenario (its duration minus the power-up wait).
  long total_steps() const noexcept { return steps_total_ - warmup_; }
  /// Control periods simulated before the controller started (sensors not ready yet).
  long warmup_steps() const noexcept { return warmup_; }
  S dt() const noexcept { return dt_; }                                   ///< control period [s]
  const Recorder<S>& recorder() const noexcept { return rec_; }           ///< the log
  const SimulatedActuator<S>& actuator() const noexcept { return sim_; }  ///< the lift
  SimulatedActuator<S>& actuator() noexcept { return sim_; }  ///< the lift (fault injection)
  const LiftController<S>& controller() const noexcept { return ctrl_; }  ///< the controller
  const ControlLoop<S>& loop() const noexcept { return loop_; }           ///< the loop
  const Scenario& scenario() const noexcept { return scenario_; }         ///< the scenario
  /// Requests the controller refused so far (each one counted once).
  int refusals() const noexcept { return refusals_; }

 private:
  struct Pending {
    Request request = Request::kNone;
    S value = S(0);
  };
  static constexpr std::size_t kQueue = 16;

  void push(Request r, S v) noexcept {
    if (qn_ >= kQueue) return;
    queue_[(qhead_ + qn_) % kQueue] = Pending{r, v};
    ++qn_;
  }

  // Turns the events due at time t into queued requests (and the jog state).
  void schedule(double t) noexcept {
    const double half = 0.5 / scenario_.sim.control_rate;
    while (next_event_ < scenario_.event_count && scenario_.events[next_event_].time <= t + half) {
      const OperatorEvent& e = scenario_.events[next_event_++];
      switch (e.action) {
        case OperatorAction::kAssist:
          push(Request::kSetUnloadingForce, S(e.value));
          if (ctrl_.status().mode != Mode::kAssistance) push(Request::kSwitchToAssistance, S(0));
          break;
        case OperatorAction::kTransfer:
          push(Request::kSwitchToTransfer, S(0));
          break;
        case OperatorAction::kMove: {
          const S speed = ctrl_.config().transfer_speed;
          jog_ = speed > S(0) ? S(e.value) / speed : S(0);
          break;
        }
        case OperatorAction::kStop:
          jog_ = S(0);
          push(Request::kStop, S(0));
          break;
        case OperatorAction::kSetMass:
          push(Request::kSetPatientMass, S(e.value));
          break;
        case OperatorAction::kReset:
          push(Request::kReset, S(0));
          break;
      }
    }
  }

  static LoopConfig loop_config(const Scenario& s) noexcept {
    LoopConfig c;
    c.period = static_cast<Tick>(std::llround(1e6 / s.sim.control_rate));
    return c;
  }

  // OperatorSource: the schedule's requests due at the period's start.
  OperatorInput<S> next(const Measurements<S>& m) noexcept override {
    (void)m;
    schedule(sim_.time());
    OperatorInput<S> op;
    if (qn_ > 0) {
      op.request = queue_[qhead_].request;
      op.value = queue_[qhead_].value;
      qhead_ = (qhead_ + 1) % kQueue;
      --qn_;
    }
    op.jog = jog_;
    return op;
  }

  // LoopObserver: the row of this period (the instant of its read).
  void on_period(const PeriodRecord<S>& r, const Actuator<S>& a) noexcept override {
    const LiftStatus<S>& st = ctrl_.status();
    if (task_.last_input().request != Request::kNone && !st.request_accepted) ++refusals_;
    S extra[kRunColumnCount];
    visit_runner_columns<S>([&](std::size_t col, const char*, const char*, const char*,
                                const auto& value) noexcept { extra[col] = value(st); });
    rec_.record(a, r.m, r.command, static_cast<int>(st.mode), extra, kRunColumnCount);
  }

  Scenario scenario_;
  SimulatedActuator<S> sim_;
  SimulatedClock<S> clock_;
  LiftController<S> ctrl_;
  LiftTask<S> task_;
  ControlLoop<S> loop_;
  Recorder<S> rec_;
  S dt_ = S(0.004);
  long steps_ = 0;
  long steps_total_ = 0;
  long warmup_ = 0;
  std::size_t next_event_ = 0;
  Pending queue_[kQueue] = {};
  std::size_t qhead_ = 0;
  std::size_t qn_ = 0;
  S jog_ = S(0);
  int refusals_ = 0;
};

}  // namespace dualmotor::sim
