// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The ARM CMSDK APB UART (mps2-an386 UART0 at 0x40004000, RX interrupt 0) as a
/// dualmotor::hw::ByteStream with deadlines on a dualmotor::Clock. Transmit is polled. Receive
/// is polled by default (the peripheral has a one-byte buffer, so a caller must read at least
/// once per byte time, 87 us at 115200 Bd, to lose nothing), or interrupt-driven into a
/// 256-byte ring when constructed with an RX interrupt number (the image's handler calls
/// on_rx_interrupt()); read() then sleeps in wfi until a byte or the deadline.

#include <cstddef>
#include <cstdint>

#include "dualmotor/clock.hpp"
#include "dualmotor/hw/transport.hpp"

namespace dualmotor::fw {

/// A polled CMSDK UART.
class CmsdkUart final : public hw::ByteStream {
 public:
  /// UART at `base`, clocked at `pclk_hz`, at `baud`; deadlines on `clock`.
  /// `rx_irq` >= 0: receive through that NVIC interrupt (see on_rx_interrupt()).
  CmsdkUart(std::uintptr_t base, std::uint32_t pclk_hz, std::uint32_t baud, Clock& clock,
            int rx_irq = -1) noexcept
      : base_(base), pclk_hz_(pclk_hz), baud_(baud), clock_(clock), rx_irq_(rx_irq) {}
  ~CmsdkUart() override { close(); }

  hw::Status open() noexcept override;
  void close() noexcept override;
  bool is_open() const noexcept override { return open_; }
  hw::Status write(const std::uint8_t* data, std::size_t n, Tick deadline,
                   std::size_t* written = nullptr) noexcept override;
  hw::Status read(std::uint8_t* data, std::size_t cap, std::size_t& got,
                  Tick deadline) noexcept override;
  void flush_input() noexcept override;
  /// The RX interrupt's work: moves the received bytes into the ring (call from the handler).
  void on_rx_interrupt() noexcept;
  /// Idle loops between two empty polls of the receiver (0: poll continuously). Under QEMU a
  /// continuous poll of the device registers starves the emulator's I/O thread, which delivers
  /// the received bytes; a short pause between polls makes the link several times faster.
  void set_idle_loops(std::uint32_t loops) noexcept { idle_loops_ = loops; }

 private:
  void idle() const noexcept;
  std::uintptr_t base_;
  std::uint32_t pclk_hz_;
  std::uint32_t baud_;
  Clock& clock_;
  bool open_ = false;
  std::uint32_t idle_loops_ = 0;
  int rx_irq_ = -1;
  static constexpr std::uint32_t kRing = 256;  // a power of two: the indices wrap freely
  std::uint8_t ring_[kRing] = {};
  volatile std::uint32_t head_ = 0;  // written by the interrupt
  volatile std::uint32_t tail_ = 0;  // written by read()
  volatile std::uint32_t lost_ = 0;  // bytes dropped on a full ring
};

}  // namespace dualmotor::fw
