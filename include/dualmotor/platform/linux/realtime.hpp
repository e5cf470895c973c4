// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Real-time helpers for the host control loop: try SCHED_FIFO and mlockall and report what
/// was permitted (never fail hard: an unprivileged run still works, with more jitter), and a
/// fixed-size jitter statistics accumulator (min, median, p99, max from a histogram; no
/// allocation after construction).

#include <array>
#include <cstddef>
#include <cstdint>

#include "dualmotor/core/time.hpp"

namespace dualmotor::platform {

/// What try_realtime() managed to do.
struct RealtimeReport {
  bool fifo = false;       ///< SCHED_FIFO was granted
  int fifo_errno = 0;      ///< errno of the refusal (EPERM without CAP_SYS_NICE / rtprio)
  bool locked = false;     ///< mlockall(MCL_CURRENT | MCL_FUTURE) succeeded
  int lock_errno = 0;      ///< errno of the refusal (ENOMEM/EPERM with a low memlock limit)
  char message[160] = {};  ///< e.g. "SCHED_FIFO 80: refused (Operation not permitted); ..."
};

/// Tries SCHED_FIFO at `priority` (1..99) for the calling thread and, with `lock_memory`,
/// mlockall. Never fails hard; the report says what was permitted.
RealtimeReport try_realtime(int priority, bool lock_memory) noexcept;

/// Jitter statistics over a fixed histogram of `Bins` bins of `bin_width` [us] each, plus an
/// overflow bin; exact min and max. A quantile is the largest value the bin holding it can
/// contain, `(i + 1) * bin_width - 1` (exact for bin_width 1, conservative otherwise), capped
/// at max(). add() is real-time safe.
template <std::size_t Bins = 2000>
class JitterStats {
 public:
  /// Bins of `bin_width` [us] (>= 1) starting at 0.
  explicit JitterStats(Tick bin_width = 1) noexcept : width_(bin_width > 0 ? bin_width : 1) {}
  /// Adds one sample (a lateness or a period error) [us]; negative values count as 0.
  void add(Tick v) noexcept {
    if (count_ == 0 || v < min_) min_ = v;
    if (count_ == 0 || v > max_) max_ = v;
    ++count_;
    const Tick b = v < 0 ? 0 : v / width_;
    if (b >= static_cast<Tick>(Bins)) {
      ++overflow_;
    } else {
      ++bins_[static_cast<std::size_t>(b)];
    }
  }
  /// Forgets everything.
  void reset() noexcept {
    bins_.fill(0);
    overflow_ = 0;
    count_ = 0;
    min_ = 0;
    max_ = 0;
  }
  /// Samples added.
  std::uint64_t count() const noexcept { return count_; }
  /// Smallest sample (0 when empty).
  Tick min() const noexcept { return min_; }
  /// Largest sample (0 when empty).
  Tick max() const noexcept { return max_; }
  /// The q-quantile, q in [0, 1] (see the class comment; max() in the overflow bin).
  Tick quantile(double q) const noexcept {
    if (count_ == 0) return 0;
    const double target = q * static_cast<double>(count_);
    std::uint64_t need = static_cast<std::uint64_t>(target);
    if (static_cast<double>(need) < target || need == 0) ++need;
    std::uint64_t acc = 0;
    for (std::size_t i = 0; i < Bins; ++i) {
      acc += bins_[i];
      if (acc >= need) {
        const Tick edge = static_cast<Tick>(i + 1) * width_ - 1;
        return edge < max_ ? edge : max_;
      }
    }
    return max_;
  }
  /// Median.
  Tick median() const noexcept { return quantile(0.5); }
  /// 99th percentile.
  Tick p99() const noexcept { return quantile(0.99); }
  /// Samples beyond the histogram.
  std::uint64_t overflow() const noexcept { return overflow_; }

 private:
  Tick width_;
  std::array<std::uint64_t, Bins> bins_{};
  std::uint64_t overflow_ = 0;
  std::uint64_t count_ = 0;
  Tick min_ = 0;
  Tick max_ = 0;
};

}  // namespace dualmotor::platform
