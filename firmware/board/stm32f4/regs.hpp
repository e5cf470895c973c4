// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Minimal STM32F405/407 register map (from the reference manual RM0090), only what the board
/// layer uses. No vendor headers: base addresses, offsets and bit positions as constants.

#include <cstdint>

#include "cortex_m.hpp"

namespace dualmotor::fw::stm32 {

using cm4::reg;

/// Peripheral base addresses.
namespace base {
inline constexpr std::uintptr_t kTim2 = 0x40000000u;    ///< TIM2 (32-bit, APB1)
inline constexpr std::uintptr_t kTim3 = 0x40000400u;    ///< TIM3 (16-bit, APB1)
inline constexpr std::uintptr_t kTim4 = 0x40000800u;    ///< TIM4 (16-bit, APB1)
inline constexpr std::uintptr_t kTim5 = 0x40000C00u;    ///< TIM5 (32-bit, APB1)
inline constexpr std::uintptr_t kUsart2 = 0x40004400u;  ///< USART2 (APB1)
inline constexpr std::uintptr_t kPwr = 0x40007000u;     ///< power controller
inline constexpr std::uintptr_t kUsart1 = 0x40011000u;  ///< USART1 (APB2)
inline constexpr std::uintptr_t kGpioA = 0x40020000u;   ///< GPIOA; GPIOx = A + 0x400 * x
inline constexpr std::uintptr_t kRcc = 0x40023800u;     ///< reset and clock control
inline constexpr std::uintptr_t kFlash = 0x40023C00u;   ///< flash interface
}  // namespace base

/// GPIO port `p` (0 = A, 1 = B, ...).
constexpr std::uintptr_t gpio(unsigned p) noexcept { return base::kGpioA + 0x400u * p; }

/// RCC register offsets and bits.
namespace rcc {
inline constexpr std::uintptr_t kCr = 0x00;             ///< clock control
inline constexpr std::uintptr_t kPllCfgr = 0x04;        ///< PLL configuration
inline constexpr std::uintptr_t kCfgr = 0x08;           ///< clock configuration
inline constexpr std::uintptr_t kAhb1Enr = 0x30;        ///< AHB1 clock enables (GPIO)
inline constexpr std::uintptr_t kApb1Enr = 0x40;        ///< APB1 clock enables
inline constexpr std::uintptr_t kApb2Enr = 0x44;        ///< APB2 clock enables
inline constexpr std::uint32_t kHseOn = 1u << 16;       ///< CR: HSE on
inline constexpr std::uint32_t kHseRdy = 1u << 17;      ///< CR: HSE ready
inline constexpr std::uint32_t kPllOn = 1u << 24;       ///< CR: main PLL on
inline constexpr std::uint32_t kPllRdy = 1u << 25;      ///< CR: main PLL locked
inline constexpr std::uint32_t kApb1Tim2 = 1u << 0;     ///< APB1ENR: TIM2
inline constexpr std::uint32_t kApb1Tim3 = 1u << 1;     ///< APB1ENR: TIM3
inline constexpr std::uint32_t kApb1Tim4 = 1u << 2;     ///< APB1ENR: TIM4
inline constexpr std::uint32_t kApb1Tim5 = 1u << 3;     ///< APB1ENR: TIM5
inline constexpr std::uint32_t kApb1Usart2 = 1u << 17;  ///< APB1ENR: USART2
inline constexpr std::uint32_t kApb1Pwr = 1u << 28;     ///< APB1ENR: PWR
inline constexpr std::uint32_t kApb2Usart1 = 1u << 4;   ///< APB2ENR: USART1
}  // namespace rcc

/// GPIO register offsets.
namespace gpio_reg {
inline constexpr std::uintptr_t kModer = 0x00;    ///< mode (2 bits per pin)
inline constexpr std::uintptr_t kOtyper = 0x04;   ///< output type
inline constexpr std::uintptr_t kOspeedr = 0x08;  ///< output speed
inline constexpr std::uintptr_t kPupdr = 0x0C;    ///< pull-up / pull-down
inline constexpr std::uintptr_t kIdr = 0x10;      ///< input data
inline constexpr std::uintptr_t kBsrr = 0x18;     ///< bit set / reset
inline constexpr std::uintptr_t kAfrl = 0x20;     ///< alternate function, pins 0-7
inline constexpr std::uintptr_t kAfrh = 0x24;     ///< alternate function, pins 8-15
}  // namespace gpio_reg

/// USART register offsets and bits.
namespace usart {
inline constexpr std::uintptr_t kSr = 0x00;           ///< status
inline constexpr std::uintptr_t kDr = 0x04;           ///< data
inline constexpr std::uintptr_t kBrr = 0x08;          ///< baud rate
inline constexpr std::uintptr_t kCr1 = 0x0C;          ///< control 1
inline constexpr std::uint32_t kSrOre = 1u << 3;      ///< overrun
inline constexpr std::uint32_t kSrRxne = 1u << 5;     ///< receive register not empty
inline constexpr std::uint32_t kSrTxe = 1u << 7;      ///< transmit register empty
inline constexpr std::uint32_t kCr1Re = 1u << 2;      ///< receiver enable
inline constexpr std::uint32_t kCr1Te = 1u << 3;      ///< transmitter enable
inline constexpr std::uint32_t kCr1Rxneie = 1u << 5;  ///< RXNE interrupt enable
inline constexpr std::uint32_t kCr1Ue = 1u << 13;     ///< USART enable
}  // namespace usart

/// General-purpose timer (TIM2-TIM5) register offsets and bits.
namespace tim {
inline constexpr std::uintptr_t kCr1 = 0x00;        ///< control 1
inline constexpr std::uintptr_t kSmcr = 0x08;       ///< slave mode control (encoder mode)
inline constexpr std::uintptr_t kEgr = 0x14;        ///< event generation
inline constexpr std::uintptr_t kCcmr1 = 0x18;      ///< capture/compare mode, channels 1-2
inline constexpr std::uintptr_t kCcmr2 = 0x1C;      ///< capture/compare mode, channels 3-4
inline constexpr std::uintptr_t kCcer = 0x20;       ///< capture/compare enable
inline constexpr std::uintptr_t kCnt = 0x24;        ///< counter
inline constexpr std::uintptr_t kPsc = 0x28;        ///< prescaler
inline constexpr std::uintptr_t kArr = 0x2C;        ///< auto-reload
inline constexpr std::uintptr_t kCcr1 = 0x34;       ///< compare 1 (CCRn = kCcr1 + 4 (n - 1))
inline constexpr std::uint32_t kCr1Cen = 1u << 0;   ///< counter enable
inline constexpr std::uint32_t kCr1Arpe = 1u << 7;  ///< ARR preload
inline constexpr std::uint32_t kEgrUg = 1u << 0;    ///< update (load PSC/ARR)
}  // namespace tim

/// NVIC numbers of the interrupts used.
namespace irq {
inline constexpr unsigned kUsart1 = 37;  ///< USART1 global interrupt
inline constexpr unsigned kUsart2 = 38;  ///< USART2 global interrupt
inline constexpr unsigned kCount = 82;   ///< external interrupts of the STM32F405/407
}  // namespace irq

}  // namespace dualmotor::fw::stm32
