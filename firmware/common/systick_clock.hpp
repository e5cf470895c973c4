// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// dualmotor::Clock on the Cortex-M SysTick timer: a 1 kHz interrupt counts milliseconds, the
/// 24-bit down-counter gives the fraction, together a wrapping 32-bit microsecond count that
/// TickExtender turns into a Tick. Also exposes the raw SysTick count (processor clock ticks),
/// which under QEMU's `-icount shift=0` is a deterministic instruction counter.

#include <cstdint>

#include "dualmotor/clock.hpp"
#include "dualmotor/core/time.hpp"

namespace dualmotor::fw {

/// The SysTick clock (one per core). Call start() once, with interrupts enabled afterwards;
/// SysTick_Handler must call on_tick(). now() must not be called with interrupts masked for
/// longer than 1 ms (the millisecond count would miss a wrap).
class SysTickClock final : public Clock {
 public:
  /// Starts SysTick on the processor clock `core_hz` [Hz] (a multiple of 1 MHz, <= 16.7 GHz
  /// / 1000) with a 1 ms period. `start_ms`: the millisecond count to start from (uptime tests:
  /// close to 4294967 ms the 32-bit microsecond count wraps within seconds); now() starts at 0.
  void start(std::uint32_t core_hz, std::uint32_t start_ms = 0) noexcept;
  /// The current time [us] since start().
  Tick now() noexcept override { return ext_.extend(raw_us()); }
  /// Busy-waits (wfi between SysTick interrupts) until now() >= `deadline`. Always true.
  bool sleep_until(Tick deadline) noexcept override;
  /// The wrapping 32-bit microsecond count (wraps every 71.6 min; never steps back while the
  /// millisecond interrupt is pending).
  std::uint32_t raw_us() noexcept;
  /// The wrapping 32-bit count of SysTick clock ticks since start() (processor clock).
  std::uint32_t counts() noexcept;
  /// SysTick clock ticks per microsecond.
  std::uint32_t ticks_per_us() const noexcept { return ticks_per_us_; }
  /// Called by SysTick_Handler.
  static void on_tick() noexcept { ms_ = ms_ + 1u; }

 private:
  static inline volatile std::uint32_t ms_ = 0;
  std::uint32_t reload_ = 0;
  std::uint32_t ticks_per_us_ = 1;
  std::uint32_t last_us_ = 0;
  std::uint32_t last_counts_ = 0;
  TickExtender ext_{};
};

}  // namespace dualmotor::fw
