// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The fixed-rate Linux control loop: `ControlLoop` over `MonotonicClock` (absolute
/// clock_nanosleep deadlines), SCHED_FIFO and mlockall when permitted (the report says what
/// was refused and why; an unprivileged run still works, with more jitter), overrun counting by
/// the loop, and jitter statistics collected by a LoopObserver:
///
///     LinuxLoopRunner::run(ctrl, n):  try_realtime() -> ControlLoop::start()
///       -> n x ControlLoop::period(ctrl, JitterObserver) -> LoopStats + JitterReport
///
/// Jitter here is the lateness of each period's start against its absolute deadline [us] and
/// the error of the measured period against the nominal one [us]. Nothing allocates per period.

#include <cstddef>
#include <cstdint>

#include "dualmotor/actuator.hpp"
#include "dualmotor/loop.hpp"
#include "dualmotor/platform/linux/monotonic_clock.hpp"
#include "dualmotor/platform/linux/realtime.hpp"

namespace dualmotor::platform {

/// Configuration of LinuxLoopRunner.
struct LinuxLoopConfig {
  LoopConfig loop;          ///< period [us] and overrun policy
  bool realtime = true;     ///< try SCHED_FIFO
  int priority = 80;        ///< SCHED_FIFO priority, 1..99
  bool lock_memory = true;  ///< try mlockall(MCL_CURRENT | MCL_FUTURE)
  Tick histogram_bin = 1;   ///< jitter histogram bin width [us]
};

/// min / median / p99 / max of one jitter quantity [us].
struct JitterSummary {
  std::uint64_t count = 0;  ///< samples
  Tick min = 0;             ///< smallest [us]
  Tick median = 0;          ///< median [us]
  Tick p99 = 0;             ///< 99th percentile [us]
  Tick max = 0;             ///< largest [us]
};

/// The summary of `s`.
template <std::size_t Bins>
JitterSummary summarize(const JitterStats<Bins>& s) noexcept {
  JitterSummary j;
  j.count = s.count();
  j.min = s.min();
  j.median = s.median();
  j.p99 = s.p99();
  j.max = s.max();
  return j;
}

/// What a run measured.
struct JitterReport {
  JitterSummary lateness;      ///< period start - its deadline [us]
  JitterSummary period_error;  ///< |measured period - nominal period| [us]
  RealtimeReport realtime;     ///< what try_realtime() was granted
  LoopStats loop;              ///< periods, overruns, missed periods, I/O errors
};

/// Writes a one-paragraph text of `r` into buf[0..size) (always NUL-terminated).
/// @return the characters written (without the NUL).
std::size_t format_report(const JitterReport& r, char* buf, std::size_t size) noexcept;

/// A LoopObserver that collects jitter statistics and forwards each record to `next`.
template <typename S = double>
class JitterObserver final : public LoopObserver<S> {
 public:
  /// Statistics for a loop of `period` [us]; histogram bins of `bin` [us].
  explicit JitterObserver(Tick period, Tick bin = 1, LoopObserver<S>* next = nullptr) noexcept
      : period_(period), lateness_(bin), period_error_(bin), next_(next) {}
  /// Adds the period's lateness and period error. @rt_safe
  void on_period(const PeriodRecord<S>& r, const Actuator<S>& a) noexcept override {
    lateness_.add(r.lateness);
    if (r.index > 0) {
      const Tick measured = to_ticks(r.dt);
      const Tick e = measured - period_;
      period_error_.add(e < 0 ? -e : e);
    }
    if (next_ != nullptr) next_->on_period(r, a);
  }
  /// Forgets everything.
  void reset() noexcept {
    lateness_.reset();
    period_error_.reset();
  }
  /// Lateness statistics [us].
  const JitterStats<>& lateness() const noexcept { return lateness_; }
  /// Period-error statistics [us].
  const JitterStats<>& period_error() const noexcept { return period_error_; }

 private:
  Tick period_;
  JitterStats<> lateness_;
  JitterStats<> period_error_;
  LoopObserver<S>* next_;
};

/// The fixed-rate loop on the Linux monotonic clock. Non-copyable; the actuator outlives it.
template <typename S = double>
class LinuxLoopRunner {
 public:
  /// Runs `actuator` with `cfg` (on `clock` when given: tests; else its own MonotonicClock).
  LinuxLoopRunner(Actuator<S>& actuator, const LinuxLoopConfig& cfg,
                  Clock* clock = nullptr) noexcept
      : cfg_(cfg),
        loop_(actuator, clock != nullptr ? *clock : mono_, cfg.loop),
        jitter_(loop_.config().period, cfg.histogram_bin) {}
  LinuxLoopRunner(const LinuxLoopRunner&) = delete;
  LinuxLoopRunner& operator=(const LinuxLoopRunner&) = delete;

  /// Asks for SCHED_FIFO and mlockall as configured (call once, before run()).
  const RealtimeReport& prepare() noexcept {
    if (cfg_.realtime || cfg_.lock_memory) {
      rt_ = try_realtime(cfg_.realtime ? cfg_.priority : 0, cfg_.lock_memory);
    }
    return rt_;
  }

  /// Runs `periods` periods of `ctrl` (see ControlLoop), forwarding each record to `observer`.
  /// @return the report. @rt_safe after prepare()
  template <typename Controller>
  const JitterReport& run(Controller& ctrl, long periods,
                          LoopObserver<S>* observer = nullptr) noexcept {
    jitter_.reset();
    Forward fwd(jitter_, observer);
    loop_.start();
    for (long k = 0; k < periods; ++k) loop_.period(ctrl, &fwd);
    report_.lateness = summarize(jitter_.lateness());
    report_.period_error = summarize(jitter_.period_error());
    report_.realtime = rt_;
    report_.loop = loop_.stats();
    return report_;
  }

  /// The last report.
  const JitterReport& report() const noexcept { return report_; }
  /// The loop.
  const ControlLoop<S>& loop() const noexcept { return loop_; }
  /// The jitter observer.
  const JitterObserver<S>& jitter() const noexcept { return jitter_; }

 private:
  struct Forward final : public LoopObserver<S> {
    Forward(JitterObserver<S>& j, LoopObserver<S>* n) noexcept : jit(j), next(n) {}
    void on_period(const PeriodRecord<S>& r, const Actuator<S>& a) noexcept override {
      jit.on_period(r, a);
      if (next != nullptr) next->on_period(r, a);
    }
    JitterObserver<S>& jit;
    LoopObserver<S>* next;
  };

  LinuxLoopConfig cfg_;
  MonotonicClock mono_;
  ControlLoop<S> loop_;
  JitterObserver<S> jitter_;
  RealtimeReport rt_{};
  JitterReport report_{};
};

}  // namespace dualmotor::platform
