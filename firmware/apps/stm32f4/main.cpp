// SPDX-License-Identifier: MIT
// STM32F405/407 image (built, not run: no hardware here, and QEMU's netduinoplus2 emulates
// neither the RCC clock tree nor timer encoder/PWM modes). A 250 Hz loop: encoders and HX711
// -> Measurements<float> -> LiftController<float> -> ESCON PWM, ODrive torque, servo pulse.
// The device scalings below are placeholders to be replaced by the hw adapters' calibration.
#include <cstdint>

#include "board.hpp"
#include "dualmotor/control/lift_controller.hpp"
#include "fault.hpp"
#include "systick_clock.hpp"
#include "text.hpp"

namespace dualmotor::fw {

namespace {
constexpr float kTwoPi = 6.28318531F;
constexpr float kEncCounts1 = 4.0F * 500.0F;   // EM1 encoder counts per motor turn (x4)
constexpr float kEncCounts2 = 4.0F * 2048.0F;  // EM2 encoder counts per motor turn (x4)
constexpr float kEm1MaxSpeed = 795.0F;         // ESCON: 90 % duty = this speed [rad/s]
constexpr float kServoUsPerRad = 636.6F;       // servo: 1000 us per 90 deg
constexpr float kServoZeroUs = 1000.0F;        // servo pulse at angle 0 [us]
constexpr float kForcePerCount = 1.0e-4F;      // HX711 scale [N/count] (placeholder)
constexpr Tick kPeriod = 4000;                 // 250 Hz [us]

// Reads one HX711 conversion when DOUT is low (ready): 24 bits, MSB first, + 1 pulse (gain
// 128, channel A). About 50 us of bit-banging; returns false when no sample is ready.
bool hx711_read(stm32::Board& b, std::int32_t& value) noexcept {
  bool dout = true;
  (void)b.hx_dout.get(dout);
  if (dout) return false;
  std::uint32_t v = 0;
  for (int i = 0; i < 25; ++i) {
    (void)b.hx_sck.set(true);
    for (volatile int d = 0; d < 20; d = d + 1) {
    }
    (void)b.hx_sck.set(false);
    if (i < 24) {
      (void)b.hx_dout.get(dout);
      v = (v << 1) | (dout ? 1u : 0u);
    }
    for (volatile int d = 0; d < 20; d = d + 1) {
    }
  }
  if ((v & 0x800000u) != 0u) v |= 0xFF000000u;  // sign-extend 24 -> 32 bits
  value = static_cast<std::int32_t>(v);
  return true;
}

stm32::Board* g_fatal_board = nullptr;
}  // namespace

[[noreturn]] void fatal(FatalCause /*cause*/, std::uint32_t /*detail*/) noexcept {
  cm4::disable_irq();
  if (g_fatal_board != nullptr) {
    (void)g_fatal_board->escon_enable.set(false);  // EM1 driver off; the brake closes unpowered
    (void)g_fatal_board->servo_pwm.set_pulse_us(0.0F);
  }
  for (;;) {  // the independent watchdog (not enabled yet) would reset here
  }
}

}  // namespace dualmotor::fw

extern "C" void SysTick_Handler() noexcept { dualmotor::fw::SysTickClock::on_tick(); }

namespace dualmotor::fw {

int run() noexcept {
  namespace fw = dualmotor::fw;
  namespace stm32 = dualmotor::fw::stm32;
  const bool pll = stm32::clock_init();
  fw::SysTickClock clock;
  clock.start(pll ? stm32::kCoreHz : 16000000u);
  fw::cm4::enable_irq();

  stm32::Board board(clock);
  stm32::g_board = &board;
  fw::g_fatal_board = &board;
  (void)board.odrive.open();
  (void)board.host.open();
  (void)board.escon_pwm.open(2000.0F);
  (void)board.servo_pwm.open(50.0F);

  const auto cfg = dualmotor::LiftConfig<float>::prototype();
  dualmotor::LiftController<float> ctl(cfg);
  dualmotor::Measurements<float> m;
  std::uint32_t c1_prev = 0;
  std::uint32_t c2_prev = 0;
  dualmotor::Tick stamp_prev = 0;
  (void)board.enc1.read(c1_prev, stamp_prev);
  (void)board.enc2.read(c2_prev, stamp_prev);
  std::int32_t raw1 = 0;  // accumulated counts (wrap-safe differences)
  std::int32_t raw2 = 0;
  (void)board.escon_enable.set(true);

  dualmotor::Tick next = clock.now() + kPeriod;
  for (;;) {
    (void)clock.sleep_until(next);
    next += kPeriod;
    std::uint32_t c1 = 0;
    std::uint32_t c2 = 0;
    dualmotor::Tick stamp = 0;
    (void)board.enc1.read(c1, stamp);
    (void)board.enc2.read(c2, stamp);
    const auto d1 = static_cast<std::int32_t>(c1 - c1_prev);
    const auto d2 = static_cast<std::int32_t>(c2 - c2_prev);
    c1_prev = c1;
    c2_prev = c2;
    raw1 += d1;
    raw2 += d2;
    const float h = dualmotor::to_seconds<float>(stamp - stamp_prev);
    stamp_prev = stamp;
    m.time = clock.now();
    m.theta1 = static_cast<float>(raw1) * (kTwoPi / kEncCounts1);
    m.theta2 = static_cast<float>(raw2) * (kTwoPi / kEncCounts2);
    if (h > 0.0F) {
      m.w1 = static_cast<float>(d1) * (kTwoPi / kEncCounts1) / h;
      m.w2 = static_cast<float>(d2) * (kTwoPi / kEncCounts2) / h;
    }
    m.encoder_stamp = stamp;
    std::int32_t hx = 0;
    if (hx711_read(board, hx)) {
      m.force = static_cast<float>(hx) * kForcePerCount;
      m.force_stamp = clock.now();
    }
    bool estop_line = true;
    (void)board.estop.get(estop_line);
    bool ready = false;
    (void)board.escon_ready.get(ready);
    m.faults = (estop_line ? 0u : std::uint32_t{dualmotor::kFaultEstop}) |
               (ready ? 0u : std::uint32_t{dualmotor::kFaultEm1Driver});

    const dualmotor::OperatorInput<float> op{};  // the remote/UI is not connected yet
    const dualmotor::Command<float> cmd = ctl.step(m, op, dualmotor::to_seconds<float>(kPeriod));

    // ESCON speed mode: 10 % duty = -max, 50 % = 0, 90 % = +max.
    float duty = 0.5F + 0.4F * cmd.em1_velocity / kEm1MaxSpeed;
    duty = duty < 0.1F ? 0.1F : (duty > 0.9F ? 0.9F : duty);
    (void)board.escon_pwm.set_duty(duty);
    (void)board.servo_pwm.set_pulse_us(kServoZeroUs + kServoUsPerRad * cmd.brake_angle);
    fw::Line line;  // ODrive ASCII protocol: "c <axis> <torque Nm>"
    line << "c 0 ";
    line.fixed(cmd.em2_torque, 4) << "\n";
    (void)board.odrive.write(reinterpret_cast<const std::uint8_t*>(line.c_str()), line.size(),
                             next - 500);
  }
}

}  // namespace dualmotor::fw

int main() { return dualmotor::fw::run(); }
