// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The one control loop: every period reads the actuator, steps a controller, writes the
/// command, tells an observer (the recorder), and sleeps to the next absolute deadline. The same
/// class runs the simulated lift (sim::SimulatedClock advances the plant in sleep_until()), the
/// Linux hardware loop (monotonic clock), identification, and the firmware (tick clock).
///
///     clock.now() -> actuator.read(m) -> controller.step(m, dt) -> actuator.write(c)
///       -> observer.on_period(record) -> clock.sleep_until(next deadline)
///
/// The observer runs before the sleep: a record is one instant (a simulator's truth is the
/// state at the time of the read, the same instant as the measurements and the command
/// computed from them).
///
/// The loop turns I/O failures and overruns into measurement fault bits (kFaultCommLost,
/// kFaultOverrun), so that the controller's own safety monitor takes the lift to the safe
/// state: the loop itself never decides a command.

#include <cstdint>

#include "dualmotor/actuator.hpp"
#include "dualmotor/clock.hpp"
#include "dualmotor/core/time.hpp"

namespace dualmotor {

/// Configuration of ControlLoop.
struct LoopConfig {
  Tick period = 4000;           ///< control period [us] (250 Hz), > 0
  int overrun_periods = 3;      ///< missed periods in a row that report kFaultOverrun [-], >= 1
  bool comm_lost_on_io = true;  ///< a failed read() or write() reports kFaultCommLost
};

/// Everything one period did, handed to the observer.
template <typename S = double>
struct PeriodRecord {
  long index = 0;                         ///< period number since start() [-]
  Tick start = 0;                         ///< clock time when the period began [us]
  Tick lateness = 0;                      ///< start - its deadline (>= 0) [us]
  int missed = 0;                         ///< whole periods skipped before this one [-]
  S dt = S(0);                            ///< period handed to the controller [s]
  Measurements<S> m{};                    ///< what the controller saw (faults added by the loop)
  Command<S> command{};                   ///< what was written
  IoStatus read_status = IoStatus::kOk;   ///< actuator read()
  IoStatus write_status = IoStatus::kOk;  ///< actuator write()
  LifecycleState state = LifecycleState::kActive;  ///< actuator state after the write
};

/// Receives each period's record (the recorder, jitter statistics, a PIL link).
template <typename S = double>
class LoopObserver {
 public:
  virtual ~LoopObserver() = default;
  /// Called after write(), before the sleep; `actuator` may be asked for truth(). @rt_safe
  virtual void on_period(const PeriodRecord<S>& record, const Actuator<S>& actuator) noexcept = 0;
};

/// Counters kept by ControlLoop.
struct LoopStats {
  long periods = 0;         ///< periods run [-]
  long overruns = 0;        ///< periods that started one or more periods late [-]
  long missed_periods = 0;  ///< periods skipped in total [-]
  long io_errors = 0;       ///< read() or write() results other than kOk [-]
  Tick max_lateness = 0;    ///< largest start - deadline [us]
};

/// The fixed-rate control loop over an Actuator and a Clock.
///
/// `Controller` is any type with `Command<S> step(const Measurements<S>&, S dt) noexcept`
/// (LiftTask adapts a LiftController and an operator input source). The period handed to it is
/// the measured time since the previous period start, as a small relative value (the nominal
/// period in the first one). Overruns: when a period starts `k >= 1` whole periods late, the
/// loop skips those deadlines (it never runs periods back to back to catch up), counts them,
/// and reports kFaultOverrun once `overrun_periods` were missed in a row.
template <typename S = double>
class ControlLoop {
 public:
  /// The loop over `actuator` and `clock` (both outlive the loop).
  ControlLoop(Actuator<S>& actuator, Clock& clock, const LoopConfig& cfg = LoopConfig{}) noexcept
      : act_(actuator), clock_(clock), cfg_(cfg) {
    if (cfg_.period <= 0) cfg_.period = 4000;
    if (cfg_.overrun_periods < 1) cfg_.overrun_periods = 1;
  }

  /// Starts a new run: the first deadline is now.
  void start() noexcept {
    started_ = true;
    deadline_ = clock_.now();
    last_start_ = deadline_ - cfg_.period;
    stats_ = LoopStats{};
    missed_run_ = 0;
  }

  /// Runs one period of `ctrl`, then sleeps to the next deadline. @rt_safe
  template <typename Controller>
  const PeriodRecord<S>& period(Controller& ctrl, LoopObserver<S>* observer = nullptr) noexcept {
    if (!started_) start();
    PeriodRecord<S>& r = rec_;
    r = PeriodRecord<S>{};
    const Tick now = clock_.now();
    Tick late = now - deadline_;
    if (late < 0) late = 0;
    const Tick missed = late / cfg_.period;
    if (missed > 0) {
      deadline_ += missed * cfg_.period;
      late -= missed * cfg_.period;
      ++stats_.overruns;
      stats_.missed_periods += static_cast<long>(missed);
      missed_run_ += static_cast<long>(missed);
    } else {
      missed_run_ = 0;
    }
    if (now - deadline_ > stats_.max_lateness) stats_.max_lateness = now - deadline_;
    r.index = stats_.periods;
    r.start = now;
    r.lateness = late;
    r.missed = static_cast<int>(missed);
    r.dt = stats_.periods == 0 ? to_seconds<S>(cfg_.period) : to_seconds<S>(now - last_start_);
    r.read_status = act_.read(r.m);
    if (r.read_status != IoStatus::kOk) {
      ++stats_.io_errors;
      if (cfg_.comm_lost_on_io) r.m.faults |= kFaultCommLost;
    }
    if (missed_run_ >= cfg_.overrun_periods) r.m.faults |= kFaultOverrun;
    r.command = ctrl.step(r.m, r.dt);
    r.write_status = act_.write(r.command);
    if (r.write_status != IoStatus::kOk) ++stats_.io_errors;
    r.state = act_.state();
    if (observer != nullptr) observer->on_period(r, act_);
    last_start_ = now;
    ++stats_.periods;
    deadline_ += cfg_.period;
    clock_.sleep_until(deadline_);
    return r;
  }

  /// The counters.
  const LoopStats& stats() const noexcept { return stats_; }
  /// The configuration.
  const LoopConfig& config() const noexcept { return cfg_; }
  /// The next deadline [us].
  Tick deadline() const noexcept { return deadline_; }
  /// The last period's record.
  const PeriodRecord<S>& last() const noexcept { return rec_; }
  /// The actuator.
  Actuator<S>& actuator() noexcept { return act_; }
  /// The clock.
  Clock& clock() noexcept { return clock_; }

 private:
  Actuator<S>& act_;
  Clock& clock_;
  LoopConfig cfg_;
  bool started_ = false;
  Tick deadline_ = 0;
  Tick last_start_ = 0;
  long missed_run_ = 0;
  LoopStats stats_{};
  PeriodRecord<S> rec_{};
};

}  // namespace dualmotor
