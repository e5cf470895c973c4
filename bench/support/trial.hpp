// SPDX-License-Identifier: MIT
#pragma once
// A recorded closed-loop trial for the benchmarks: the complete trial (weighing, assistance,
// fall, arrest, recovery, transfer) on the simulated prototype, with every control period's
// measurements and operator input kept, so that a benchmark can replay realistic, varying inputs
// through a LiftController without the simulator in the timed loop. Not real-time (allocates at
// set-up); the replay itself does not allocate.
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "dualmotor/control/lift_controller.hpp"
#include "dualmotor/sim/runner.hpp"
#include "dualmotor/sim/scenario.hpp"
#include "dualmotor/sim/sim_params.hpp"
#include "dualmotor_sim/experiments.hpp"
#include "dualmotor_sim/scenario_io.hpp"

namespace dualmotor::bench {

/// The reference trial: the built-in complete trial stretched to `duration` seconds
/// (the final fall/recovery/transfer phase is lengthened), at `control_rate` / `physics_rate`.
inline sim::Scenario complete_trial(double duration = 60.0, double control_rate = 1000.0,
                                    double physics_rate = 10000.0,
                                    ForceAlgorithm algorithm = ForceAlgorithm::kDob) {
  sim::ScenarioLoad l = sim::builtin_scenario("complete_trial");
  if (!l.ok) {
    std::fprintf(stderr, "complete_trial: %s\n", l.error.c_str());
    std::abort();
  }
  sim::Scenario s = l.scenario;
  const double extra = duration - s.sim.duration;
  if (extra > 0.0 && s.phase_count > 0) s.phases[s.phase_count - 1].duration += extra;
  s.sim.duration = duration;
  s.sim.control_rate = control_rate;
  s.sim.physics_rate = physics_rate;
  s.controller.algorithm = algorithm;
  if (!s.validate().ok()) {
    std::fprintf(stderr, "complete_trial: stretched scenario does not validate\n");
    std::abort();
  }
  return s;
}

/// The simulated prototype for scenario `s`.
inline sim::SimConfig sim_config_for(const sim::Scenario& s) {
  sim::SimConfig cfg;
  if (!sim::make_sim_config(s, sim::prototype_sim_config(s.sim.seed), cfg)) {
    std::fprintf(stderr, "sim_config_for: trajectory does not fit\n");
    std::abort();
  }
  return cfg;
}

/// The identified lift controller for `s` (as run_trial() uses it), in scalar S.
template <typename S>
LiftConfig<S> lift_config_for(const sim::Scenario& s);

template <>
inline LiftConfig<double> lift_config_for<double>(const sim::Scenario& s) {
  return sim::lift_config_for(s, sim::prototype_identification());
}

template <>
inline LiftConfig<float> lift_config_for<float>(const sim::Scenario& s) {
  const LiftConfig<double> d = sim::lift_config_for(s, sim::prototype_identification());
  LiftConfig<float> c = LiftConfig<float>::prototype(d.algorithm);
  c.force.friction.b = static_cast<float>(d.force.friction.b);
  c.force.friction.c = static_cast<float>(d.force.friction.c);
  c.force.friction.d = static_cast<float>(d.force.friction.d);
  c.force.friction.w_s = static_cast<float>(d.force.friction.w_s);
  c.brake.k = static_cast<float>(d.brake.k);
  c.brake.angle_open = static_cast<float>(d.brake.angle_open);
  c.brake.angle_contact = static_cast<float>(d.brake.angle_contact);
  c.brake.angle_max = static_cast<float>(d.brake.angle_max);
  c.arrest.law.a_d = static_cast<float>(d.arrest.law.a_d);
  c.arrest.law.max_force = d.arrest.law.max_force;
  c.detector.v_detect = static_cast<float>(d.detector.v_detect);
  return c;
}

/// One recorded control period.
template <typename S>
struct RecordedStep {
  Measurements<S> m{};                 ///< what the controller read
  OperatorInput<S> op{};               ///< what the operator asked
  Mode mode_before = Mode::kTransfer;  ///< controller mode before the step
};

/// A recorded trial: the inputs of every period and the controller at the start of the run.
template <typename S>
struct RecordedTrial {
  std::vector<RecordedStep<S>> steps;  ///< every period, in order
  S dt = S(0.001);                     ///< control period [s]
  LiftConfig<S> config{};              ///< the controller's configuration
  std::vector<Mode> mode_after;        ///< mode after each step (the closed-loop run's)
  std::vector<Command<S>> commands;    ///< the controller's command of each step
  long warmup = 0;                     ///< control periods simulated before the first step

