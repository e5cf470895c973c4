// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The STM32F405/407 board of the prototype (a proposal; see docs/firmware.md): clock tree to
/// 168 MHz from an 8 MHz crystal and the pin map of the ODrive UART, the ESCON PWM set value,
/// the brake servo, the HX711 load-cell amplifier, the two encoders and the enables.

#include <cstdint>

#include "periph.hpp"
#include "regs.hpp"
#include "systick_clock.hpp"

namespace dualmotor::fw::stm32 {

inline constexpr std::uint32_t kHseHz = 8000000;         ///< crystal [Hz]
inline constexpr std::uint32_t kCoreHz = 168000000;      ///< SYSCLK = HCLK [Hz]
inline constexpr std::uint32_t kApb1Hz = 42000000;       ///< APB1 (HCLK / 4) [Hz]
inline constexpr std::uint32_t kApb2Hz = 84000000;       ///< APB2 (HCLK / 2) [Hz]
inline constexpr std::uint32_t kApb1TimerHz = 84000000;  ///< TIM2-5 clock (2 x APB1) [Hz]

/// Sets the clock tree: HSE 8 MHz -> PLL (M 8, N 336, P 2, Q 7) -> 168 MHz SYSCLK, AHB /1,
/// APB1 /4, APB2 /2, flash 5 wait states with caches and prefetch. Every wait is bounded.
/// @return false when the crystal or the PLL did not start (the core stays on HSI 16 MHz).
bool clock_init() noexcept;

/// Pin map (proposal, LQFP64 and larger packages).
namespace pins {
inline constexpr Pin kOdriveTx{0, 2};     ///< PA2  USART2_TX (AF7) -> ODrive GPIO2 (RX)
inline constexpr Pin kOdriveRx{0, 3};     ///< PA3  USART2_RX (AF7) <- ODrive GPIO1 (TX)
inline constexpr Pin kHostTx{0, 9};       ///< PA9  USART1_TX (AF7): host link / console
inline constexpr Pin kHostRx{0, 10};      ///< PA10 USART1_RX (AF7)
inline constexpr Pin kEsconPwm{0, 6};     ///< PA6  TIM3_CH1 (AF2): ESCON set value (10-90 %)
inline constexpr Pin kServoPwm{1, 6};     ///< PB6  TIM4_CH1 (AF2): brake servo, 50 Hz pulses
inline constexpr Pin kEnc1A{0, 15};       ///< PA15 TIM2_CH1 (AF1): EM1 encoder A
inline constexpr Pin kEnc1B{1, 3};        ///< PB3  TIM2_CH2 (AF1): EM1 encoder B
inline constexpr Pin kEnc2A{0, 0};        ///< PA0  TIM5_CH1 (AF2): EM2 encoder A
inline constexpr Pin kEnc2B{0, 1};        ///< PA1  TIM5_CH2 (AF2): EM2 encoder B
inline constexpr Pin kEsconEnable{2, 0};  ///< PC0 ESCON digital input 2: enable
inline constexpr Pin kEsconReady{2, 1};   ///< PC1 ESCON digital output 3: ready (input here)
inline constexpr Pin kHxDout{1, 0};       ///< PB0 HX711 DOUT (input)
inline constexpr Pin kHxSck{1, 1};        ///< PB1 HX711 PD_SCK (output)
inline constexpr Pin kEstop{2, 13};       ///< PC13 emergency-stop loop (input, pull-up)
}  // namespace pins

/// The board's devices. Construct once (in main), after clock_init().
struct Board {
  /// Creates every device on `clock`.
  explicit Board(Clock& clock) noexcept
      : odrive(base::kUsart2, kApb1Hz, 115200, irq::kUsart2, pins::kOdriveTx, pins::kOdriveRx, 7,
               clock),
        host(base::kUsart1, kApb2Hz, 921600, irq::kUsart1, pins::kHostTx, pins::kHostRx, 7, clock),
        escon_pwm(base::kTim3, rcc::kApb1Tim3, kApb1TimerHz, 1, pins::kEsconPwm, 2),
        servo_pwm(base::kTim4, rcc::kApb1Tim4, kApb1TimerHz, 1, pins::kServoPwm, 2),
        enc1(base::kTim2, rcc::kApb1Tim2, pins::kEnc1A, pins::kEnc1B, 1, clock),
        enc2(base::kTim5, rcc::kApb1Tim5, pins::kEnc2A, pins::kEnc2B, 2, clock),
        escon_enable(pins::kEsconEnable, false),
        escon_ready(pins::kEsconReady, true),
        hx_dout(pins::kHxDout, false),
        hx_sck(pins::kHxSck, false),
        estop(pins::kEstop, true) {}

  Usart odrive;          ///< EM2's driver (ODrive ASCII protocol), 115200 Bd
  Usart host;            ///< host link (frames, docs/firmware.md), 921600 Bd
  TimerPwm escon_pwm;    ///< EM1's driver set value
  TimerPwm servo_pwm;    ///< brake servo
  TimerEncoder enc1;     ///< EM1 encoder
  TimerEncoder enc2;     ///< EM2 encoder
  GpioOut escon_enable;  ///< EM1 driver enable
  GpioIn escon_ready;    ///< EM1 driver ready
  GpioIn hx_dout;        ///< HX711 data
  GpioOut hx_sck;        ///< HX711 clock
  GpioIn estop;          ///< emergency stop (low = pressed)
};

/// The board instance for the interrupt handlers (set by main).
extern Board* g_board;

}  // namespace dualmotor::fw::stm32
