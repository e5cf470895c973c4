// SPDX-License-Identifier: MIT
// ESCON PWM mapping, servo calibration and model, HX711 bit-banging/settling/timeout and the
// quadrature encoder's wrap-safe arithmetic.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <string>

#include "dualmotor/hw/encoder.hpp"
#include "dualmotor/hw/escon.hpp"
#include "dualmotor/hw/fakes.hpp"
#include "dualmotor/hw/hx711.hpp"
#include "dualmotor/hw/servo.hpp"
#include "support/alloc_counter.hpp"
#include "support/random.hpp"

namespace hw = dualmotor::hw;
using dualmotor::Tick;

TEST_CASE("escon: duty is linear in 10..90 % with 50 % = zero", "[hw][escon]") {
  hw::EsconConfig c;
  c.max = 200.0f;
  bool clamped = true;
  CHECK(hw::escon_duty(c, 0.0f, clamped) == Approx(0.5f));
  CHECK_FALSE(clamped);
  CHECK(hw::escon_duty(c, 200.0f, clamped) == Approx(0.9f));
  CHECK(hw::escon_duty(c, -200.0f, clamped) == Approx(0.1f));
  CHECK(hw::escon_duty(c, 100.0f, clamped) == Approx(0.7f));
  CHECK_FALSE(clamped);
  for (float v : {250.0f, -1e9f, NAN, INFINITY}) {
    const float d = hw::escon_duty(c, v, clamped);
    CHECK(clamped);
    CHECK(d >= 0.1f);
    CHECK(d <= 0.9f);
  }
  dualmotor::test::Rng rng(5u);
  for (int i = 0; i < 1000; ++i) {
    const float v = static_cast<float>(rng.uniform(-200, 200));
    const float d = hw::escon_duty(c, v, clamped);
    REQUIRE(d >= 0.1f);
    REQUIRE(d <= 0.9f);
    REQUIRE(hw::escon_value(c, d) == Approx(v).margin(1e-3));
  }
}

TEST_CASE("escon: adapter clamps, reports and drives the lines", "[hw][escon]") {
  hw::FakePwm pwm;
  hw::FakeDigitalOut en;
  hw::FakeDigitalIn rdy;
  hw::Escon e(pwm, en, rdy);
  hw::EsconConfig c;
  c.frequency = 1000.0f;
  REQUIRE(e.open(c).ok());
  CHECK(pwm.frequency() == 1000.0f);
  CHECK(pwm.duty() == Approx(0.5f));  // zero on open
  CHECK_FALSE(en.level());            // disabled on open
  REQUIRE(e.enable(true).ok());
  CHECK(en.level());
  CHECK(e.write(150.0f, 1000).ok());
  CHECK(pwm.duty() == Approx(0.7f));
  CHECK(e.effective_by() == 1000 + hw::kEsconInputSwitchingDelay);
  const hw::Status s = e.write(400.0f, 2000);
  CHECK(s.code == hw::Code::kInvalidArgument);
  CHECK(std::string(s.message).find("clamped") != std::string::npos);
  CHECK(e.clamped());
  CHECK(pwm.duty() == Approx(0.9f));
  CHECK_FALSE(e.write(NAN, 3000).ok());
  CHECK(pwm.duty() == Approx(0.5f));  // NaN -> zero, never an edge duty
  bool ready = false;
  rdy.set_level(true);
  REQUIRE(e.ready(ready).ok());
  CHECK(ready);
  e.close();
  CHECK_FALSE(en.level());
  CHECK_FALSE(pwm.is_open());
  c.frequency = 6000.0f;
  CHECK_FALSE(e.open(c).ok());
}

TEST_CASE("servo: angle -> pulse -> angle round trip and calibration", "[hw][servo]") {
  hw::ServoConfig c;
  REQUIRE(c.validate().ok());
  bool clamped = true;
  CHECK(hw::servo_pulse_us(c, 0.0f, clamped) == Approx(500.0f));
  CHECK(hw::servo_pulse_us(c, c.max_angle, clamped) == Approx(2500.0f));
  CHECK_FALSE(clamped);
  CHECK(hw::servo_pulse_us(c, 10.0f, clamped) == Approx(2500.0f));
  CHECK(clamped);
  dualmotor::test::Rng rng(11u);
  for (int i = 0; i < 1000; ++i) {
    const float a = static_cast<float>(rng.uniform(0, 4.7));
    REQUIRE(hw::servo_angle(c, hw::servo_pulse_us(c, a, clamped)) == Approx(a).margin(1e-5));
  }
  // Calibration: measured 90 deg at 1000 us and 180 deg at 2000 us (a 180-deg-per-1000-us servo
  // mounted with an offset).
  hw::ServoConfig k;
  const float pi = 3.14159265f;
  REQUIRE(hw::calibrate_servo(1000.0f, pi / 2, 2000.0f, pi, 500.0f, 2500.0f, k).ok());
  CHECK(k.min_angle == Approx(pi / 4));
  CHECK(k.max_angle == Approx(5 * pi / 4));
  CHECK(hw::servo_pulse_us(k, pi, clamped) == Approx(2000.0f));
  CHECK_FALSE(hw::calibrate_servo(1000.0f, 0.0f, 1000.0f, 1.0f, 500.0f, 2500.0f, k).ok());
  hw::ServoConfig bad;
  bad.frame_rate = 400.0f;
  CHECK_FALSE(bad.validate().ok());
  bad.frame_rate = 330.0f;  // 3030 us frame holds a 2500 us pulse
  CHECK(bad.validate().ok());
}

