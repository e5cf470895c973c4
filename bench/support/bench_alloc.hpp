// SPDX-License-Identifier: MIT
#pragma once
// Allocation counting for benchmarks: global operator new is replaced in bench_alloc.cpp, and
// `report_allocations` turns the count made inside the timed loop into a per-iteration counter.
#include <benchmark/benchmark.h>

#include <cstddef>

namespace dualmotor::bench {

/// operator-new calls made by this thread since the program started.
std::size_t allocation_count() noexcept;

/// Sets the "allocs_per_iter" counter from the count at the start of the timed loop.
inline void report_allocations(benchmark::State& state, std::size_t start) {
  const double n = static_cast<double>(allocation_count() - start);
  state.counters["allocs_per_iter"] = benchmark::Counter(n, benchmark::Counter::kAvgIterations);
}

}  // namespace dualmotor::bench
