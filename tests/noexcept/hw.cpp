// SPDX-License-Identifier: MIT
// Compiled with -fno-exceptions -fno-rtti: the device adapters and PrototypeActuator for float
// and double (the firmware uses the same headers).
#include <dualmotor/hw/fakes.hpp>
#include <dualmotor/hw/prototype_actuator.hpp>

namespace {
template <typename S>
S exercise_hw() {
  dualmotor::ManualClock clock;
  dualmotor::hw::FakeByteStream uart(clock);
  dualmotor::hw::FakePwm escon_pwm, servo_pwm;
  dualmotor::hw::FakeDigitalOut enable;
  dualmotor::hw::FakeDigitalIn ready;
  dualmotor::hw::FakeHx711 chip;
  dualmotor::hw::Hx711Pins cell(chip.dout(), chip.sck_pin());
  dualmotor::hw::FakeCounter enc1;
  dualmotor::hw::PrototypeDevices d;
  d.odrive = &uart;
  d.escon_pwm = &escon_pwm;
  d.escon_enable = &enable;
  d.escon_ready = &ready;
  d.servo_pwm = &servo_pwm;
  d.load_cell = &cell;
  d.em1_counter = &enc1;
  dualmotor::hw::PrototypeConfig cfg;
  dualmotor::hw::PrototypeActuator<S> act(d, cfg, clock);
  dualmotor::hw::PrototypeLinkBudget b;
  const bool fits = dualmotor::hw::prototype_link_budget(cfg.odrive, b).ok();
  act.configure();
  act.activate();
  dualmotor::Measurements<S> m;
  act.read(m);
  act.write(dualmotor::Command<S>{});
  act.deactivate();
  return m.force + S(fits ? 1 : 0) + S(act.faults());
}
}  // namespace

float dualmotor_noexcept_hw_float() { return exercise_hw<float>(); }
double dualmotor_noexcept_hw_double() { return exercise_hw<double>(); }
