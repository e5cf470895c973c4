// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The Cortex-M vector table: initial stack pointer, the 15 system exceptions, then
/// the board's external interrupts. Each board's vectors.cpp defines the table in section
/// .isr_vector with its own interrupt handlers.

#include <cstddef>

extern "C" {
/// Top of the stack (linker script).
extern char _estack[];
/// Reset entry (startup.S).
void Reset_Handler();
/// Handler of every exception without its own (runtime.cpp).
void Default_Handler() noexcept;
/// SysTick interrupt (systick_handler in each image; calls SysTickClock::on_tick()).
void SysTick_Handler() noexcept;
/// Non-maskable interrupt (a watchdog's first expiry on mps2-an386): Default_Handler unless
/// the image defines it (runtime.cpp, weak).
void NMI_Handler() noexcept;
}

namespace dualmotor::fw {

/// One vector table entry.
using Vector = void (*)();

/// Number of system entries (stack pointer, reset, 14 exceptions) before the first IRQ.
inline constexpr std::size_t kSystemVectors = 16;

}  // namespace dualmotor::fw

/// The system part of a vector table (each board's vectors.cpp continues with its IRQs).
#define DUALMOTOR_FW_SYSTEM_VECTORS                                                                \
  reinterpret_cast<::dualmotor::fw::Vector>(_estack), Reset_Handler, NMI_Handler, Default_Handler, \
      Default_Handler, Default_Handler, Default_Handler, nullptr, nullptr, nullptr, nullptr,       \
      Default_Handler, Default_Handler, nullptr, Default_Handler, SysTick_Handler
