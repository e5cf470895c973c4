// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// ARM semihosting (bkpt 0xAB) for test images run in QEMU or under a debugger: console output
/// and the exit status. Test-only: on a board without a debugger attached, `bkpt` faults.

#include <cstdint>

namespace dualmotor::fw::semihosting {

inline constexpr int kSysWrite0 = 0x04;        ///< write a NUL-terminated string
inline constexpr int kSysExitExtended = 0x20;  ///< exit with a status code
inline constexpr std::uint32_t kAdpStoppedApplicationExit = 0x20026u;  ///< exit reason

/// Issues semihosting operation `op` with argument block `arg`; returns r0.
inline int call(int op, const void* arg) noexcept {
  register int r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

/// Writes `s` to the host console.
inline void write(const char* s) noexcept { call(kSysWrite0, s); }

/// Ends the program: QEMU exits with status `code`.
[[noreturn]] inline void exit(int code) noexcept {
  const std::uint32_t block[2] = {kAdpStoppedApplicationExit, static_cast<std::uint32_t>(code)};
  call(kSysExitExtended, block);
  for (;;) {
  }
}

}  // namespace dualmotor::fw::semihosting
