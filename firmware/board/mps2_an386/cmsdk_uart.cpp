// SPDX-License-Identifier: MIT
#include "cmsdk_uart.hpp"

#include "cortex_m.hpp"

namespace dualmotor::fw {
namespace {

constexpr std::uintptr_t kData = 0x00;      // data
constexpr std::uintptr_t kState = 0x04;     // bit 0 TX buffer full, bit 1 RX buffer full
constexpr std::uintptr_t kCtrl = 0x08;      // bit 0 TX enable, bit 1 RX enable
constexpr std::uintptr_t kIntClear = 0x0C;  // write 1s to clear interrupts / overruns
constexpr std::uintptr_t kBaudDiv = 0x10;   // pclk / baud, >= 16
constexpr std::uint32_t kTxFull = 1u << 0;
constexpr std::uint32_t kRxFull = 1u << 1;
constexpr std::uint32_t kRxOverrun = 1u << 3;
constexpr std::uint32_t kCtrlRxInt = 1u << 3;  // CTRL: RX interrupt enable
constexpr std::uint32_t kIntRx = 1u << 1;      // INTSTATUS / INTCLEAR: RX interrupt

}  // namespace

hw::Status CmsdkUart::open() noexcept {
  if (baud_ == 0u || pclk_hz_ / baud_ < 16u) {
    return hw::Status::failure(hw::Code::kInvalidArgument, "cmsdk_uart: baud must be <= pclk/16");
  }
  cm4::reg(base_ + kCtrl) = 0u;
  cm4::reg(base_ + kBaudDiv) = pclk_hz_ / baud_;
  cm4::reg(base_ + kIntClear) = 0xFu;
  cm4::reg(base_ + kCtrl) = 0x3u | (rx_irq_ >= 0 ? kCtrlRxInt : 0u);
  open_ = true;
  if (rx_irq_ >= 0) cm4::nvic_enable(static_cast<unsigned>(rx_irq_), 0x4u);
  return hw::Status::success();
}

void CmsdkUart::close() noexcept {
  if (!open_) return;
  cm4::reg(base_ + kCtrl) = 0u;
  open_ = false;
}

hw::Status CmsdkUart::write(const std::uint8_t* data, std::size_t n, Tick deadline,
                            std::size_t* written) noexcept {
  std::size_t i = 0;
  hw::Status st = hw::Status::success();
  if (!open_) {
    st = hw::Status::failure(hw::Code::kNotOpen, "cmsdk_uart: write on a closed port");
  } else {
    while (i < n) {
      if ((cm4::reg(base_ + kState) & kTxFull) == 0u) {
        cm4::reg(base_ + kData) = data[i++];
      } else if (clock_.now() >= deadline) {
        st = hw::Status::failure(hw::Code::kTimeout, "cmsdk_uart: transmitter busy past deadline");
        break;
      }
    }
  }
  if (written != nullptr) *written = i;
  return st;
}

hw::Status CmsdkUart::read(std::uint8_t* data, std::size_t cap, std::size_t& got,
                           Tick deadline) noexcept {
  got = 0;
  if (!open_) return hw::Status::failure(hw::Code::kNotOpen, "cmsdk_uart: read on a closed port");
  if (rx_irq_ >= 0) {
    for (;;) {
      while (got < cap && tail_ != head_) {
        asm volatile("" ::: "memory");  // read the byte after seeing head_ move
        data[got++] = ring_[tail_ % kRing];
        tail_ = tail_ + 1u;
      }
      if (got > 0u || cap == 0u || clock_.now() >= deadline) break;
      cm4::disable_irq();  // wfi wakes on a pending interrupt even with PRIMASK set
      if (tail_ == head_) cm4::wfi();
      cm4::enable_irq();
    }
    if (lost_ != 0u) {
      lost_ = 0u;
      return hw::Status::failure(hw::Code::kOverflow, "cmsdk_uart: receive ring overflow");
    }
    return hw::Status::success();
  }
  bool overrun = false;
  for (;;) {
    const std::uint32_t state = cm4::reg(base_ + kState);
    if ((state & kRxOverrun) != 0u) {
      overrun = true;
      cm4::reg(base_ + kState) = kRxOverrun;  // write 1 to clear
    }
    if ((state & kRxFull) != 0u && got < cap) {
      data[got++] = static_cast<std::uint8_t>(cm4::reg(base_ + kData) & 0xFFu);
      continue;  // take whatever else arrived meanwhile
    }
    if (got > 0u || got == cap || clock_.now() >= deadline) break;
    idle();
  }
  if (overrun) return hw::Status::failure(hw::Code::kOverflow, "cmsdk_uart: receive overrun");
  return hw::Status::success();
}

void CmsdkUart::on_rx_interrupt() noexcept {
  cm4::reg(base_ + kIntClear) = kIntRx;  // first: a byte arriving from here on interrupts again
  while ((cm4::reg(base_ + kState) & kRxFull) != 0u) {
    const auto b = static_cast<std::uint8_t>(cm4::reg(base_ + kData) & 0xFFu);
    if (head_ - tail_ < kRing) {
      ring_[head_ % kRing] = b;
      head_ = head_ + 1u;
    } else {
      lost_ = lost_ + 1u;
    }
  }
}

void CmsdkUart::idle() const noexcept {
  for (std::uint32_t i = idle_loops_; i > 0u; --i) {
    asm volatile("" ::: "memory");
  }
}

void CmsdkUart::flush_input() noexcept {
  tail_ = head_;
  while ((cm4::reg(base_ + kState) & kRxFull) != 0u) (void)cm4::read_reg(base_ + kData);
  cm4::reg(base_ + kState) = kRxOverrun;
}

}  // namespace dualmotor::fw
