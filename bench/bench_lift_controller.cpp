// SPDX-License-Identifier: MIT
// The lift controller's full step in each mode (Transfer, Assistance with each force controller,
// FallArrest, FallRecovery, Fault), for double and float.
//
// Method: the 60 s complete trial (1 kHz control, 10 kHz physics) is run closed loop once at
// set-up with every period's measurements and operator input recorded (support/trial.hpp). A
// benchmark takes the controller as it was at the start of the longest stretch of one mode (by
// replaying the recording up to there: the controller is deterministic) and then replays that
// stretch's inputs cyclically, restoring the controller snapshot at each wrap (one copy per
// stretch of >= 200 steps). The inputs therefore vary like the real ones (sensor noise,
// load-cell sample timing, motion) and the branches taken are the real ones.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <string>
#include <utility>

#include "support/bench_alloc.hpp"
#include "support/trial.hpp"

namespace {

using dualmotor::ForceAlgorithm;
using dualmotor::LiftController;
using dualmotor::Mode;
using dualmotor::bench::RecordedTrial;

template <typename S>
const RecordedTrial<S>& trial(ForceAlgorithm a) {
  static std::map<int, std::unique_ptr<RecordedTrial<S>>> cache;
  auto& p = cache[static_cast<int>(a)];
  if (!p) {
    const auto s = dualmotor::bench::complete_trial(60.0, 1000.0, 10000.0, a);
    p = std::make_unique<RecordedTrial<S>>(
        dualmotor::bench::record_trial<S>(s, dualmotor::bench::lift_config_for<S>(s)));
  }
  return *p;
}

// The longest stretch of `mode` in the trial (callers require >= 200 steps).
inline std::pair<std::size_t, std::size_t> longest(const std::vector<Mode>& before, Mode mode) {
  std::size_t best = 0, best_len = 0, i = 0;
  while (i < before.size()) {
    if (before[i] != mode) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < before.size() && before[j] == mode) ++j;
    if (j - i > best_len) {
      best = i;
      best_len = j - i;
    }
    i = j;
  }
  return {best, best_len};
}

template <typename S>
void BM_LiftStep(benchmark::State& state, Mode mode, ForceAlgorithm algorithm, bool fault) {
  const RecordedTrial<S>& tr = trial<S>(algorithm);
  std::vector<Mode> before;
  before.reserve(tr.steps.size());
  for (const auto& s : tr.steps) before.push_back(s.mode_before);
  const auto [i0, len] = longest(before, fault ? Mode::kAssistance : mode);
  if (len < 200) {
    state.SkipWithError("the trial has no long stretch of this mode");
    return;
  }
  auto snap = std::make_unique<LiftController<S>>(tr.config);
  for (std::size_t k = 0; k < i0; ++k) snap->step(tr.steps[k].m, tr.steps[k].op, tr.dt);
  // Fault: the same inputs with a driver fault reported: the controller latches Fault on the
  // first step and then runs the safety check + safe command every period.
  std::vector<dualmotor::Measurements<S>> ms(len);
  std::vector<dualmotor::OperatorInput<S>> ops(len);
  for (std::size_t k = 0; k < len; ++k) {
    ms[k] = tr.steps[i0 + k].m;
    ops[k] = tr.steps[i0 + k].op;
    if (fault) ms[k].faults = dualmotor::kFaultEm2Driver;
  }
  if (fault) {
    snap->step(ms[0], ops[0], tr.dt);
    if (snap->status().mode != Mode::kFault) {
      state.SkipWithError("fault not latched");
      return;
    }
  }
  auto ctrl = std::make_unique<LiftController<S>>(*snap);
  const S dt = tr.dt;
  std::size_t k = 0, in_mode = 0, total = 0;
  const std::size_t a0 = dualmotor::bench::allocation_count();
  for (auto _ : state) {
    const dualmotor::Command<S> c = ctrl->step(ms[k], ops[k], dt);
    benchmark::DoNotOptimize(c);
    in_mode += ctrl->status().mode == mode;
    ++total;
    if (++k == len) {
      k = 0;
      *ctrl = *snap;
    }
  }
  dualmotor::bench::report_allocations(state, a0);
  state.counters["stretch_steps"] = static_cast<double>(len);
  state.counters["in_mode_fraction"] =
      total > 0 ? static_cast<double>(in_mode) / static_cast<double>(total) : 0.0;
}

struct LiftCase {
  const char* name;
  Mode mode;
  ForceAlgorithm algorithm;
  bool fault;
};
constexpr LiftCase kCases[] = {
    {"transfer", Mode::kTransfer, ForceAlgorithm::kDob, false},
    {"assistance_open_loop", Mode::kAssistance, ForceAlgorithm::kOpenLoop, false},
    {"assistance_friction_comp", Mode::kAssistance, ForceAlgorithm::kFrictionComp, false},
    {"assistance_friction_comp_offset", Mode::kAssistance, ForceAlgorithm::kFrictionCompOffset,
     false},
    {"assistance_pid", Mode::kAssistance, ForceAlgorithm::kPid, false},
    {"assistance_dob", Mode::kAssistance, ForceAlgorithm::kDob, false},
    {"assistance_friction_offset_dob", Mode::kAssistance, ForceAlgorithm::kFrictionOffsetDob,
     false},
    {"fall_arrest", Mode::kFallArrest, ForceAlgorithm::kDob, false},
    {"fall_recovery", Mode::kFallRecovery, ForceAlgorithm::kDob, false},
    {"fault", Mode::kFault, ForceAlgorithm::kDob, true},
};

// Registered by name (BENCHMARK_CAPTURE cannot take a template-id).
template <typename S>
bool register_cases(const char* scalar) {
  for (const LiftCase& c : kCases) {
    const std::string n = std::string("BM_LiftStep<") + scalar + ">/" + c.name;
    benchmark::RegisterBenchmark(n.c_str(), BM_LiftStep<S>, c.mode, c.algorithm, c.fault);
  }
  return true;
}
const bool kDouble = register_cases<double>("double");
const bool kFloat = register_cases<float>("float");

}  // namespace
