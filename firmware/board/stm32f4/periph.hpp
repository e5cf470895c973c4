// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// STM32F4 register-level implementations of the dualmotor::hw transport interfaces: GPIO
/// (DigitalOut/DigitalIn), USART (ByteStream: interrupt-driven receive ring buffer, polled
/// transmit, deadlines on a dualmotor::Clock), timer PWM (PwmOut) and timer encoder mode
/// (QuadratureCounter on the 32-bit TIM2/TIM5). Not run in QEMU (see docs/firmware.md).

#include <array>
#include <cstddef>
#include <cstdint>

#include "dualmotor/clock.hpp"
#include "dualmotor/hw/transport.hpp"

namespace dualmotor::fw::stm32 {

/// A pin: port (0 = A, 1 = B, ...) and number 0-15.
struct Pin {
  std::uint8_t port = 0;  ///< GPIO port index
  std::uint8_t pin = 0;   ///< pin number
};

/// Enables the port's clock and makes `p` an alternate-function pin `af` (push-pull, fast).
void pin_alternate(Pin p, unsigned af) noexcept;

/// A push-pull output.
class GpioOut final : public hw::DigitalOut {
 public:
  /// Configures `p` as an output at level `initial`.
  GpioOut(Pin p, bool initial) noexcept;
  hw::Status set(bool high) noexcept override;

 private:
  Pin p_;
};

/// An input with an optional pull-up.
class GpioIn final : public hw::DigitalIn {
 public:
  /// Configures `p` as an input (pull-up when `pull_up`).
  GpioIn(Pin p, bool pull_up) noexcept;
  hw::Status get(bool& high) noexcept override;

 private:
  Pin p_;
};

/// A USART as a byte stream: 8N1, receive into a 256-byte ring buffer from the RXNE
/// interrupt (the board's IRQ handler calls on_irq()), transmit polled with a deadline.
class Usart final : public hw::ByteStream {
 public:
  /// USART at `base` with peripheral clock `pclk_hz`, `baud`, NVIC number `irq`, pins `tx`,
  /// `rx` (alternate function `af`); deadlines on `clock`.
  Usart(std::uintptr_t base, std::uint32_t pclk_hz, std::uint32_t baud, unsigned irq, Pin tx,
        Pin rx, unsigned af, Clock& clock) noexcept
      : base_(base),
        pclk_hz_(pclk_hz),
        baud_(baud),
        irq_(irq),
        tx_(tx),
        rx_(rx),
        af_(af),
        clock_(clock) {}
  ~Usart() override { close(); }

  hw::Status open() noexcept override;
  void close() noexcept override;
  bool is_open() const noexcept override { return open_; }
  hw::Status write(const std::uint8_t* data, std::size_t n, Tick deadline,
                   std::size_t* written = nullptr) noexcept override;
  hw::Status read(std::uint8_t* data, std::size_t cap, std::size_t& got,
                  Tick deadline) noexcept override;
  void flush_input() noexcept override;
  /// The receive interrupt: moves the received byte into the ring buffer.
  void on_irq() noexcept;

 private:
  static constexpr std::uint32_t kRing = 256;  // power of two
  std::uintptr_t base_;
  std::uint32_t pclk_hz_;
  std::uint32_t baud_;
  unsigned irq_;
  Pin tx_;
  Pin rx_;
  unsigned af_;
  Clock& clock_;
  bool open_ = false;
  std::array<std::uint8_t, kRing> ring_{};
  volatile std::uint32_t head_ = 0;  // written by the interrupt
  volatile std::uint32_t tail_ = 0;  // written by read()
  volatile bool overflow_ = false;
};

/// One PWM channel of a general-purpose timer (edge-aligned, PWM mode 1).
class TimerPwm final : public hw::PwmOut {
 public:
  /// Channel `channel` (1-4) of the timer at `base`, clocked at `timer_hz`, on pin `pin`
  /// (alternate function `af`). The RCC enable bit `apb1_bit` is set on open().
  TimerPwm(std::uintptr_t base, std::uint32_t apb1_bit, std::uint32_t timer_hz, unsigned channel,
           Pin pin, unsigned af) noexcept
      : base_(base),
        apb1_bit_(apb1_bit),
        timer_hz_(timer_hz),
        channel_(channel),
        pin_(pin),
        af_(af) {}
  ~TimerPwm() override { close(); }

  hw::Status open(float frequency) noexcept override;
  void close() noexcept override;
  hw::Status set_pulse_us(float pulse_us) noexcept override;
  hw::Status set_duty(float duty) noexcept override;

 private:
  volatile std::uint32_t& ccr() noexcept;
  std::uintptr_t base_;
  std::uint32_t apb1_bit_;
  std::uint32_t timer_hz_;
  unsigned channel_;
  Pin pin_;
  unsigned af_;
  std::uint32_t period_ = 0;    // ARR + 1 [timer counts]
  float counts_per_us_ = 0.0F;  // after the prescaler
  bool open_ = false;
};

/// A 32-bit timer (TIM2 or TIM5) in encoder mode 3 (x4: both edges of A and B).
class TimerEncoder final : public hw::QuadratureCounter {
 public:
  /// The timer at `base` (RCC bit `apb1_bit`), channel 1/2 pins `a`, `b` (alternate `af`);
  /// stamps from `clock`.
  TimerEncoder(std::uintptr_t base, std::uint32_t apb1_bit, Pin a, Pin b, unsigned af,
               Clock& clock) noexcept;
  hw::Status read(std::uint32_t& count, Tick& stamp) noexcept override;

 private:
  std::uintptr_t base_;
  Clock& clock_;
};

}  // namespace dualmotor::fw::stm32
