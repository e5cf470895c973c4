// SPDX-License-Identifier: MIT
// CLOCK_MONOTONIC clock with absolute-deadline sleeps.
#include "dualmotor/platform/linux/monotonic_clock.hpp"

#include <cerrno>
#include <ctime>

namespace dualmotor::platform {

Tick MonotonicClock::now() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<Tick>(ts.tv_sec) * kTicksPerSecond + static_cast<Tick>(ts.tv_nsec / 1000);
}

bool MonotonicClock::sleep_until(Tick deadline) noexcept {
  if (deadline <= now()) return true;
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline / kTicksPerSecond);
  ts.tv_nsec = static_cast<long>((deadline % kTicksPerSecond) * 1000);
  for (;;) {
    const int r = ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    if (r == 0) return true;
    if (r != EINTR) return false;
  }
}

}  // namespace dualmotor::platform
