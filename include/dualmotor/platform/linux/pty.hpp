// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// A pseudo-terminal pair (openpty) with raw mode on both sides: the "device" end of the
/// virtual prototype and a loopback for serial tests. The slave's path can be opened by
/// PosixSerial like a real port; the master's descriptor is handed over via SerialConfig::fd.

#include "dualmotor/hw/transport.hpp"

namespace dualmotor::platform {

/// A pty pair. Non-copyable; closes both ends on destruction.
class PtyPair {
 public:
  PtyPair() noexcept = default;
  PtyPair(const PtyPair&) = delete;
  PtyPair& operator=(const PtyPair&) = delete;
  ~PtyPair() { close(); }

  /// Opens the pair, sets raw mode on both ends and O_NONBLOCK on the master.
  hw::Status open() noexcept;
  /// Closes both ends (idempotent).
  void close() noexcept;
  /// Master descriptor (-1 when closed).
  int master() const noexcept { return master_; }
  /// Slave descriptor (-1 when closed).
  int slave() const noexcept { return slave_; }
  /// Slave device path ("" when closed).
  const char* slave_path() const noexcept { return path_; }

 private:
  int master_ = -1;
  int slave_ = -1;
  char path_[64] = {};
};

}  // namespace dualmotor::platform
