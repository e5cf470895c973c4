// SPDX-License-Identifier: MIT
#include "periph.hpp"

#include "regs.hpp"

namespace dualmotor::fw::stm32 {
namespace {

void enable_port(unsigned port) noexcept {
  reg(base::kRcc + rcc::kAhb1Enr) |= 1u << port;
  (void)cm4::read_reg(base::kRcc + rcc::kAhb1Enr);  // the clock needs two cycles before access
}

void set_field(std::uintptr_t addr, unsigned shift, std::uint32_t width_mask,
               std::uint32_t value) noexcept {
  reg(addr) = (reg(addr) & ~(width_mask << shift)) | ((value & width_mask) << shift);
}

void set_mode(Pin p, std::uint32_t mode) noexcept {
  set_field(gpio(p.port) + gpio_reg::kModer, 2u * p.pin, 0x3u, mode);
}

}  // namespace

void pin_alternate(Pin p, unsigned af) noexcept {
  enable_port(p.port);
  const std::uintptr_t g = gpio(p.port);
  const std::uintptr_t afr = p.pin < 8u ? gpio_reg::kAfrl : gpio_reg::kAfrh;
  set_field(g + afr, 4u * (p.pin % 8u), 0xFu, af);
  set_field(g + gpio_reg::kOspeedr, 2u * p.pin, 0x3u, 0x2u);  // fast
  set_mode(p, 0x2u);                                          // alternate function
}

GpioOut::GpioOut(Pin p, bool initial) noexcept : p_(p) {
  enable_port(p.port);
  (void)set(initial);
  set_field(gpio(p.port) + gpio_reg::kOtyper, p.pin, 0x1u, 0u);  // push-pull
  set_mode(p, 0x1u);
}

hw::Status GpioOut::set(bool high) noexcept {
  reg(gpio(p_.port) + gpio_reg::kBsrr) = high ? (1u << p_.pin) : (1u << (p_.pin + 16u));
  return hw::Status::success();
}

GpioIn::GpioIn(Pin p, bool pull_up) noexcept : p_(p) {
  enable_port(p.port);
  set_field(gpio(p.port) + gpio_reg::kPupdr, 2u * p.pin, 0x3u, pull_up ? 0x1u : 0x0u);
  set_mode(p, 0x0u);
}

hw::Status GpioIn::get(bool& high) noexcept {
  high = (reg(gpio(p_.port) + gpio_reg::kIdr) & (1u << p_.pin)) != 0u;
  return hw::Status::success();
}

hw::Status Usart::open() noexcept {
  if (baud_ == 0u || pclk_hz_ / baud_ < 16u) {
    return hw::Status::failure(hw::Code::kInvalidArgument, "usart: baud must be <= pclk/16");
  }
  if (base_ == base::kUsart1) {
    reg(base::kRcc + rcc::kApb2Enr) |= rcc::kApb2Usart1;
  } else if (base_ == base::kUsart2) {
    reg(base::kRcc + rcc::kApb1Enr) |= rcc::kApb1Usart2;
  } else {
    return hw::Status::failure(hw::Code::kInvalidArgument, "usart: only USART1/USART2 mapped");
  }
  pin_alternate(tx_, af_);
  pin_alternate(rx_, af_);
  reg(base_ + usart::kCr1) = 0u;
  // Oversampling by 16: BRR = pclk / baud, rounded (mantissa and fraction in one value).
  reg(base_ + usart::kBrr) = (pclk_hz_ + baud_ / 2u) / baud_;
  head_ = tail_ = 0u;
  overflow_ = false;
  reg(base_ + usart::kCr1) = usart::kCr1Ue | usart::kCr1Te | usart::kCr1Re | usart::kCr1Rxneie;
  cm4::nvic_enable(irq_, 5u);
  open_ = true;
  return hw::Status::success();
}

void Usart::close() noexcept {
  if (!open_) return;
  reg(base_ + usart::kCr1) = 0u;
  open_ = false;
}

void Usart::on_irq() noexcept {
  const std::uint32_t sr = reg(base_ + usart::kSr);
  if ((sr & (usart::kSrRxne | usart::kSrOre)) == 0u) return;
  const auto b = static_cast<std::uint8_t>(reg(base_ + usart::kDr) & 0xFFu);  // clears both
  if ((sr & usart::kSrOre) != 0u) overflow_ = true;
  const std::uint32_t h = head_;
  if (h - tail_ >= kRing) {
    overflow_ = true;
    return;
  }
  ring_[h % kRing] = b;
  head_ = h + 1u;
}

hw::Status Usart::write(const std::uint8_t* data, std::size_t n, Tick deadline,
                        std::size_t* written) noexcept {
  std::size_t i = 0;
  hw::Status st = hw::Status::success();
  if (!open_) {
    st = hw::Status::failure(hw::Code::kNotOpen, "usart: write on a closed port");
  } else {
    while (i < n) {
      if ((reg(base_ + usart::kSr) & usart::kSrTxe) != 0u) {
        reg(base_ + usart::kDr) = data[i++];
      } else if (clock_.now() >= deadline) {
        st = hw::Status::failure(hw::Code::kTimeout, "usart: transmitter busy past deadline");
        break;
      }
    }
  }
  if (written != nullptr) *written = i;
  return st;
}

hw::Status Usart::read(std::uint8_t* data, std::size_t cap, std::size_t& got,
                       Tick deadline) noexcept {
  got = 0;
  if (!open_) return hw::Status::failure(hw::Code::kNotOpen, "usart: read on a closed port");
  for (;;) {
    std::uint32_t t = tail_;
    while (t != head_ && got < cap) data[got++] = ring_[(t++) % kRing];
    tail_ = t;
    if (got > 0u || cap == 0u || clock_.now() >= deadline) break;
  }
  if (overflow_) {
    overflow_ = false;
    return hw::Status::failure(hw::Code::kOverflow, "usart: receive overrun (bytes lost)");
  }
  return hw::Status::success();
}

void Usart::flush_input() noexcept { tail_ = head_; }

hw::Status TimerPwm::open(float frequency) noexcept {
  if (channel_ < 1u || channel_ > 4u || !(frequency > 0.0F) ||
      frequency > static_cast<float>(timer_hz_) / 100.0F) {
    return hw::Status::failure(hw::Code::kInvalidArgument,
                               "pwm: channel 1-4, frequency in (0, timer_hz/100]");
  }
  reg(base::kRcc + rcc::kApb1Enr) |= apb1_bit_;
  (void)cm4::read_reg(base::kRcc + rcc::kApb1Enr);
  // The smallest prescaler whose period fits the 16-bit auto-reload register (best resolution).
  const float f = static_cast<float>(timer_hz_);
  const float min_psc = f / (frequency * 65536.0F);
  auto psc = static_cast<std::uint32_t>(min_psc);
  if (static_cast<float>(psc) < min_psc || psc == 0u) ++psc;
  if (psc > 65536u) return hw::Status::failure(hw::Code::kInvalidArgument, "pwm: too slow");
  const float count_hz = f / static_cast<float>(psc);
  const float period = count_hz / frequency;
  if (period < 100.0F) {
    return hw::Status::failure(hw::Code::kInvalidArgument, "pwm: under 100 steps per period");
  }
  period_ = static_cast<std::uint32_t>(period + 0.5F);
  counts_per_us_ = count_hz / 1.0e6F;
  reg(base_ + tim::kCr1) = 0u;
  reg(base_ + tim::kPsc) = psc - 1u;
  reg(base_ + tim::kArr) = period_ - 1u;
  ccr() = 0u;
  const unsigned c = channel_ - 1u;
  const std::uintptr_t ccmr = base_ + (c < 2u ? tim::kCcmr1 : tim::kCcmr2);
  const unsigned shift = 8u * (c % 2u);
  // OCxM = 110 (PWM mode 1), OCxPE = 1 (preload), CCxS = 00 (output).
  reg(ccmr) = (reg(ccmr) & ~(0xFFu << shift)) | ((0x6u << 4 | 1u << 3) << shift);
  reg(base_ + tim::kCcer) |= 1u << (4u * c);
  reg(base_ + tim::kEgr) = tim::kEgrUg;
  reg(base_ + tim::kCr1) = tim::kCr1Arpe | tim::kCr1Cen;
  pin_alternate(pin_, af_);
  open_ = true;
  return hw::Status::success();
}

void TimerPwm::close() noexcept {
  if (!open_) return;
  ccr() = 0u;  // line low
  reg(base_ + tim::kCcer) &= ~(1u << (4u * (channel_ - 1u)));
  open_ = false;
}

volatile std::uint32_t& TimerPwm::ccr() noexcept {
  return reg(base_ + tim::kCcr1 + 4u * (channel_ - 1u));
}

hw::Status TimerPwm::set_pulse_us(float pulse_us) noexcept {
  if (!open_) return hw::Status::failure(hw::Code::kNotOpen, "pwm: not open");
  if (!(pulse_us >= 0.0F)) return hw::Status::failure(hw::Code::kInvalidArgument, "pwm: pulse");
  float c = pulse_us * counts_per_us_ + 0.5F;
  const auto max = static_cast<float>(period_);
  if (c > max) c = max;
  ccr() = static_cast<std::uint32_t>(c);
  return hw::Status::success();
}

hw::Status TimerPwm::set_duty(float duty) noexcept {
  if (!open_) return hw::Status::failure(hw::Code::kNotOpen, "pwm: not open");
  if (!(duty >= 0.0F && duty <= 1.0F)) {
    return hw::Status::failure(hw::Code::kInvalidArgument, "pwm: duty outside [0, 1]");
  }
  ccr() = static_cast<std::uint32_t>(duty * static_cast<float>(period_) + 0.5F);
  return hw::Status::success();
}

TimerEncoder::TimerEncoder(std::uintptr_t base, std::uint32_t apb1_bit, Pin a, Pin b, unsigned af,
                           Clock& clock) noexcept
    : base_(base), clock_(clock) {
  reg(base::kRcc + rcc::kApb1Enr) |= apb1_bit;
  (void)cm4::read_reg(base::kRcc + rcc::kApb1Enr);
  pin_alternate(a, af);
  pin_alternate(b, af);
  reg(base_ + tim::kCr1) = 0u;
  reg(base_ + tim::kPsc) = 0u;
  reg(base_ + tim::kArr) = 0xFFFFFFFFu;  // the full 32-bit range: wraps like the interface says
  // CC1S = CC2S = 01 (TI1, TI2 inputs), input filter 0011 (N = 8 at fCK_INT) on both.
  reg(base_ + tim::kCcmr1) = (0x1u << 0) | (0x3u << 4) | (0x1u << 8) | (0x3u << 12);
  reg(base_ + tim::kCcer) = 0u;    // non-inverted
  reg(base_ + tim::kSmcr) = 0x3u;  // SMS = 011: encoder mode 3, count on both inputs' edges
  reg(base_ + tim::kEgr) = tim::kEgrUg;
  reg(base_ + tim::kCnt) = 0u;
  reg(base_ + tim::kCr1) = tim::kCr1Cen;
}

hw::Status TimerEncoder::read(std::uint32_t& count, Tick& stamp) noexcept {
  count = reg(base_ + tim::kCnt);
  stamp = clock_.now();
  return hw::Status::success();
}

}  // namespace dualmotor::fw::stm32
