// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Integer time. Every time stamp the controller compares or subtracts is a `Tick`: signed
/// 64-bit microseconds on the controller's monotonic clock (292,000 years before it wraps).
/// Only small relative values (periods, ages) reach the maths, converted with to_seconds().
///
/// Why: in `float`, an absolute time in seconds is already quantised at 1 ms after 2.3 h of
/// uptime, and stamp-equality checks fail after a few days; a lift runs for weeks. A
/// microcontroller's 32-bit microsecond counter wraps every 71.6 min: TickExtender turns it into
/// a Tick with wrap-safe differences.

#include <cstdint>
#include <limits>

namespace dualmotor {

/// A time stamp or a time difference [us].
using Tick = std::int64_t;

/// Ticks per second (the tick is one microsecond).
inline constexpr Tick kTicksPerSecond = 1000000;

/// "No sample yet": the stamp of a sensor that has not published anything.
inline constexpr Tick kNoStamp = std::numeric_limits<Tick>::min();

/// `a - b` [ticks], wrap-safe: computed modulo 2^64, so that hostile or corrupt stamps (a
/// missing kNoStamp, values near the ends of the range) never overflow; for any two stamps of a
/// sane clock it is the exact difference. @rt_safe
constexpr Tick tick_diff(Tick a, Tick b) noexcept {
  return static_cast<Tick>(static_cast<std::uint64_t>(a) - static_cast<std::uint64_t>(b));
}

/// A time difference `d` [ticks] in seconds, in the scalar type `S`. Exact for |d| < 2^24 us
/// (16.7 s) in float and 2^53 us in double: meant for periods and ages, never for absolute
/// times. @rt_safe
template <typename S>
constexpr S to_seconds(Tick d) noexcept {
  // Within +-2^31 us (35.8 min) through a 32-bit integer: the same value (both conversions
  // round the exact integer), one FPU instruction instead of a 64-bit library call on an MCU.
  // (The range test is one comparison: d fits when its low 32 bits, sign-extended, are d.)
  if (static_cast<Tick>(static_cast<std::int32_t>(d)) == d) {
    return static_cast<S>(static_cast<std::int32_t>(d)) / static_cast<S>(kTicksPerSecond);
  }
  return static_cast<S>(d) / static_cast<S>(kTicksPerSecond);
}

/// `s` seconds as ticks, rounded to the nearest microsecond; NaN maps to 0 (callers validate
/// durations before converting). Saturates at +-2^62 us in double, and at +-(2^31 - 1) us
/// (35.8 min) in float, whose 24-bit mantissa has no finer use for longer spans, so that the
/// firmware converts with the FPU's 32-bit instruction instead of a 64-bit helper. @rt_safe
template <typename S>
constexpr Tick to_ticks(S s) noexcept {
  const S us = s * static_cast<S>(kTicksPerSecond);
  if (!(us == us)) return 0;
  if (sizeof(S) < 8) {
    constexpr S lim32 = static_cast<S>(2147483520);  // the largest float below 2^31
    if (us >= lim32) return 2147483520;
    if (us <= -lim32) return -2147483520;
    return static_cast<Tick>(static_cast<std::int32_t>(us >= S(0) ? us + S(0.5) : us - S(0.5)));
  }
  constexpr S lim = static_cast<S>(Tick(1) << 62);
  if (us >= lim) return Tick(1) << 62;
  if (us <= -lim) return -(Tick(1) << 62);
  return static_cast<Tick>(us >= S(0) ? us + S(0.5) : us - S(0.5));
}

/// Extends a wrapping unsigned 32-bit microsecond counter (a microcontroller timer) into a
/// Tick. Each call must come less than 2^32 us (71.6 min) after the previous one; the
/// difference `raw - last` is taken modulo 2^32, so wraps are invisible to the caller.
class TickExtender {
 public:
  /// Starts at `raw` = `origin` ticks.
  explicit constexpr TickExtender(std::uint32_t raw = 0, Tick origin = 0) noexcept
      : last_raw_(raw), now_(origin) {}
  /// The Tick of counter value `raw` (newer than the previous call). @rt_safe
  constexpr Tick extend(std::uint32_t raw) noexcept {
    now_ += static_cast<Tick>(static_cast<std::uint32_t>(raw - last_raw_));
    last_raw_ = raw;
    return now_;
  }
  /// The Tick of an older counter value `raw` (a sensor stamp taken before the last extend()),
  /// at most 2^31 us in the past. @rt_safe
  constexpr Tick past(std::uint32_t raw) const noexcept {
    return now_ - static_cast<Tick>(static_cast<std::int32_t>(last_raw_ - raw));
  }
  /// The Tick of the last extend().
  constexpr Tick now() const noexcept { return now_; }

 private:
  std::uint32_t last_raw_;
  Tick now_;
};

}  // namespace dualmotor
