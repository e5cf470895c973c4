// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// A small seeded random generator for sensor noise, bit-identical on every platform.
///
/// `std::normal_distribution` is implementation-defined (different standard libraries give
/// different sequences), so the simulator uses its own: xoshiro256** seeded through splitmix64,
/// and Box-Muller for Gaussian samples.

#include <cmath>
#include <cstdint>

namespace dualmotor::sim {

/// Deterministic pseudo-random generator (xoshiro256**), allocation-free.
/// @ingroup sim
class NoiseRng {
 public:
  /// Seeds the four state words from `seed` with splitmix64 (any seed is valid, 0 included).
  explicit NoiseRng(std::uint64_t seed = 1) noexcept { reseed(seed); }

  /// Restarts the sequence from `seed`. @rt_safe
  void reseed(std::uint64_t seed) noexcept {
    std::uint64_t x = seed;
    for (auto& w : s_) {
      x += 0x9E3779B97F4A7C15ull;
      std::uint64_t z = x;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      w = z ^ (z >> 31);
    }
    has_spare_ = false;
    spare_ = 0.0;
  }

  /// Next 64 random bits. @rt_safe
  std::uint64_t next() noexcept {
    const std::uint64_t result = rotl(s_[1] * 5u, 7) * 9u;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  /// Uniform in (0, 1] (never 0, so that log() is finite). @rt_safe
  double uniform() noexcept {
    return (static_cast<double>(next() >> 11) + 1.0) * (1.0 / 9007199254740992.0);
  }

  /// Standard normal sample (mean 0, standard deviation 1), Box-Muller. @rt_safe
  double normal() noexcept {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = uniform();
    const double u2 = uniform();
    const double rad = std::sqrt(-2.0 * std::log(u1));
    const double ang = 6.283185307179586 * u2;
    spare_ = rad * std::sin(ang);
    has_spare_ = true;
    return rad * std::cos(ang);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4] = {0, 0, 0, 0};
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace dualmotor::sim
