// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Seeded random helpers for property tests. The case count can be raised with the
/// environment variable DUALMOTOR_TEST_CASES (CI's stress run does).

#include <cstdlib>
#include <random>

namespace dualmotor::test {

/// Number of random cases per property: `base`, or DUALMOTOR_TEST_CASES when set.
inline int random_cases(int base = 500) {
  if (const char* env = std::getenv("DUALMOTOR_TEST_CASES")) {
    const int n = std::atoi(env);
    if (n > 0) return n;
  }
  return base;
}

/// Deterministic generator with a fixed default seed.
class Rng {
 public:
  explicit Rng(unsigned seed = 20261214u) : gen_(seed) {}
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(gen_);
  }
  double normal(double mean = 0.0, double sd = 1.0) {
    return std::normal_distribution<double>(mean, sd)(gen_);
  }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(gen_); }
  std::mt19937& engine() { return gen_; }

 private:
  std::mt19937 gen_;
};

}  // namespace dualmotor::test
