// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// A termios serial port as a hw::ByteStream: raw mode (cfmakeraw), 8N1, no flow control,
/// 115200..921600 baud, non-blocking descriptor with poll() deadlines taken from a Clock.
/// Every failure is a Status with the errno text. Host only (POSIX).

#include <cstddef>
#include <cstdint>

#include "dualmotor/clock.hpp"
#include "dualmotor/hw/transport.hpp"

namespace dualmotor::platform {

/// Serial port configuration.
struct SerialConfig {
  const char* path = nullptr;   ///< device, e.g. "/dev/ttyACM0" (ignored when fd >= 0)
  std::uint32_t baud = 115200;  ///< 115200, 230400, 460800, 500000, 576000 or 921600
  int fd = -1;                  ///< use this open descriptor instead (not owned, not closed)
};

/// True when `baud` is one of the supported rates.
bool serial_baud_supported(std::uint32_t baud) noexcept;

/// A serial port. Non-copyable; closes on destruction.
class PosixSerial final : public hw::ByteStream {
 public:
  /// Uses `clock` (not owned) for deadlines.
  PosixSerial(const SerialConfig& cfg, Clock& clock) noexcept;
  ~PosixSerial() override;

  /// Opens and configures the port; refuses unsupported baud rates with a message.
  hw::Status open() noexcept override;
  void close() noexcept override;
  bool is_open() const noexcept override { return fd_ >= 0; }
  hw::Status write(const std::uint8_t* data, std::size_t n, Tick deadline,
                   std::size_t* written = nullptr) noexcept override;
  hw::Status read(std::uint8_t* data, std::size_t cap, std::size_t& got,
                  Tick deadline) noexcept override;
  void flush_input() noexcept override;
  /// The descriptor (-1 when closed).
  int fd() const noexcept { return fd_; }

 private:
  SerialConfig cfg_;
  Clock& clock_;
  int fd_ = -1;
  bool owned_ = false;
};

}  // namespace dualmotor::platform
