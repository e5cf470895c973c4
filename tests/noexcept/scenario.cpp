// SPDX-License-Identifier: MIT
// Scenario data and the closed-loop runner compile without exceptions/RTTI, float and double.
#include "dualmotor/sim/scenario.hpp"
#include "dualmotor/sim/runner.hpp"

namespace {

template <typename S>
long run_scenario() {
  dualmotor::sim::Scenario s;
  s.set_name("noexcept");
  dualmotor::sim::Phase p;
  p.kind = dualmotor::sim::PhaseKind::kSitToStand;
  p.height = 0.4;
  p.duration = 1.8;
  s.add_phase(p);
  s.add_event(dualmotor::sim::OperatorEvent{0.0, dualmotor::sim::OperatorAction::kSetMass, 70});
  s.sim.duration = 0.1;
  if (!s.validate().ok()) return -1;
  dualmotor::sim::SimConfig cfg;
  if (!dualmotor::sim::make_sim_config(s, dualmotor::sim::prototype_sim_config(), cfg)) return -1;
  dualmotor::sim::ScenarioRunner<S> run(s, cfg, dualmotor::LiftConfig<S>::prototype());
  run.run();
  return run.steps();
}

}  // namespace

long dualmotor_noexcept_scenario() { return run_scenario<float>() + run_scenario<double>(); }