TEST_CASE("servo: the model honours the rate limit and the dead band", "[hw][servo]") {
  hw::ServoConfig c;
  hw::ServoModelState s;
  CHECK(hw::servo_model_step(c, 500.0f, 0.02f, s) == Approx(0.0f));
  // Full stroke (270 deg) at 9.52 rad/s takes ~0.495 s: after 0.1 s only 0.952 rad.
  float a = 0.0f;
  for (int i = 0; i < 5; ++i) a = hw::servo_model_step(c, 2500.0f, 0.02f, s);
  CHECK(a == Approx(0.952f).margin(1e-4));
  for (int i = 0; i < 50; ++i) a = hw::servo_model_step(c, 2500.0f, 0.02f, s);
  CHECK(a == Approx(c.max_angle));
  // A 1 us change is inside the 2 us dead band: no motion; 3 us moves.
  const float before = a;
  a = hw::servo_model_step(c, 2499.0f, 0.02f, s);
  CHECK(a == before);
  a = hw::servo_model_step(c, 2497.0f, 0.02f, s);
  CHECK(a < before);
  hw::FakePwm pwm;
  hw::Servo servo(pwm);
  REQUIRE(servo.open(c).ok());
  CHECK(pwm.frequency() == 50.0f);
  CHECK(servo.frame_period() == 20000);
  REQUIRE(servo.set_angle(c.max_angle / 2).ok());
  CHECK(pwm.pulse_us() == Approx(1500.0f));
  CHECK_FALSE(servo.set_angle(-1.0f).ok());
  CHECK(pwm.pulse_us() == Approx(500.0f));
}

TEST_CASE("hx711: 24-bit two's complement sign extension", "[hw][hx711]") {
  CHECK(hw::hx711_sign_extend(0x000000u) == 0);
  CHECK(hw::hx711_sign_extend(0x000001u) == 1);
  CHECK(hw::hx711_sign_extend(0x7FFFFFu) == 8388607);
  CHECK(hw::hx711_sign_extend(0x800000u) == -8388608);
  CHECK(hw::hx711_sign_extend(0xFFFFFFu) == -1);
  CHECK(hw::hx711_sign_extend(0xFFFFFEu) == -2);
  CHECK(hw::hx711_sign_extend(0xFF000001u) == 1);  // bits above 24 ignored
}

namespace {

struct Hx711Rig {
  hw::FakeHx711 chip;
  hw::Hx711Pins pins{chip.dout(), chip.sck_pin()};
  hw::Hx711 dev{pins};
};

}  // namespace

TEST_CASE("hx711: bit-banged read, gain pulses, settling discard", "[hw][hx711]") {
  Hx711Rig r;
  hw::Hx711Config c;
  c.gain = hw::Hx711Gain::kA64;
  c.calibration.scale = 0.01f;
  REQUIRE(r.dev.open(c, 0).ok());
  CHECK(r.dev.discard_remaining() == 5);  // power-up at A128: one read selects A64, then 4
  hw::Hx711Sample smp;
  bool fresh = true;
  REQUIRE(r.dev.poll(100, smp, fresh).ok());  // not ready: nothing, no wait
  CHECK_FALSE(fresh);
  CHECK(r.chip.pulses() == 0);
  Tick t = 0;
  for (int i = 0; i < 5; ++i) {
    t += 12500;
    r.chip.set_conversion(0x001234u);
    REQUIRE(r.dev.poll(t, smp, fresh).ok());
    CHECK_FALSE(fresh);
    CHECK(r.chip.last_pulses() == 27);  // A64 selected for the next conversion
  }
  t += 12500;
  r.chip.set_conversion(0xFFFF38u);  // -200
  REQUIRE(r.dev.poll(t, smp, fresh).ok());
  REQUIRE(fresh);
  CHECK(smp.raw == -200);
  CHECK(smp.force == Approx(-2.0f));
  CHECK(smp.stamp == t);
  CHECK(r.dev.age(t + 5000) == 5000);
  // Gain change to B32: 26 pulses from now; the read that selects it and 4 more are discarded.
  r.dev.set_gain(hw::Hx711Gain::kB32);
  for (int i = 0; i < 5; ++i) {
    t += 12500;
    r.chip.set_conversion(0x000100u);
    REQUIRE(r.dev.poll(t, smp, fresh).ok());
    CHECK_FALSE(fresh);
    CHECK(r.chip.last_pulses() == 26);
  }
  t += 12500;
  r.chip.set_conversion(0x7FFFFFu);
  REQUIRE(r.dev.poll(t, smp, fresh).ok());
  CHECK(fresh);
  CHECK(smp.saturated);
}

