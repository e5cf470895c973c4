// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The `Clock` seam: where a control loop gets its time and waits for its next period.
/// Implementations: sim::SimulatedClock (advances the simulated plant), the Linux monotonic
/// clock (platform layer, clock_nanosleep to absolute deadlines), and the microcontroller's tick
/// counter (firmware board layer, a wrapping 32-bit counter extended with TickExtender).

#include "dualmotor/core/time.hpp"

namespace dualmotor {

/// A monotonic clock with absolute-deadline sleeps. Non-copyable; calls never throw.
class Clock {
 public:
  Clock() = default;
  Clock(const Clock&) = delete;
  Clock& operator=(const Clock&) = delete;
  virtual ~Clock() = default;

  /// The current time [us]; never decreases.
  virtual Tick now() noexcept = 0;
  /// Waits until now() >= `deadline` (returns at once when it has passed). A simulated clock
  /// runs the plant up to `deadline` instead of waiting. @return false when the wait failed
  /// (interrupted, unsupported); the loop then counts an overrun.
  virtual bool sleep_until(Tick deadline) noexcept = 0;
};

/// A clock that only moves when told to (tests, lockstep processor-in-the-loop runs).
class ManualClock final : public Clock {
 public:
  /// Starts at `start` [us].
  explicit ManualClock(Tick start = 0) noexcept : now_(start) {}
  Tick now() noexcept override { return now_; }
  /// Jumps to `deadline` if it lies ahead.
  bool sleep_until(Tick deadline) noexcept override {
    if (deadline > now_) now_ = deadline;
    return true;
  }
  /// Moves the clock by `d` [us] (may be used to simulate overruns).
  void advance(Tick d) noexcept { now_ += d; }

 private:
  Tick now_;
};

}  // namespace dualmotor