  /// Index of the first step whose mode before the step is `m` and that starts a run of at
  /// least `min_len` steps in it; `len` receives the run's length. steps.size() when none.
  std::size_t segment(Mode m, std::size_t min_len, std::size_t& len) const {
    std::size_t i = 0;
    while (i < steps.size()) {
      if (steps[i].mode_before != m) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j < steps.size() && steps[j].mode_before == m) ++j;
      if (j - i >= min_len) {
        len = j - i;
        return i;
      }
      i = j;
    }
    len = 0;
    return steps.size();
  }
};

/// Runs scenario `s` closed loop (simulated prototype + LiftController<S> with `cfg`), keeping
/// every period's inputs. Power-up wait and operator schedule follow sim::ScenarioRunner.
template <typename S>
RecordedTrial<S> record_trial(const sim::Scenario& s, const LiftConfig<S>& cfg) {
  RecordedTrial<S> r;
  r.config = cfg;
  r.dt = S(1.0 / s.sim.control_rate);
  const long n = std::lround(s.sim.duration * s.sim.control_rate);
  r.steps.reserve(static_cast<std::size_t>(n));
  r.mode_after.reserve(static_cast<std::size_t>(n));
  r.commands.reserve(static_cast<std::size_t>(n));
  sim::SimulatedActuator<S> act(sim_config_for(s));
  LiftController<S> ctrl(cfg);
  struct Pending {
    Request request;
    S value;
  };
  std::vector<Pending> queue;
  std::size_t qhead = 0, next_event = 0;
  S jog = S(0);
  const double half = 0.5 / s.sim.control_rate;
  // Power-up as in ScenarioRunner: the controller starts once the load cell has published.
  {
    Measurements<S> m;
    act.measure(m);
    for (int k = 0; k < 1000 && m.force_stamp == dualmotor::kNoStamp; ++k) {
      act.advance(r.dt);
      act.measure(m);
      ++r.warmup;
    }
  }
  for (long k = r.warmup; k < n; ++k) {
    const double t = act.time();
    while (next_event < s.event_count && s.events[next_event].time <= t + half) {
      const sim::OperatorEvent& e = s.events[next_event++];
      switch (e.action) {
        case sim::OperatorAction::kAssist:
          queue.push_back({Request::kSetUnloadingForce, S(e.value)});
          if (ctrl.status().mode != Mode::kAssistance) {
            queue.push_back({Request::kSwitchToAssistance, S(0)});
          }
          break;
        case sim::OperatorAction::kTransfer:
          queue.push_back({Request::kSwitchToTransfer, S(0)});
          break;
        case sim::OperatorAction::kMove:
          jog = S(e.value) / cfg.transfer_speed;
          break;
        case sim::OperatorAction::kStop:
          jog = S(0);
          queue.push_back({Request::kStop, S(0)});
          break;
        case sim::OperatorAction::kSetMass:
          queue.push_back({Request::kSetPatientMass, S(e.value)});
          break;
        case sim::OperatorAction::kReset:
          queue.push_back({Request::kReset, S(0)});
          break;
      }
    }
    RecordedStep<S> st;
    if (qhead < queue.size()) {
      st.op.request = queue[qhead].request;
      st.op.value = queue[qhead].value;
      ++qhead;
    }
    st.op.jog = jog;
    act.read(st.m);
    st.mode_before = ctrl.status().mode;
    const Command<S> c = ctrl.step(st.m, st.op, r.dt);
    act.write(c);
    act.advance(r.dt);
    r.steps.push_back(st);
    r.mode_after.push_back(ctrl.status().mode);
    r.commands.push_back(c);
  }
  return r;
}

}  // namespace dualmotor::bench
