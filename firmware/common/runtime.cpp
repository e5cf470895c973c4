// SPDX-License-Identifier: MIT
// Run-time support without a heap. Classes with virtual destructors (Clock, ByteStream, ...)
// get a "deleting destructor" in their vtable that calls operator delete; no firmware object is
// ever created with new, so these are unreachable. Defining them here keeps libstdc++'s
// versions (which call free()) out of the image.
#include <cstddef>
#include <cstdint>

#include "fault.hpp"

void operator delete(void* /*p*/) noexcept {
  dualmotor::fw::fatal(dualmotor::fw::FatalCause::kHeap, 0);
}
void operator delete(void* /*p*/, std::size_t /*n*/) noexcept {
  dualmotor::fw::fatal(dualmotor::fw::FatalCause::kHeap, 0);
}

extern "C" {

/// Called by Reset_Handler if main() returns.
[[noreturn]] void dualmotor_fw_main_returned() noexcept {
  dualmotor::fw::fatal(dualmotor::fw::FatalCause::kMainReturned, 0);
}

/// Every exception without its own handler.
[[noreturn]] void Default_Handler() noexcept {
  std::uint32_t ipsr = 0;
  asm volatile("mrs %0, ipsr" : "=r"(ipsr));
  dualmotor::fw::fatal(dualmotor::fw::FatalCause::kException, ipsr & 0x1FFu);
}

/// The NMI: Default_Handler unless the image defines its own.
__attribute__((weak)) void NMI_Handler() noexcept { Default_Handler(); }
}
