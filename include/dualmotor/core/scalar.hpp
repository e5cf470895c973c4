// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Scalar helpers shared by every block (templated on float or double).

#include <cmath>
#include <type_traits>

/// Marks a helper that a control step calls once per period as always inlined (GCC, Clang):
/// the step stays one function, as if written in place, whatever the compiler's size heuristics
/// decide for a large step. Plain `inline` with other compilers.
#if defined(__GNUC__) || defined(__clang__)
#define DUALMOTOR_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define DUALMOTOR_ALWAYS_INLINE inline
#endif

/// @defgroup core Model core
/// Parameters, kinematics, dynamics, friction: the physics of the dual-motor actuator.

namespace dualmotor {

/// Standard gravity [m/s^2].
template <typename S>
inline constexpr S kGravity = S(9.80665);

/// sign(x) with sign(0) = 0 (used for the brake torque, which vanishes when the disk is still).
/// @rt_safe
template <typename S>
constexpr S sign(S x) noexcept {
  return x > S(0) ? S(1) : (x < S(0) ? S(-1) : S(0));
}

/// Clamps `x` to [lo, hi]; a NaN input returns `lo` (never propagates NaN into a command).
/// @rt_safe
template <typename S>
constexpr S clamp(S x, S lo, S hi) noexcept {
  return x >= lo ? (x <= hi ? x : hi) : lo;
}

/// True when `x` is finite (no NaN, no infinity).
/// @rt_safe
template <typename S>
inline bool is_finite(S x) noexcept {
  return std::isfinite(x);
}

/// Scalar types the library is instantiated and tested with.
template <typename S>
inline constexpr bool kIsSupportedScalar = std::is_same_v<S, float> || std::is_same_v<S, double>;

}  // namespace dualmotor
