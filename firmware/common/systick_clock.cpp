// SPDX-License-Identifier: MIT
#include "systick_clock.hpp"

#include "cortex_m.hpp"

namespace dualmotor::fw {

void SysTickClock::start(std::uint32_t core_hz, std::uint32_t start_ms) noexcept {
  ticks_per_us_ = core_hz / 1000000u;
  if (ticks_per_us_ == 0u) ticks_per_us_ = 1u;
  reload_ = ticks_per_us_ * 1000u - 1u;
  cm4::reg(cm4::kSysTickCsr) = 0u;
  cm4::reg(cm4::kSysTickRvr) = reload_;
  cm4::reg(cm4::kSysTickCvr) = 0u;
  ms_ = start_ms;
  // SysTick at the lowest priority: the UART interrupts may preempt it.
  cm4::reg(cm4::kScbShpr3) = (cm4::reg(cm4::kScbShpr3) & 0x00FFFFFFu) | (0xF0u << 24);
  cm4::reg(cm4::kSysTickCsr) = cm4::kCsrEnable | cm4::kCsrTickInt | cm4::kCsrClkSource;
  last_us_ = start_ms * 1000u;  // modulo 2^32, like raw_us()
  last_counts_ = start_ms * (reload_ + 1u);
  ext_ = TickExtender(raw_us(), 0);
}

std::uint32_t SysTickClock::counts() noexcept {
  std::uint32_t m = 0;
  std::uint32_t v = 0;
  do {  // a SysTick interrupt between the reads changes ms_: read again
    m = ms_;
    v = cm4::reg(cm4::kSysTickCvr);
  } while (m != ms_);
  const std::uint32_t c = m * (reload_ + 1u) + (reload_ - v);
  if (c - last_counts_ > 0x80000000u) return last_counts_;  // late tick interrupt: see raw_us()
  last_counts_ = c;
  return c;
}

std::uint32_t SysTickClock::raw_us() noexcept {
  std::uint32_t m = 0;
  std::uint32_t v = 0;
  do {
    m = ms_;
    v = cm4::reg(cm4::kSysTickCvr);
  } while (m != ms_);
  const std::uint32_t us = m * 1000u + (reload_ - v) / ticks_per_us_;
  // The counter reloads before its interrupt counts the millisecond (the handler may be held off
  // by a higher-priority interrupt, and QEMU without -icount delivers it late). The sum then
  // steps back by up to 1 ms, which TickExtender would take for a 32-bit wrap (+71.6 min): hold
  // the last value until the interrupt catches up.
  if (us - last_us_ > 0x80000000u) return last_us_;
  last_us_ = us;
  return us;
}

bool SysTickClock::sleep_until(Tick deadline) noexcept {
  while (now() < deadline) {
    // Spin: wfi would wait up to 1 ms past the deadline.
  }
  return true;
}

}  // namespace dualmotor::fw
