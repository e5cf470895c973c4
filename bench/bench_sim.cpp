// SPDX-License-Identifier: MIT
// The simulator: one physics step, one control period of the simulated lift (read + write +
// 10 physics steps with sensor sampling), one closed-loop period (ScenarioRunner::step:
// controller + simulated lift + recorder), and the whole 60 s complete trial at 1 kHz control /
// 10 kHz physics with its real-time factor.
//
// The plant and the simulated lift are driven with the commands the controller gave in the
// recorded 60 s complete trial (support/trial.hpp), so they go through every regime (brake
// stuck and slipping, assistance, free fall, contact) as in service.
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>

#include "support/bench_alloc.hpp"
#include "support/trial.hpp"

namespace {

using dualmotor::ForceAlgorithm;
namespace sim = dualmotor::sim;

template <typename S>
const dualmotor::bench::RecordedTrial<S>& trial() {
  static const auto tr = [] {
    const auto s = dualmotor::bench::complete_trial(60.0, 1000.0, 10000.0, ForceAlgorithm::kDob);
    return std::make_unique<dualmotor::bench::RecordedTrial<S>>(
        dualmotor::bench::record_trial<S>(s, dualmotor::bench::lift_config_for<S>(s)));
  }();
  return *tr;
}

sim::PlantCommand plant_command(const dualmotor::Command<double>& c) {
  sim::PlantCommand p;
  p.em1_velocity_mode = c.em1_mode == dualmotor::Em1Mode::kVelocity;
  p.em1_velocity = c.em1_velocity;
  p.em1_torque = c.em1_torque;
  p.em2_torque = c.em2_torque;
  p.brake_angle = c.brake_angle;
  return p;
}

// One physics step, with the trial's recorded commands applied every 10 steps (1 kHz), over
// the whole trial (every mode); the plant restarts from its initial state at the end.
void BM_PlantStep(benchmark::State& state) {
  const auto& tr = trial<double>();
  const auto s = dualmotor::bench::complete_trial(60.0, 1000.0, 10000.0, ForceAlgorithm::kDob);
  const sim::Plant fresh(dualmotor::bench::sim_config_for(s).plant);
  auto p = std::make_unique<sim::Plant>(fresh);
  const std::size_t n = tr.commands.size();
  std::size_t k = 0, sub = 0;
  const std::size_t a0 = dualmotor::bench::allocation_count();
  for (auto _ : state) {
    if (sub == 0) p->set_command(plant_command(tr.commands[k]));
    p->step();
    benchmark::DoNotOptimize(p->w2());
    if (++sub == 10) {
      sub = 0;
      if (++k == n) {
        k = 0;
        *p = fresh;
      }
    }
  }
  dualmotor::bench::report_allocations(state, a0);
}
BENCHMARK(BM_PlantStep);

// One control period of the simulated lift without the controller: read(), write() of the
// recorded command, advance(1 ms) = 10 physics steps with sensor sampling.
template <typename S>
void BM_SimControlPeriod(benchmark::State& state) {
  const auto& tr = trial<S>();
  const auto s = dualmotor::bench::complete_trial(60.0, 1000.0, 10000.0, ForceAlgorithm::kDob);
  const auto sc = dualmotor::bench::sim_config_for(s);
  auto a = std::make_unique<sim::SimulatedActuator<S>>(sc);
  const std::size_t n = tr.commands.size();
  std::size_t k = 0, allocs = 0;
  for (auto _ : state) {
    const std::size_t a0 = dualmotor::bench::allocation_count();
    dualmotor::Measurements<S> m;
    a->read(m);
    benchmark::DoNotOptimize(m);
    a->write(tr.commands[k]);
    a->advance(tr.dt);
    allocs += dualmotor::bench::allocation_count() - a0;
    if (++k == n) {
      k = 0;
      state.PauseTiming();
      a = std::make_unique<sim::SimulatedActuator<S>>(sc);
      state.ResumeTiming();
    }
  }
  state.counters["allocs_per_iter"] =
      benchmark::Counter(static_cast<double>(allocs), benchmark::Counter::kAvgIterations);
  state.counters["physics_steps_per_iter"] = 10;
}
BENCHMARK_TEMPLATE(BM_SimControlPeriod, double);
BENCHMARK_TEMPLATE(BM_SimControlPeriod, float);

// ScenarioRunner::step over the whole trial (all modes), restarting when it ends.
template <typename S>
void BM_ClosedLoopPeriod(benchmark::State& state) {
  const auto s = dualmotor::bench::complete_trial(60.0, 1000.0, 10000.0, ForceAlgorithm::kDob);
  const auto sc = dualmotor::bench::sim_config_for(s);
  const auto lc = dualmotor::bench::lift_config_for<S>(s);
  auto r = std::make_unique<sim::ScenarioRunner<S>>(s, sc, lc);
  std::size_t allocs = 0;
  for (auto _ : state) {
    const std::size_t a0 = dualmotor::bench::allocation_count();
    if (!r->step()) {
      state.PauseTiming();
      r = std::make_unique<sim::ScenarioRunner<S>>(s, sc, lc);
      state.ResumeTiming();
    } else {
      allocs += dualmotor::bench::allocation_count() - a0;
    }
  }
  state.counters["allocs_per_iter"] =
      benchmark::Counter(static_cast<double>(allocs), benchmark::Counter::kAvgIterations);
}
BENCHMARK_TEMPLATE(BM_ClosedLoopPeriod, double);
BENCHMARK_TEMPLATE(BM_ClosedLoopPeriod, float);

// The whole 60 s complete trial, 1 kHz control / 10 kHz physics, closed loop with recording.
// The runner (and its 60 000-row recorder) is built outside the timed region.
template <typename S>
void BM_CompleteTrial60s(benchmark::State& state) {
  const auto s = dualmotor::bench::complete_trial(60.0, 1000.0, 10000.0, ForceAlgorithm::kDob);
  const auto sc = dualmotor::bench::sim_config_for(s);
  const auto lc = dualmotor::bench::lift_config_for<S>(s);
  double wall = 0.0;
  std::size_t allocs = 0;
  int final_mode = -1;
  for (auto _ : state) {
    state.PauseTiming();
    auto r = std::make_unique<sim::ScenarioRunner<S>>(s, sc, lc);
    state.ResumeTiming();
    const std::size_t a0 = dualmotor::bench::allocation_count();
    const auto t0 = std::chrono::steady_clock::now();
    r->run();
    const auto t1 = std::chrono::steady_clock::now();
    allocs += dualmotor::bench::allocation_count() - a0;
    wall += std::chrono::duration<double>(t1 - t0).count();
    final_mode = static_cast<int>(r->controller().status().mode);
    benchmark::DoNotOptimize(r->recorder().rows());
    state.PauseTiming();
    r.reset();
    state.ResumeTiming();
  }
  const double it = static_cast<double>(state.iterations());
  state.counters["real_time_factor"] = wall > 0.0 ? s.sim.duration * it / wall : 0.0;
  state.counters["simulated_s"] = s.sim.duration;
  state.counters["allocs_per_iter"] = it > 0 ? static_cast<double>(allocs) / it : 0.0;
  state.counters["final_mode"] = final_mode;
}
BENCHMARK_TEMPLATE(BM_CompleteTrial60s, double)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_TEMPLATE(BM_CompleteTrial60s, float)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
