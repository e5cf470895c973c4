// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The abstract actuator: what a controller reads from and writes to a dual-motor lift.
/// Implemented by the simulator and by the hardware adapters.

#include <cstdint>

#include "dualmotor/core/scalar.hpp"

namespace dualmotor {

/// Fault flags reported by an actuator (bitmask in Measurements::faults).
enum FaultFlag : std::uint32_t {
  kFaultNone = 0,
  kFaultEm1Driver = 1u << 0,  ///< EM1's driver reports an error (over-current, ...)
  kFaultEm2Driver = 1u << 1,  ///< EM2's driver reports an error
  kFaultCommLost = 1u << 2,   ///< a transport timed out or a device stopped answering
  kFaultBrake = 1u << 3,      ///< the brake servo/caliper reports a problem
  kFaultPowerLoss = 1u << 4,  ///< supply voltage lost or below its minimum
  kFaultLoadCell = 1u << 5,   ///< the load cell's amplifier reports an error
  kFaultEncoder = 1u << 6,    ///< an encoder reports an error
};

/// One control period's measurements. Every sensor value carries the time at which it was
/// sampled, on the same clock as `time`, so that a controller knows how old it is (a HX711-class
/// load cell delivers 10 or 80 samples/s, slower than a 250 Hz loop).
template <typename S = double>
struct Measurements {
  S time = S(0);                      ///< controller clock at this step [s]
  S theta1 = S(0);                    ///< EM1 angle, positive lifts [rad]
  S theta2 = S(0);                    ///< EM2 angle, positive lifts [rad]
  S w1 = S(0);                        ///< EM1 speed [rad/s]
  S w2 = S(0);                        ///< EM2 speed [rad/s]
  S encoder_stamp = S(0);             ///< time at which the encoders were sampled [s]
  S force = S(0);                     ///< strap tension from the load cell, >= 0 when taut [N]
  S force_stamp = S(0);               ///< time at which the load cell was sampled [s]
  std::uint32_t faults = kFaultNone;  ///< FaultFlag bits reported by drivers and transports
};

/// How EM1's driver is commanded.
enum class Em1Mode : std::uint8_t {
  kVelocity = 0,  ///< the driver's velocity loop tracks `em1_velocity` (ESCON speed mode)
  kTorque = 1,    ///< the driver's current loop applies `em1_torque`
};

/// One control period's commands.
template <typename S = double>
struct Command {
  Em1Mode em1_mode = Em1Mode::kVelocity;  ///< which EM1 set-point is active
  S em1_velocity = S(0);                  ///< EM1 speed set-point [rad/s] (velocity mode)
  S em1_torque = S(0);                    ///< EM1 torque set-point [N m] (torque mode)
  S em2_torque = S(0);                    ///< EM2 torque set-point [N m]
  S brake_torque = S(0);  ///< brake torque the controller wants, >= 0 [N m] (intent, for logs)
  S brake_angle = S(0);   ///< brake servo angle command [rad] (what the servo receives)
};

/// Result of an actuator I/O call.
enum class IoStatus : std::uint8_t {
  kOk = 0,
  kTimeout = 1,  ///< the device did not answer in time
  kError = 2,    ///< the device answered with an error or garbage
  kNotOpen = 3,  ///< the device is not open / not activated
};

/// A dual-motor actuator seen from the controller. Implementations own their devices
/// (non-copyable); calls never throw and never block longer than their configured timeouts.
template <typename S = double>
class Actuator {
 public:
  Actuator() = default;
  Actuator(const Actuator&) = delete;
  Actuator& operator=(const Actuator&) = delete;
  virtual ~Actuator() = default;

  /// Fills `out` with the newest measurements.
  virtual IoStatus read(Measurements<S>& out) noexcept = 0;
  /// Sends `cmd` to the drivers and the brake servo.
  virtual IoStatus write(const Command<S>& cmd) noexcept = 0;
  /// Faults currently reported (FaultFlag bits).
  virtual std::uint32_t faults() const noexcept = 0;
};

}  // namespace dualmotor
