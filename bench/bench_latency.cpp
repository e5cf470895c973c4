// SPDX-License-Identifier: MIT
// Latency distribution of the lift controller's full step (double and float) over the recorded
// 60 s complete trial (60 000 periods at 1 kHz, every mode, realistic varying inputs).
//
// Method: each benchmark iteration replays the whole recording through a fresh copy of the
// controller and times every step individually with the time-stamp counter: `lfence; rdtsc`
// before, `rdtscp; lfence` after (the fences keep the step's instructions inside the window).
// The TSC is invariant here (constant_tsc, nonstop_tsc) and is converted to ns with a rate
// calibrated against std::chrono::steady_clock over 50 ms. The timer's own cost (an empty
// window, median of 100 000) is measured and subtracted from every sample. Reported counters:
// median, p99, p99.9 and max per step [ns], the mean, the subtracted overhead, and as a
// cross-check the median of per-batch means (batches of 64 steps timed with steady_clock, which
// has no per-step overhead to subtract).
#include <benchmark/benchmark.h>
#include <x86intrin.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <vector>

#include "support/bench_alloc.hpp"
#include "support/trial.hpp"

namespace {

using dualmotor::ForceAlgorithm;
using dualmotor::LiftController;
using dualmotor::bench::RecordedTrial;

inline std::uint64_t tsc_begin() noexcept {
  _mm_lfence();
  return __rdtsc();
}
inline std::uint64_t tsc_end() noexcept {
  unsigned aux = 0;
  const std::uint64_t t = __rdtscp(&aux);
  _mm_lfence();
  return t;
}

// TSC ticks per nanosecond, calibrated once against steady_clock.
double tsc_per_ns() {
  static const double rate = [] {
    using clk = std::chrono::steady_clock;
    const auto t0 = clk::now();
    const std::uint64_t c0 = tsc_begin();
    while (clk::now() - t0 < std::chrono::milliseconds(50)) {
    }
    const auto t1 = clk::now();
    const std::uint64_t c1 = tsc_end();
    const double ns = std::chrono::duration<double, std::nano>(t1 - t0).count();
    return static_cast<double>(c1 - c0) / ns;
  }();
  return rate;
}

// Median cost of an empty timing window [ticks].
std::uint64_t timer_overhead() {
  static const std::uint64_t ov = [] {
    std::vector<std::uint64_t> d(100000);
    for (auto& x : d) {
      const std::uint64_t a = tsc_begin();
      const std::uint64_t b = tsc_end();
      x = b - a;
    }
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    return d[d.size() / 2];
  }();
  return ov;
}

template <typename S>
const RecordedTrial<S>& trial(ForceAlgorithm a = ForceAlgorithm::kDob) {
  static std::map<int, std::unique_ptr<RecordedTrial<S>>> cache;
  auto& p = cache[static_cast<int>(a)];
  if (!p) {
    const auto s = dualmotor::bench::complete_trial(60.0, 1000.0, 10000.0, a);
    p = std::make_unique<RecordedTrial<S>>(
        dualmotor::bench::record_trial<S>(s, dualmotor::bench::lift_config_for<S>(s)));
  }
  return *p;
}

double quantile(std::vector<double>& v, double q) {
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return v[i];
}

template <typename S>
void BM_LiftStepLatency(benchmark::State& state) {
  const RecordedTrial<S>& tr = trial<S>();
  const std::size_t n = tr.steps.size();
  const double per_ns = tsc_per_ns();
  const std::uint64_t ov = timer_overhead();
  std::vector<double> samples;
  samples.reserve(n * static_cast<std::size_t>(state.max_iterations));
  std::vector<std::uint64_t> ticks(n);
  std::vector<double> batch_means;
  constexpr std::size_t kBatch = 64;
  batch_means.reserve((n / kBatch + 1) * static_cast<std::size_t>(state.max_iterations));
  auto ctrl = std::make_unique<LiftController<S>>(tr.config);
  const std::size_t a0 = dualmotor::bench::allocation_count();
  std::size_t steps = 0;
  for (auto _ : state) {
    // Pass 1: every step timed individually.
    ctrl->reset();
    for (std::size_t k = 0; k < n; ++k) {
      const auto& st = tr.steps[k];
      const std::uint64_t a = tsc_begin();
      const dualmotor::Command<S> c = ctrl->step(st.m, st.op, tr.dt);
      const std::uint64_t b = tsc_end();
      benchmark::DoNotOptimize(c);
      ticks[k] = b - a;
    }
    // Pass 2: batches of kBatch steps timed with steady_clock.
    ctrl->reset();
    for (std::size_t k0 = 0; k0 + kBatch <= n; k0 += kBatch) {
      const auto t0 = std::chrono::steady_clock::now();
      for (std::size_t k = k0; k < k0 + kBatch; ++k) {
        const auto& st = tr.steps[k];
        const dualmotor::Command<S> c = ctrl->step(st.m, st.op, tr.dt);
        benchmark::DoNotOptimize(c);
      }
      const auto t1 = std::chrono::steady_clock::now();
      batch_means.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / kBatch);
    }
    steps += n;
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint64_t t = ticks[k] > ov ? ticks[k] - ov : 0;
      samples.push_back(static_cast<double>(t) / per_ns);
    }
  }
  // Allocations per controller step (both passes; the sample vectors were reserved ahead).
  const double allocs = static_cast<double>(dualmotor::bench::allocation_count() - a0);
  state.counters["allocs_per_iter"] = steps > 0 ? allocs / static_cast<double>(2 * steps) : 0.0;
  double sum = 0;
  for (double x : samples) sum += x;
  state.counters["steps"] = static_cast<double>(samples.size());
  state.counters["mean_ns"] = samples.empty() ? 0.0 : sum / static_cast<double>(samples.size());
  state.counters["median_ns"] = quantile(samples, 0.5);
  state.counters["p99_ns"] = quantile(samples, 0.99);
  state.counters["p99_9_ns"] = quantile(samples, 0.999);
  state.counters["max_ns"] = *std::max_element(samples.begin(), samples.end());
  state.counters["timer_overhead_ns"] = static_cast<double>(ov) / per_ns;
  state.counters["batch64_median_ns"] = quantile(batch_means, 0.5);
  state.counters["tsc_ghz"] = per_ns;
}
BENCHMARK(BM_LiftStepLatency<double>)->Iterations(10)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LiftStepLatency<float>)->Iterations(10)->Unit(benchmark::kMillisecond);

