// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Counts heap allocations made by the current thread (global operator new is replaced in
/// alloc_counter.cpp). Use `AllocationGuard` around code that must not allocate.

#include <cstddef>

namespace dualmotor::test {

/// Number of operator-new calls made by this thread since the program started.
std::size_t allocation_count() noexcept;

/// Records the allocation count at construction; `count()` is the number made since.
class AllocationGuard {
 public:
  AllocationGuard() noexcept : start_(allocation_count()) {}
  std::size_t count() const noexcept { return allocation_count() - start_; }

 private:
  std::size_t start_;
};

/// Runs `f()`, adds the allocations it made to `allocs`, and returns its result (Catch2's own
/// macros allocate, so the guard wraps only the call under test).
template <typename F>
auto counted(std::size_t& allocs, F&& f) {
  AllocationGuard g;
  auto r = f();
  allocs += g.count();
  return r;
}

}  // namespace dualmotor::test
