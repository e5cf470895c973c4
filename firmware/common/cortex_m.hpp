// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Cortex-M4 core registers used by the firmware (SysTick, SCB), as volatile references.

#include <cstdint>

namespace dualmotor::fw::cm4 {

/// A memory-mapped 32-bit register at `addr`.
inline volatile std::uint32_t& reg(std::uintptr_t addr) noexcept {
  return *reinterpret_cast<volatile std::uint32_t*>(addr);
}

/// Reads the register at `addr` (for reads done only for their side effect).
inline std::uint32_t read_reg(std::uintptr_t addr) noexcept {
  return *reinterpret_cast<volatile std::uint32_t*>(addr);
}

inline constexpr std::uintptr_t kSysTickCsr = 0xE000E010u;  ///< SysTick control and status
inline constexpr std::uintptr_t kSysTickRvr = 0xE000E014u;  ///< SysTick reload value
inline constexpr std::uintptr_t kSysTickCvr = 0xE000E018u;  ///< SysTick current value
inline constexpr std::uintptr_t kScbIcsr = 0xE000ED04u;     ///< interrupt control and state
inline constexpr std::uintptr_t kScbVtor = 0xE000ED08u;     ///< vector table offset
inline constexpr std::uintptr_t kScbShpr3 = 0xE000ED20u;    ///< priorities of PendSV, SysTick
inline constexpr std::uintptr_t kNvicIser = 0xE000E100u;    ///< NVIC interrupt set-enable 0..
inline constexpr std::uintptr_t kNvicIpr = 0xE000E400u;     ///< NVIC priority bytes 0..

inline constexpr std::uint32_t kCsrEnable = 1u << 0;     ///< counter enabled
inline constexpr std::uint32_t kCsrTickInt = 1u << 1;    ///< interrupt at wrap
inline constexpr std::uint32_t kCsrClkSource = 1u << 2;  ///< processor clock (not the ref clock)

/// Enables interrupts (PRIMASK = 0).
inline void enable_irq() noexcept { asm volatile("cpsie i" ::: "memory"); }
/// Disables interrupts (PRIMASK = 1).
inline void disable_irq() noexcept { asm volatile("cpsid i" ::: "memory"); }
/// Waits for an interrupt.
inline void wfi() noexcept { asm volatile("wfi" ::: "memory"); }

/// Enables external interrupt `irq` in the NVIC at priority `prio` (0 = highest, 4 bits used).
inline void nvic_enable(unsigned irq, unsigned prio) noexcept {
  *reinterpret_cast<volatile std::uint8_t*>(kNvicIpr + irq) =
      static_cast<std::uint8_t>((prio & 0xFu) << 4);
  reg(kNvicIser + 4u * (irq / 32u)) = 1u << (irq % 32u);
}

}  // namespace dualmotor::fw::cm4
