// SPDX-License-Identifier: MIT
// The model core: one 2-DOF state derivative, kinematics, capabilities, validation.
#include <benchmark/benchmark.h>

#include <dualmotor/dualmotor.hpp>

#include "support/bench_alloc.hpp"

namespace {

template <typename S>
void BM_DynamicsDerivative(benchmark::State& state) {
  const auto p = dualmotor::prototype_params<S>();
  const dualmotor::Dynamics<S> dyn(p, S(1));
  typename dualmotor::Dynamics<S>::Vec2 q(S(0.1), S(2));
  dualmotor::DynamicsInput<S> in;
  in.tau2 = S(0.5);
  in.force = S(150);
  const std::size_t a0 = dualmotor::bench::allocation_count();
  for (auto _ : state) {
    benchmark::DoNotOptimize(q);
    const auto qd = dyn.derivative(q, in);
    q += S(1e-6) * qd;
    benchmark::DoNotOptimize(q);
  }
  dualmotor::bench::report_allocations(state, a0);
}
BENCHMARK(BM_DynamicsDerivative<double>);
BENCHMARK(BM_DynamicsDerivative<float>);

template <typename S>
void BM_Validate(benchmark::State& state) {
  const auto p = dualmotor::prototype_params<S>();
  const std::size_t a0 = dualmotor::bench::allocation_count();
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.validate().ok());
  }
  dualmotor::bench::report_allocations(state, a0);
}
BENCHMARK(BM_Validate<double>);

}  // namespace
