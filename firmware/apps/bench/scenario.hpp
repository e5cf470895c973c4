// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// A synthetic, deterministic measurement sequence for the bench image, generated in the image
/// (no host): Transfer (still, then up and stop, mass entered, the patient stands), Assistance with
/// a varying load-cell force, a downward speed ramp that triggers a fall arrest, the arrest's
/// deceleration, recovery, and a driver fault at the end. The motors follow the controller's
/// commands crudely: EM1 tracks its velocity set-point exactly; EM2's speed is prescribed by the
/// scenario (the patient's motion).

#include <cstdint>

#include "dualmotor/actuator.hpp"
#include "dualmotor/control/lift_controller.hpp"
#include "dualmotor/core/time.hpp"

namespace dualmotor::fw::bench {

/// The scenario's period [us] (250 Hz).
inline constexpr Tick kPeriod = 4000;
/// Number of control periods.
inline constexpr int kSteps = 2800;

/// A cheap sine for the scenario (float only, |error| < 1e-3 on any argument).
inline float sine(float x) noexcept {
  constexpr float kPi = 3.14159265F;
  constexpr float kTwoPi = 6.28318531F;
  x -= kTwoPi * static_cast<float>(static_cast<int>(x / kTwoPi));
  if (x < 0.0F) x += kTwoPi;
  if (x > kPi) x -= kTwoPi;  // now in [-pi, pi]
  const float y = 1.27323954F * x - 0.405284735F * x * (x < 0.0F ? -x : x);
  return 0.225F * (y * (y < 0.0F ? -y : y) - y) + y;
}

/// Generates the measurements of step `k` from the previous command.
class Scenario {
 public:
  /// Measurements and operator input of step `k` (0, 1, 2, ... in order), given `last`, the
  /// command of step k - 1, and the controller's mode after step k - 1.
  void next(int k, const Command<float>& last, Mode mode, Measurements<float>& m,
            OperatorInput<float>& op) noexcept {
    const float dt = to_seconds<float>(kPeriod);
    const float t = to_seconds<float>(kPeriod * k);
    op = OperatorInput<float>{};
    float v_patient = 0.0F;  // output speed imposed through EM2's line [m/s]
    float force = kWeight;
    if (k == 50) op.request = Request::kUp;
    if (k == 300) op.request = Request::kStop;
    if (k == 320) {
      op.request = Request::kSetPatientMass;  // entered by hand
      op.value = 70.0F;
    }
    if (k >= 320 && k < 350) force = kWeight - 10.0F * static_cast<float>(k - 320);  // stands
    if (k == 350) op.request = Request::kSwitchToAssistance;
    if (k >= 350 && k < 1100) {  // assistance: the patient sways, the strap tension varies
      force = kWeight - 300.0F + 100.0F * sine(3.14159F * t) + 30.0F * sine(19.5F * t);
      v_patient = 0.05F * sine(2.51F * t);
    }
    if (k >= 1100) {
      if (mode != Mode::kFallArrest && !arrested_ && !ramp_done_) {
        fall_v_ -= 6.0F * dt;  // the patient falls: 6 m/s^2 downward until the arrest starts
        if (fall_v_ < -1.1F) fall_v_ = -1.1F;
      } else {
        arrested_ = true;
        fall_v_ += 4.0F * dt;  // the arrest decelerates the output
        if (fall_v_ > 0.0F) {
          fall_v_ = 0.0F;
          ramp_done_ = true;
        }
      }
      v_patient = fall_v_;
      force = kWeight - 300.0F;
    }
    // EM1 follows its velocity set-point; EM2 carries the rest of the output speed.
    w1_ = last.em1_mode == Em1Mode::kVelocity ? last.em1_velocity : 0.0F;
    const float v1 = kR * w1_ / kR1;
    w2_ = (v_patient - v1) * kR2 / kR;
    if (mode == Mode::kTransfer || mode == Mode::kFault || mode == Mode::kFallRecovery) {
      w2_ = 0.0F;  // the brake holds EM2 in the HF modes
      if (k >= 1100 && ramp_done_) force = kWeight;
    }
    theta1_ += w1_ * dt;
    theta2_ += w2_ * dt;
    m.time = kPeriod * k;
    m.theta1 = theta1_;
    m.theta2 = theta2_;
    m.w1 = w1_;
    m.w2 = w2_;
    m.encoder_stamp = m.time;
    const Tick lc = (m.time / 12500) * 12500;  // an 80 Hz load cell
    if (lc != last_lc_) {
      last_lc_ = lc;
      force_ = force;
    }
    m.force = force_;
    m.force_stamp = last_lc_;
    m.faults = k >= kSteps - 150 ? kFaultEm1Driver : kFaultNone;  // a driver fault at the end
  }

 private:
  static constexpr float kWeight = 70.0F * 9.81F;  // 70 kg patient [N]
  static constexpr float kR = 0.04F;               // drum radius [m]
  static constexpr float kR1 = 600.0F;
  static constexpr float kR2 = 18.0F;
  float theta1_ = 0.0F;
  float theta2_ = 0.0F;
  float w1_ = 0.0F;
  float w2_ = 0.0F;
  float force_ = kWeight;
  float fall_v_ = 0.0F;
  bool arrested_ = false;
  bool ramp_done_ = false;
  Tick last_lc_ = -1;
};

}  // namespace dualmotor::fw::bench
