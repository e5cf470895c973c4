// SPDX-License-Identifier: MIT
// libFuzzer harness: LiftController::step (float and double) fed an arbitrary stream of
// measurements and operator inputs. The bytes drive a crude plant (speed, strap force) and, per
// period, corrupt fields (NaN, inf, huge angles, stale or jumping stamps, driver fault bits) and
// send any Request value, valid or not, with any value and jog. Invariants, every period:
//  - every command field is finite and within the model's limits (EM2 and EM1 torque, EM1
//    speed, brake angle within [angle_open, angle_max], brake torque within [0, capacity]);
//  - EM1 is commanded in velocity mode;
//  - once in Fault, every period until a Reset request is accepted: still Fault, and exactly
//    the safe command (brake at angle_max and full intent, EM1 zero speed, EM2 zero torque).
#include <cmath>
#include <limits>

#include "dualmotor/control/lift_controller.hpp"
#include "fuzz_common.hpp"

using dualmotor::fuzz::Bytes;
using dualmotor::fuzz::require;

namespace {

template <typename S>
bool within(S v, S lo, S hi) {
  return std::isfinite(static_cast<double>(v)) && v >= lo && v <= hi;
}

template <typename S>
void run(const std::uint8_t* data, std::size_t size) {
  using namespace dualmotor;
  static const LiftConfig<S> cfg = LiftConfig<S>::prototype();
  LiftController<S> lc(cfg);
  require(lc.status().config_valid, "the prototype configuration is valid");
  const LiftModel<S>& mdl = lc.model();
  const Command<S> safe = safe_command(cfg.brake);
  const S r = cfg.actuator.r;
  const S R1 = cfg.actuator.R1;
  const S R2 = cfg.actuator.R2;
  const S dt = S(0.004);
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();

  Bytes in(data, size);
  Tick t = 1000000;
  Tick force_stamp = t;
  S theta1 = S(0);
  S theta2 = S(0);
  bool brake_closed = true;
  for (int k = 0; in.more() && k < 4000; ++k) {
    const std::uint8_t rq = in.u8();
    const std::uint8_t flags = in.u8();
    const S v = S(2.0 * in.unit());                 // output speed [m/s]
    const S force = S(500.0 + 1000.0 * in.unit());  // strap force [N]
    const S value = S(1000.0 * in.unit());
    const S jog = S(static_cast<std::int8_t>(in.u8()) / 100.0);
    const std::uint8_t fault_bits = in.u8();

    Tick step = 4000;
    if ((flags & 0x10u) != 0u) step = (fault_bits & 1u) != 0u ? 400000 : -4000;  // clock jump
    t += step;
    // Brake closed: EM2's line is held, EM1 moves the output; open: EM2 moves it.
    const S w1 = brake_closed ? v * R1 / r : S(0);
    const S w2 = brake_closed ? S(0) : v * R2 / r;
    theta1 += w1 * dt;
    theta2 += w2 * dt;

    Measurements<S> m;
    m.time = t;
    m.theta1 = (flags & 0x04u) != 0u ? S(1e30) : theta1;
    m.theta2 = theta2;
    m.w1 = (flags & 0x02u) != 0u ? inf : w1;
    m.w2 = w2;
    m.encoder_stamp = (flags & 0x20u) != 0u ? kNoStamp : t;
    m.force = (flags & 0x01u) != 0u ? nan : force;
    if ((flags & 0x08u) == 0u) force_stamp = t - 2000;  // else the load cell goes stale
    m.force_stamp = force_stamp;
    m.faults = (flags & 0x40u) != 0u ? static_cast<std::uint32_t>(fault_bits) << 1 : 0u;

    OperatorInput<S> op;
    const std::uint8_t code = rq & 0x0Fu;
    op.request = code < 12u ? static_cast<Request>(code) : Request::kNone;
    op.value = (flags & 0x80u) != 0u ? nan : value;
    op.jog = (rq & 0x10u) != 0u ? S(1e9) * jog : jog;

    const bool was_fault = lc.status().mode == Mode::kFault;
    const Command<S> c = lc.step(m, op, dt);
    const LiftStatus<S>& st = lc.status();

    require(c.em1_mode == Em1Mode::kVelocity, "EM1 in velocity mode");
    require(within(c.em2_torque, -mdl.em2_peak_torque, mdl.em2_peak_torque),
            "EM2 torque finite, within its peak");
    require(within(c.em1_velocity, -mdl.em1_no_load_speed, mdl.em1_no_load_speed),
            "EM1 speed finite, within its no-load speed");
    require(within(c.em1_torque, -mdl.em1_peak_torque, mdl.em1_peak_torque),
            "EM1 torque finite, within its peak");
    require(within(c.brake_angle, cfg.brake.angle_open, cfg.brake.angle_max),
            "brake angle finite, within its travel");
    require(within(c.brake_torque, S(0), mdl.brake_max_torque),
            "brake torque finite, within its capacity");
    const bool reset_accepted = op.request == Request::kReset && st.request_accepted;
    if (was_fault && !reset_accepted) {
      require(st.mode == Mode::kFault, "Fault is held until a reset is accepted");
      require(c.em1_velocity == safe.em1_velocity && c.em1_torque == safe.em1_torque &&
                  c.em2_torque == safe.em2_torque && c.brake_angle == safe.brake_angle &&
                  c.brake_torque == safe.brake_torque,
              "the safe command while in Fault");
    }
    if (st.mode == Mode::kFault) {
      require(st.fault.cause != FaultCause::kNone, "a Fault has a latched cause");
    }
    brake_closed = st.brake_angle_estimate > S(0.5) * (cfg.brake.angle_open + cfg.brake.angle_max);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  if ((data[0] & 1u) != 0u) {
    run<float>(data + 1, size - 1);
  } else {
    run<double>(data + 1, size - 1);
  }
  return 0;
}