TEST_CASE("hx711: an absent or stuck sensor becomes a latched fault", "[hw][hx711]") {
  for (float rate : {10.0f, 80.0f}) {
    Hx711Rig r;
    hw::Hx711Config c;
    c.rate = rate;
    c.settling = 0;
    REQUIRE(r.dev.open(c, 0).ok());
    const Tick timeout = c.effective_timeout();
    CHECK(timeout == (rate == 10.0f ? 400000 : 50000));
    hw::Hx711Sample smp;
    bool fresh = false;
    // 10 SPS is slow, not broken: 4 ms polls for 300 ms without a sample are fine.
    for (Tick t = 0; t <= timeout; t += 4000) {
      REQUIRE(r.dev.poll(t, smp, fresh).ok());
    }
    const hw::Status s = r.dev.poll(timeout + 4000, smp, fresh);
    CHECK(s.code == hw::Code::kTimeout);
    CHECK(std::string(s.message).find("stuck") != std::string::npos);
    CHECK(r.dev.faulted());
    r.chip.set_conversion(1);  // latched until open()
    CHECK_FALSE(r.dev.poll(timeout + 8000, smp, fresh).ok());
    REQUIRE(r.dev.open(c, timeout + 8000).ok());
    REQUIRE(r.dev.poll(timeout + 8000, smp, fresh).ok());
    CHECK(fresh);
  }
}

TEST_CASE("hx711: tare and two-point calibration round trip", "[hw][hx711]") {
  hw::Hx711Calibration cal;
  const std::int32_t zero[] = {84000, 84002, 83998, 84001};
  REQUIRE(hw::hx711_tare(zero, 4, cal).ok());
  CHECK(cal.offset == Approx(84000.25f));
  REQUIRE(hw::hx711_calibrate(84000, 0.0f, 184000, 981.0f, cal).ok());
  CHECK(cal.scale == Approx(981.0f / 100000.0f));
  CHECK(cal.force(84000) == Approx(0.0f).margin(1e-3));
  CHECK(cal.force(184000) == Approx(981.0f));
  dualmotor::test::Rng rng(3u);
  for (int i = 0; i < 1000; ++i) {
    const float f = static_cast<float>(rng.uniform(-2000, 2000));
    const float raw = cal.raw(f);
    const auto q = static_cast<std::int32_t>(std::lround(raw));
    REQUIRE(cal.force(q) == Approx(f).margin(cal.scale));  // within one count
  }
  CHECK_FALSE(hw::hx711_calibrate(5, 0.0f, 5, 1.0f, cal).ok());
  CHECK_FALSE(hw::hx711_tare(zero, 0, cal).ok());
}

TEST_CASE("encoder: wrap-safe across 2^32, angle and speed", "[hw][encoder]") {
  CHECK(hw::count_difference(5u, 0xFFFFFFFBu) == 10);
  CHECK(hw::count_difference(0xFFFFFFFBu, 5u) == -10);
  CHECK(hw::count_difference(0x80000000u, 0u) == INT32_MIN);
  hw::FakeCounter ctr;
  hw::Encoder enc(ctr);
  hw::EncoderConfig c;
  c.counts_per_revolution = 4000;
  ctr.set(0xFFFFF000u, 0);  // start near the top of the counter
  REQUIRE(enc.open(c).ok());
  hw::EncoderReading r;
  ctr.set(0xFFFFF000u + 2000u, 10000);  // half a turn in 10 ms
  REQUIRE(enc.read(r).ok());
  CHECK(r.count == 2000);
  CHECK(r.angle == Approx(3.14159265f));
  CHECK(r.speed == Approx(314.159265f));
  ctr.set(0x00000000u + 3000u, 20000);  // across the wrap: 0x1000 + 3000 - 2000 counts
  REQUIRE(enc.read(r).ok());
  CHECK(r.count == 2000 + 4096 + 1000);
  CHECK(r.speed == Approx((4096.0f + 1000.0f) / 4000.0f * 6.2831853f / 0.01f));
  ctr.set(3000u, 20000);  // same stamp: speed kept
  REQUIRE(enc.read(r).ok());
  CHECK(r.speed == Approx((4096.0f + 1000.0f) / 4000.0f * 6.2831853f / 0.01f));
  // Many revolutions through several wraps, going down with sign -1.
  hw::EncoderConfig n = c;
  n.sign = -1;
  ctr.set(100u, 0);
  REQUIRE(enc.open(n).ok());
  std::uint32_t raw = 100u;
  std::int64_t total = 0;
  std::size_t allocs = 0;
  for (int k = 1; k <= 3000; ++k) {
    raw += 3000000u;  // wraps every ~1432 steps
    total += 3000000;
    ctr.set(raw, k * 1000);
    const bool ok = dualmotor::test::counted(allocs, [&] { return enc.read(r).ok(); });
    REQUIRE(ok);
  }
  CHECK(allocs == 0);
  CHECK(r.count == -total);
  CHECK(r.speed == Approx(-3000000.0f / 4000.0f * 6.2831853f / 0.001f));
  ctr.set_fail(true);
  CHECK_FALSE(enc.read(r).ok());
  n.sign = 2;
  CHECK_FALSE(enc.open(n).ok());
}
