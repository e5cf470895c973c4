// SPDX-License-Identifier: MIT
// LiftStatus assembly: the step copies only the common part and the active block's part of the
// status each period (the others change only on a mode change or an accepted event, when every
// part is copied). The oracle is the full assembly from the blocks' states
// (LiftController::assembled_status()), compared field by field in every period of whole
// trials that visit every mode, for both arrest laws and both detectors, in float and double.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <string>

#include "dualmotor/sim/runner.hpp"
#include "dualmotor/sim/sim_params.hpp"
#include "dualmotor_sim/scenario_io.hpp"

using namespace dualmotor;

namespace {

// Bitwise equality (NaN equals NaN, -0 differs from +0: "the same value").
template <typename T>
bool same(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

// The parts assemble_status() copies per block, compared; returns the first differing field.
template <typename S>
std::string first_difference(const LiftStatus<S>& a, const LiftStatus<S>& b) {
#define DM_CMP(f) \
  if (!same(a.f, b.f)) return #f
  DM_CMP(mode);
  DM_CMP(patient_mass);
  DM_CMP(mass_valid);
  DM_CMP(mass_source);
  DM_CMP(weighing.valid);
  DM_CMP(weighing.mass);
  DM_CMP(weighing.force_mean);
  DM_CMP(weighing.force_sd);
  DM_CMP(weighing.samples);
  DM_CMP(weighing.still_time);
  DM_CMP(force_target);
  DM_CMP(force_desired);
  DM_CMP(em2_friction_torque);
  DM_CMP(em2_feedback_force);
  DM_CMP(fall_phase);
  DM_CMP(v_ref);
  DM_CMP(em2_feedforward);
  DM_CMP(arrest_status);
  DM_CMP(arrest_a_d);
  DM_CMP(arrest_stop_distance);
  DM_CMP(engaging);
  DM_CMP(recovery_target);
#undef DM_CMP
  return {};
}

template <typename S>
void check_trial(const char* scenario, ArrestLaw law, FallDetectorKind detector) {
  namespace sim = dualmotor::sim;
  const auto load = sim::builtin_scenario(scenario);
  REQUIRE(load.ok);
  sim::SimConfig sc;
  REQUIRE(sim::make_sim_config(load.scenario, sim::prototype_sim_config(), sc));
  LiftConfig<S> cfg = LiftConfig<S>::prototype();
  cfg.arrest.method = law;
  cfg.detector_kind = detector;
  sim::ScenarioRunner<S> run(load.scenario, sc, cfg);
  bool seen[kModeCount] = {};
  long periods = 0;
  long mismatches = 0;
  std::string first;
  while (run.step()) {
    const LiftStatus<S>& st = run.controller().status();
    seen[static_cast<int>(st.mode)] = true;
    const std::string d = first_difference(st, run.controller().assembled_status());
    if (!d.empty()) {
      if (mismatches == 0) first = d + " at period " + std::to_string(periods);
      ++mismatches;
    }
    ++periods;
  }
  CAPTURE(scenario, static_cast<int>(law), static_cast<int>(detector), first);
  CHECK(periods > 1000);
  CHECK(mismatches == 0);
  // The trial reached the modes whose parts are assembled incrementally.
  CHECK(seen[static_cast<int>(Mode::kTransfer)]);
  CHECK(seen[static_cast<int>(Mode::kAssistance)]);
  CHECK(seen[static_cast<int>(Mode::kFallArrest)]);
  CHECK(seen[static_cast<int>(Mode::kFallRecovery)]);
}

}  // namespace

TEMPLATE_TEST_CASE("status: the per-block assembly equals the full assembly in every period",
                   "[lift][status]", float, double) {
  using S = TestType;
  for (const char* name : {"complete_trial", "fall"}) {
    check_trial<S>(name, ArrestLaw::kPaper, FallDetectorKind::kPaperSpeed);
    check_trial<S>(name, ArrestLaw::kPlanner, FallDetectorKind::kPredictive);
  }
}

TEST_CASE("status: a reset copies every part afresh", "[lift][status]") {
  LiftController<double> c(LiftConfig<double>::prototype());
  Measurements<double> m;
  m.force = 700.0;
  m.force_stamp = 0;
  OperatorInput<double> op;
  op.request = Request::kSetPatientMass;
  op.value = 80.0;
  c.step(m, op, 0.004);
  REQUIRE(c.status().mass_valid);
  CHECK(c.status().patient_mass == 80.0);
  c.reset();
  m.time = m.encoder_stamp = m.force_stamp = 4000;
  c.step(m, OperatorInput<double>{}, 0.004);
  CHECK_FALSE(c.status().mass_valid);
  CHECK(first_difference(c.status(), c.assembled_status()).empty());
}