// One untimed-per-step pass over the whole recording, in a function of its own so that
// scripts/bench.sh can count its instructions with callgrind (--toggle-collect=*replay_pass*):
// instructions per step = Ir / steps (time per step = the iteration's time / steps_per_pass).
template <typename S>
__attribute__((noinline)) S replay_pass(LiftController<S>& ctrl, const RecordedTrial<S>& tr) {
  S acc = S(0);
  for (const auto& st : tr.steps) {
    const dualmotor::Command<S> c = ctrl.step(st.m, st.op, tr.dt);
    acc += c.em2_torque + c.em1_velocity + c.brake_angle;
  }
  return acc;
}

template <typename S>
void BM_LiftStepReplay(benchmark::State& state) {
  const RecordedTrial<S>& tr = trial<S>();
  auto ctrl = std::make_unique<LiftController<S>>(tr.config);
  const std::size_t a0 = dualmotor::bench::allocation_count();
  for (auto _ : state) {
    ctrl->reset();
    benchmark::DoNotOptimize(replay_pass(*ctrl, tr));
  }
  const double allocs = static_cast<double>(dualmotor::bench::allocation_count() - a0);
  const double steps =
      static_cast<double>(tr.steps.size()) * static_cast<double>(state.iterations());
  state.counters["allocs_per_iter"] = steps > 0 ? allocs / steps : 0.0;
  state.counters["steps_per_pass"] = static_cast<double>(tr.steps.size());
}
BENCHMARK(BM_LiftStepReplay<double>)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LiftStepReplay<float>)->Unit(benchmark::kMillisecond);

// The most expensive mode alone, for the instruction count of the worst case: Assistance with
// the combined controller (friction compensation with its tanh, EM1 offset, DOB), replayed
// from the controller as it was at the start of that stretch (--toggle-collect=*replay_range*).
template <typename S>
__attribute__((noinline)) S replay_range(LiftController<S>& ctrl, const RecordedTrial<S>& tr,
                                         std::size_t begin, std::size_t end) {
  S acc = S(0);
  for (std::size_t k = begin; k < end; ++k) {
    const auto& st = tr.steps[k];
    const dualmotor::Command<S> c = ctrl.step(st.m, st.op, tr.dt);
    acc += c.em2_torque + c.em1_velocity + c.brake_angle;
  }
  return acc;
}

template <typename S>
void BM_LiftStepReplayAssistCombo(benchmark::State& state) {
  const RecordedTrial<S>& tr = trial<S>(ForceAlgorithm::kFrictionOffsetDob);
  std::size_t len = 0;
  const std::size_t i0 = tr.segment(dualmotor::Mode::kAssistance, 200, len);
  if (len == 0) {
    state.SkipWithError("no assistance stretch");
    return;
  }
  auto snap = std::make_unique<LiftController<S>>(tr.config);
  for (std::size_t k = 0; k < i0; ++k) snap->step(tr.steps[k].m, tr.steps[k].op, tr.dt);
  auto ctrl = std::make_unique<LiftController<S>>(*snap);
  for (auto _ : state) {
    state.PauseTiming();
    *ctrl = *snap;
    state.ResumeTiming();
    benchmark::DoNotOptimize(replay_range(*ctrl, tr, i0, i0 + len));
  }
  state.counters["steps_per_pass"] = static_cast<double>(len);
}
BENCHMARK(BM_LiftStepReplayAssistCombo<double>)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LiftStepReplayAssistCombo<float>)->Unit(benchmark::kMillisecond);

}  // namespace
