// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// dualmotor::Clock on CLOCK_MONOTONIC: now() in microseconds, sleep_until() with
/// clock_nanosleep(TIMER_ABSTIME) retried on EINTR (absolute deadlines do not drift).

#include "dualmotor/clock.hpp"

namespace dualmotor::platform {

/// The Linux monotonic clock.
class MonotonicClock final : public Clock {
 public:
  MonotonicClock() noexcept = default;
  /// Microseconds since an unspecified origin (boot).
  Tick now() noexcept override;
  /// Sleeps until `deadline`; false when clock_nanosleep fails for another reason than EINTR.
  bool sleep_until(Tick deadline) noexcept override;
};

}  // namespace dualmotor::platform
