// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The firmware's last-resort hooks: every unexpected exception, a return from main() and a
/// call of operator delete end in fatal(), which each image defines (the QEMU test images exit
/// with a status through semihosting; the STM32F4 image disables the outputs and halts).

#include <cstdint>

namespace dualmotor::fw {

/// Why the firmware stopped.
enum class FatalCause : std::uint8_t {
  kException = 1,     ///< an exception without a handler (fault, unexpected interrupt)
  kMainReturned = 2,  ///< main() returned
  kHeap = 3,          ///< operator delete was called (no object is ever heap-allocated)
};

/// Stops the firmware. `detail`: the exception number (IPSR) for kException.
[[noreturn]] void fatal(FatalCause cause, std::uint32_t detail) noexcept;

}  // namespace dualmotor::fw
