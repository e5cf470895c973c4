// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The ARM CMSDK APB UART (mps2-an386 UART0 at 0x40004000) as a dualmotor::hw::ByteStream:
/// polled, with deadlines on a dualmotor::Clock. The peripheral has a one-byte receive buffer,
/// so a caller must read at least once per byte time (87 us at 115200 Bd) to lose nothing.

#include <cstddef>
#include <cstdint>

#include "dualmotor/clock.hpp"
#include "dualmotor/hw/transport.hpp"

namespace dualmotor::fw {

/// A polled CMSDK UART.
class CmsdkUart final : public hw::ByteStream {
 public:
  /// UART at `base`, clocked at `pclk_hz`, at `baud`; deadlines on `clock`.
  CmsdkUart(std::uintptr_t base, std::uint32_t pclk_hz, std::uint32_t baud, Clock& clock) noexcept
      : base_(base), pclk_hz_(pclk_hz), baud_(baud), clock_(clock) {}
  ~CmsdkUart() override { close(); }

  hw::Status open() noexcept override;
  void close() noexcept override;
  bool is_open() const noexcept override { return open_; }
  hw::Status write(const std::uint8_t* data, std::size_t n, Tick deadline,
                   std::size_t* written = nullptr) noexcept override;
  hw::Status read(std::uint8_t* data, std::size_t cap, std::size_t& got,
                  Tick deadline) noexcept override;
  void flush_input() noexcept override;

 private:
  std::uintptr_t base_;
  std::uint32_t pclk_hz_;
  std::uint32_t baud_;
  Clock& clock_;
  bool open_ = false;
};

}  // namespace dualmotor::fw
