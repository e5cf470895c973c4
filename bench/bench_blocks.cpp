// SPDX-License-Identifier: MIT
// Each control block's step, for double and float: filters, PID, the five force controllers and
// the combination, fall detection, brake law, fall arrest, FSM, safety monitor, weighing, servo
// estimate, the paper's friction model.
//
// Inputs vary from step to step: each benchmark cycles through 4096 pre-computed pseudo-random
// inputs in realistic ranges (fixed seed), so branch predictors and caches see a moving signal,
// not a constant. The control period is a constant 1 ms (as in the controller), so filters use
// their cached coefficients after the first step, as they do in service.
#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>
#include <dualmotor/control/brake.hpp>
#include <dualmotor/control/fall.hpp>
#include <dualmotor/control/filters.hpp>
#include <dualmotor/control/force_control.hpp>
#include <dualmotor/control/fsm.hpp>
#include <dualmotor/control/pid.hpp>
#include <dualmotor/control/safety.hpp>
#include <dualmotor/control/weighing.hpp>
#include <dualmotor/core/friction.hpp>
#include <string>
#include <utility>

#include "support/bench_alloc.hpp"

namespace {

namespace dm = dualmotor;
constexpr std::size_t kN = 4096;  // inputs per cycle (power of two)
constexpr std::size_t kMask = kN - 1;

// Deterministic uniform samples in [lo, hi).
template <typename S>
std::array<S, kN> uniform(S lo, S hi, std::uint64_t seed) {
  std::array<S, kN> a{};
  std::uint64_t x = seed * 0x9E3779B97F4A7C15ull + 1;
  for (auto& v : a) {
    x = x * 6364136223846793005ull + 1442695040888963407ull;
    const double u = static_cast<double>(x >> 11) * (1.0 / 9007199254740992.0);
    v = static_cast<S>(static_cast<double>(lo) + (static_cast<double>(hi - lo)) * u);
  }
  return a;
}

template <typename S>
void BM_LowPass1(benchmark::State& state) {
  dm::FirstOrderConfig<S> c;
  c.cutoff = S(2);
  dm::LowPass1<S> f(c);
  const auto x = uniform<S>(S(100), S(200), 1);
  std::size_t k = 0;
  const std::size_t a0 = dm::bench::allocation_count();
  for (auto _ : state) benchmark::DoNotOptimize(f.step(x[k++ & kMask], S(0.001)));
  dm::bench::report_allocations(state, a0);
}
BENCHMARK_TEMPLATE(BM_LowPass1, double);
BENCHMARK_TEMPLATE(BM_LowPass1, float);

template <typename S>
void BM_LowPass2(benchmark::State& state) {
  dm::SecondOrderConfig<S> c;
  c.cutoff = S(20);
  dm::LowPass2<S> f(c);
  const auto x = uniform<S>(S(-1), S(1), 2);
  std::size_t k = 0;
  const std::size_t a0 = dm::bench::allocation_count();
  for (auto _ : state) benchmark::DoNotOptimize(f.step(x[k++ & kMask], S(0.001)));
  dm::bench::report_allocations(state, a0);
}
BENCHMARK_TEMPLATE(BM_LowPass2, double);
BENCHMARK_TEMPLATE(BM_LowPass2, float);

template <typename S>
void BM_HighPass1(benchmark::State& state) {
  dm::HighPass1<S> f;
  const auto x = uniform<S>(S(-1), S(1), 3);
  std::size_t k = 0;
  const std::size_t a0 = dm::bench::allocation_count();
  for (auto _ : state) benchmark::DoNotOptimize(f.step(x[k++ & kMask], S(0.001)));
  dm::bench::report_allocations(state, a0);
}
BENCHMARK_TEMPLATE(BM_HighPass1, double);
BENCHMARK_TEMPLATE(BM_HighPass1, float);

template <typename S>
void BM_Derivative(benchmark::State& state) {
  dm::Derivative<S> f;
  const auto x = uniform<S>(S(-1), S(1), 4);
  std::size_t k = 0;
  const std::size_t a0 = dm::bench::allocation_count();
  for (auto _ : state) benchmark::DoNotOptimize(f.step(x[k++ & kMask], S(0.001)));
  dm::bench::report_allocations(state, a0);
}
BENCHMARK_TEMPLATE(BM_Derivative, double);
BENCHMARK_TEMPLATE(BM_Derivative, float);

template <typename S>
void BM_Pid(benchmark::State& state) {
  auto c = dm::ForceControlConfig<S>::default_pid();
  c.kd = S(0.01);
  dm::Pid<S> pid(c);
  const auto y = uniform<S>(S(130), S(170), 5);
  std::size_t k = 0;
  const std::size_t a0 = dm::bench::allocation_count();
  for (auto _ : state) {
    benchmark::DoNotOptimize(pid.step(S(150), y[k++ & kMask], S(0), S(0.001)));
  }
  dm::bench::report_allocations(state, a0);
}
BENCHMARK_TEMPLATE(BM_Pid, double);
BENCHMARK_TEMPLATE(BM_Pid, float);

template <typename S>
void BM_TanhFriction(benchmark::State& state) {
  const dm::TanhFriction<S> f;
  const auto w = uniform<S>(S(-30), S(30), 6);
  std::size_t k = 0;
  const std::size_t a0 = dm::bench::allocation_count();
  for (auto _ : state) benchmark::DoNotOptimize(f.torque(w[k++ & kMask], S(150)));
  dm::bench::report_allocations(state, a0);
}
BENCHMARK_TEMPLATE(BM_TanhFriction, double);
BENCHMARK_TEMPLATE(BM_TanhFriction, float);

// Force controller: load cell at 80 Hz seen by a 1 kHz loop (a fresh sample every 12-13 steps).
template <typename S>
void BM_ForceController(benchmark::State& state, dm::ForceAlgorithm a) {
  const auto p = dm::prototype_params<S>();
  dm::ForceController<S> fc(dm::ForceControlConfig<S>::preset(a, p), dm::Kinematics<S>(p));
  const auto f = uniform<S>(S(130), S(170), 7);
  const auto w2 = uniform<S>(S(-25), S(25), 8);
  const auto w1 = uniform<S>(S(-10), S(0), 9);
  std::size_t k = 0;
  const std::size_t a0 = dm::bench::allocation_count();
  for (auto _ : state) {
    const std::size_t i = k & kMask;
    dm::ForceControlInput<S> in;
    in.force_desired = S(150);
    in.force_measured = f[i];
    in.force_new = (k % 12) == 0;
    in.force_age = S(0.001) * static_cast<S>(k % 12);
    in.w1 = w1[i];
    in.w2 = w2[i];
    in.v0 = S(0.04) * (w1[i] / S(600) + w2[i] / S(18));
    benchmark::DoNotOptimize(fc.step(in, S(0.001)));
    ++k;
  }
  dm::bench::report_allocations(state, a0);
}
// Registered by name (BENCHMARK_CAPTURE cannot take a template-id).
template <typename S>
bool register_force_controllers(const char* scalar) {
  const std::pair<const char*, dm::ForceAlgorithm> algos[] = {
      {"open_loop", dm::ForceAlgorithm::kOpenLoop},
      {"friction_comp", dm::ForceAlgorithm::kFrictionComp},
      {"friction_comp_offset", dm::ForceAlgorithm::kFrictionCompOffset},
      {"pid", dm::ForceAlgorithm::kPid},
      {"dob", dm::ForceAlgorithm::kDob},
      {"friction_offset_dob", dm::ForceAlgorithm::kFrictionOffsetDob}};
  for (const auto& [name, a] : algos) {
    const std::string n = std::string("BM_ForceController<") + scalar + ">/" + name;
    benchmark::RegisterBenchmark(n.c_str(), BM_ForceController<S>, a);
  }
  return true;
}
const bool kFcDouble = register_force_controllers<double>("double");
const bool kFcFloat = register_force_controllers<float>("float");

template <typename S>
void BM_FallDetector(benchmark::State& state) {
  dm::FallDetector<S> d;
  // Speeds around the hold band and the threshold, never long enough below it to latch.
  const auto v = uniform<S>(S(-0.95), S(0.5), 10);
  std::size_t k = 0;
  const std::size_t a0 = dm::bench::allocation_count();
  for (auto _ : state) {
    const S v0 = v[k & kMask];
    benchmark::DoNotOptimize(
        d.step(v0, S(0.1), static_cast<dm::Tick>(1000 * (k & kMask)), S(0.001)));
    if (d.detected()) d.reset();
    ++k;
  }
  dm::bench::report_allocations(state, a0);
}
BENCHMARK_TEMPLATE(BM_FallDetector, double);
BENCHMARK_TEMPLATE(BM_FallDetector, float);

template <typename S>
void BM_BrakeLaw(benchmark::State& state) {
  const auto p = dm::prototype_params<S>();
  const dm::BrakeLaw<S> law(dm::BrakeLawConfig<S>{}, p);
  const auto m = uniform<S>(S(40), S(140), 11);
  std::size_t k = 0;
  const std::size_t a0 = dm::bench::allocation_count();
  for (auto _ : state) benchmark::DoNotOptimize(law.torque(m[k++ & kMask]));
  dm::bench::report_allocations(state, a0);
}
BENCHMARK_TEMPLATE(BM_BrakeLaw, double);
BENCHMARK_TEMPLATE(BM_BrakeLaw, float);

// Fall arrest in Braking (the phase with the most work): restarted every 256 steps.
template <typename S>
void BM_FallArrest(benchmark::State& state) {
  const auto p = dm::prototype_params<S>();
  const auto cal = dm::BrakeCalibration<S>::for_brake(p.brake);
  dm::FallArrest<S> fa(dm::FallArrestConfig<S>{}, p, cal);
  const auto v = uniform<S>(S(-0.9), S(-0.3), 12);
  const auto w2 = uniform<S>(S(-40), S(-5), 13);
  std::size_t k = 0;
  fa.start(S(-0.9), S(75), cal.angle_open);
  const std::size_t a0 = dm::bench::allocation_count();
  for (auto _ : state) {
    const std::size_t i = k & kMask;
    dm::FallArrestInput<S> in;
    in.v0 = v[i];
    in.w2 = w2[i];
    in.w1 = S(600) * (v[i] / S(0.04) - w2[i] / S(18));
    benchmark::DoNotOptimize(fa.step(in, S(0.001)));
    if ((++k & 255) == 0) fa.start(S(-0.9), S(75), cal.angle_open);
  }
  dm::bench::report_allocations(state, a0);
}
BENCHMARK_TEMPLATE(BM_FallArrest, double);
BENCHMARK_TEMPLATE(BM_FallArrest, float);

// FSM: an internal transition with a guard (SetUnloadingForce in Transfer), values in and out
// of range so that both the accept and the refuse paths run.
template <typename S>
void BM_Fsm(benchmark::State& state) {
  dm::ModeFsm<S> fsm(dm::FsmConfig<S>{}, dm::FsmLimits<S>::for_actuator(dm::prototype_params<S>()));
  const auto val = uniform<S>(S(-100), S(700), 14);
  std::size_t k = 0;
  const std::size_t a0 = dm::bench::allocation_count();
  for (auto _ : state) {
    dm::GuardInputs<S> g;
    g.value = val[k++ & kMask];
    g.strap_force = S(300);
    benchmark::DoNotOptimize(fsm.handle(dm::Event::kSetUnloadingForce, g));
  }
  dm::bench::report_allocations(state, a0);
}
BENCHMARK_TEMPLATE(BM_Fsm, double);
BENCHMARK_TEMPLATE(BM_Fsm, float);

template <typename S>
void BM_SafetyMonitor(benchmark::State& state) {
  const auto p = dm::prototype_params<S>();
  dm::SafetyMonitor<S> sm(dm::SafetyConfig<S>{}, p);
  const auto f = uniform<S>(S(100), S(800), 15);
  const auto w = uniform<S>(S(-300), S(300), 16);
  std::size_t k = 0;
  const std::size_t a0 = dm::bench::allocation_count();
  for (auto _ : state) {
    const std::size_t i = k & kMask;
    dm::Measurements<S> m;
    // Integer times (the monitor's clock checks only need them increasing); restarted with
    // reset() at each wrap.
    m.time = static_cast<dm::Tick>(1000 * (i + 1));
    m.encoder_stamp = m.time;
    m.force_stamp = m.time - 5000;
    m.w1 = w[i];
    m.w2 = w[(i + 7) & kMask] * S(0.1);
    m.theta1 = w[(i + 3) & kMask];
    m.theta2 = w[(i + 5) & kMask];
    m.force = f[i];
    benchmark::DoNotOptimize(sm.step(m, S(0.001)));
    if ((++k & kMask) == 0) sm.reset();
  }
  dm::bench::report_allocations(state, a0);
}
BENCHMARK_TEMPLATE(BM_SafetyMonitor, double);
BENCHMARK_TEMPLATE(BM_SafetyMonitor, float);

template <typename S>
void BM_Weighing(benchmark::State& state) {
  dm::Weighing<S> w;
  const auto f = uniform<S>(S(730), S(740), 17);
  const auto v = uniform<S>(S(-0.002), S(0.002), 18);
  std::size_t k = 0;
  const std::size_t a0 = dm::bench::allocation_count();
  for (auto _ : state) {
    const std::size_t i = k & kMask;
    benchmark::DoNotOptimize(w.step(v[i], f[i], (k % 12) == 0, S(0.001)));
    if ((++k & kMask) == 0) w.reset();
  }
  dm::bench::report_allocations(state, a0);
}
BENCHMARK_TEMPLATE(BM_Weighing, double);
BENCHMARK_TEMPLATE(BM_Weighing, float);

template <typename S>
void BM_ServoTracker(benchmark::State& state) {
  dm::ServoTracker<S> s(S(2.6), S(8.055));
  const auto a = uniform<S>(S(0.7), S(2.7), 19);
  std::size_t k = 0;
  const std::size_t a0 = dm::bench::allocation_count();
  for (auto _ : state) benchmark::DoNotOptimize(s.step(a[(k++ >> 6) & kMask], S(0.001)));
  dm::bench::report_allocations(state, a0);
}
BENCHMARK_TEMPLATE(BM_ServoTracker, double);
BENCHMARK_TEMPLATE(BM_ServoTracker, float);

}  // namespace
