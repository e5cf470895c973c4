// SPDX-License-Identifier: MIT
// Text of a fixed-rate loop's jitter report.
#include "dualmotor/platform/linux/loop_runner.hpp"

#include <cstdio>

namespace dualmotor::platform {

std::size_t format_report(const JitterReport& r, char* buf, std::size_t size) noexcept {
  if (buf == nullptr || size == 0) return 0;
  const int n = std::snprintf(
      buf, size,
      "periods %ld, overruns %ld (missed %ld), io errors %ld; lateness min/median/p99/max "
      "%lld/%lld/%lld/%lld us; period error min/median/p99/max %lld/%lld/%lld/%lld us; %s",
      r.loop.periods, r.loop.overruns, r.loop.missed_periods, r.loop.io_errors,
      static_cast<long long>(r.lateness.min), static_cast<long long>(r.lateness.median),
      static_cast<long long>(r.lateness.p99), static_cast<long long>(r.lateness.max),
      static_cast<long long>(r.period_error.min), static_cast<long long>(r.period_error.median),
      static_cast<long long>(r.period_error.p99), static_cast<long long>(r.period_error.max),
      r.realtime.message[0] != '\0' ? r.realtime.message : "real-time not requested");
  if (n < 0) {
    buf[0] = '\0';
    return 0;
  }
  return static_cast<std::size_t>(n) < size ? static_cast<std::size_t>(n) : size - 1;
}

}  // namespace dualmotor::platform
