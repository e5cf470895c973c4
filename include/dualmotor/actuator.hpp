// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The abstract actuator: what a controller reads from and writes to a dual-motor lift, with a
/// lifecycle in the spirit of ros2_control (configure -> activate -> deactivate, and an error
/// state with a readable cause). Implemented by the simulator (sim::SimulatedActuator) and by
/// the hardware adapters (hw::PrototypeActuator). Nothing here throws, allocates or blocks past
/// the implementation's own deadlines.

#include <cstdint>

#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/time.hpp"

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
  kFaultOverrun = 1u << 7,    ///< the control loop missed its deadline (set by ControlLoop)
  kFaultEstop = 1u << 8,      ///< the emergency-stop input is active
};

/// One control period's measurements. Every sensor value carries the time at which it was
/// sampled, as an integer Tick on the same clock as `time`, so that a controller knows how old
/// it is (a HX711-class load cell delivers 10 or 80 samples/s, slower than a 250 Hz loop).
template <typename S = double>
struct Measurements {
  Tick time = 0;                      ///< controller clock at this period [us]
  S theta1 = S(0);                    ///< EM1 angle, positive lifts [rad]
  S theta2 = S(0);                    ///< EM2 angle, positive lifts [rad]
  S w1 = S(0);                        ///< EM1 speed [rad/s]
  S w2 = S(0);                        ///< EM2 speed [rad/s]
  Tick encoder_stamp = 0;             ///< time at which the encoders were sampled [us]
  S force = S(0);                     ///< strap tension from the load cell, >= 0 when taut [N]
  Tick force_stamp = kNoStamp;        ///< time the load cell was sampled [us] (kNoStamp: none)
  std::uint32_t faults = kFaultNone;  ///< FaultFlag bits reported by drivers and transports

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("time", &Measurements::time, "us", "controller clock at this period");
    v("theta1", &Measurements::theta1, "rad", "EM1 angle, positive lifts");
    v("theta2", &Measurements::theta2, "rad", "EM2 angle, positive lifts");
    v("w1", &Measurements::w1, "rad/s", "EM1 speed");
    v("w2", &Measurements::w2, "rad/s", "EM2 speed");
    v("encoder_stamp", &Measurements::encoder_stamp, "us",
      "time at which the encoders were sampled");
    v("force", &Measurements::force, "N", "strap tension from the load cell, >= 0 when taut");
    v("force_stamp", &Measurements::force_stamp, "us",
      "time the load cell was sampled (kNoStamp: none)");
    v("faults", &Measurements::faults, "-", "FaultFlag bits reported by drivers and transports");
  }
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

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, CSV/JSON where used). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("em1_mode", &Command::em1_mode, "-", "which EM1 set-point is active");
    v("em1_velocity", &Command::em1_velocity, "rad/s", "EM1 speed set-point (velocity mode)");
    v("em1_torque", &Command::em1_torque, "N m", "EM1 torque set-point (torque mode)");
    v("em2_torque", &Command::em2_torque, "N m", "EM2 torque set-point");
    v("brake_torque", &Command::brake_torque, "N m",
      "brake torque the controller wants, >= 0 (intent, for logs)");
    v("brake_angle", &Command::brake_angle, "rad",
      "brake servo angle command (what the servo receives)");
  }
};

/// Result of an actuator I/O call.
enum class IoStatus : std::uint8_t {
  kOk = 0,
  kTimeout = 1,  ///< the device did not answer in time
  kError = 2,    ///< the device answered with an error or garbage
  kNotOpen = 3,  ///< the device is not open / not activated
};

/// Name of an IoStatus ("ok", "timeout", ...).
constexpr const char* to_string(IoStatus s) noexcept {
  switch (s) {
    case IoStatus::kOk:
      return "ok";
    case IoStatus::kTimeout:
      return "timeout";
    case IoStatus::kError:
      return "error";
    case IoStatus::kNotOpen:
      return "not_open";
  }
  return "?";
}

/// Lifecycle states of an Actuator (ros2_control's primary states, without "finalized").
enum class LifecycleState : std::uint8_t {
  kUnconfigured = 0,  ///< constructed; devices not opened
  kInactive = 1,      ///< configured: devices open and checked, outputs not driven
  kActive = 2,        ///< read()/write() drive the hardware
  kError = 3,         ///< a transition or the hardware failed; see Actuator::error()
};

/// Name of a LifecycleState ("unconfigured", ...).
constexpr const char* to_string(LifecycleState s) noexcept {
  switch (s) {
    case LifecycleState::kUnconfigured:
      return "unconfigured";
    case LifecycleState::kInactive:
      return "inactive";
    case LifecycleState::kActive:
      return "active";
    case LifecycleState::kError:
      return "error";
  }
  return "?";
}

/// Why an actuator is in LifecycleState::kError: the status, the FaultFlag bits and a static,
/// human-readable cause (a string literal owned by the implementation; never formatted at run
/// time, so that the firmware needs no printf).
struct ActuatorError {
  IoStatus status = IoStatus::kOk;    ///< the I/O status that caused it
  std::uint32_t faults = kFaultNone;  ///< FaultFlag bits at the time
  const char* cause = "";             ///< e.g. "ODrive did not answer 'r vbus_voltage'"
};

/// What only a simulator knows: the plant's true state at the time of the last read(), for
/// logs and for tests. Hardware adapters do not fill it.
struct ActuatorTruth {
  double time = 0.0;              ///< simulation time [s]
  double x0 = 0.0;                ///< strap position at the drum [m]
  double v0 = 0.0;                ///< strap speed [m/s]
  double w1 = 0.0;                ///< EM1 speed [rad/s]
  double w2 = 0.0;                ///< EM2 speed [rad/s]
  double em1_contribution = 0.0;  ///< `r w1 / R1` [m/s]
  double em2_contribution = 0.0;  ///< `r w2 / R2` [m/s]
  double tau1 = 0.0;              ///< EM1 applied torque [N m]
  double tau2 = 0.0;              ///< EM2 applied torque [N m]
  double force = 0.0;             ///< true strap tension [N]
  double brake_angle = 0.0;       ///< servo angle actual [rad]
  double brake_torque = 0.0;      ///< brake torque magnitude applied [N m]
  bool brake_stuck = false;       ///< the brake holds (w2 = 0)
  double patient_y = 0.0;         ///< patient centre-of-mass height [m]
  double patient_yd = 0.0;        ///< patient centre-of-mass speed [m/s]
};

/// A dual-motor actuator seen from the controller.
///
/// Lifecycle: configure() (open and check the devices) -> activate() (start driving them) ->
/// read()/write() every period -> deactivate() (safe command, stop driving). A failed transition
/// or an implementation's set_error() moves to kError with a readable cause; clear_error()
/// returns to kUnconfigured. read() and write() outside kActive return IoStatus::kNotOpen and do
/// nothing, except that write() in kError calls on_error_period() (hardware re-asserts its safe
/// command there). Implementations own their devices (non-copyable); calls never throw and never
/// block longer than their configured deadlines.
template <typename S = double>
class Actuator {
 public:
  Actuator() = default;
  Actuator(const Actuator&) = delete;
  Actuator& operator=(const Actuator&) = delete;
  virtual ~Actuator() = default;

  /// kUnconfigured -> kInactive. @return the implementation's status (kError state unless kOk;
  /// kOk at once when already configured, kNotOpen in kError: clear_error() first).
  IoStatus configure() noexcept {
    if (state_ == LifecycleState::kError) return IoStatus::kNotOpen;
    if (state_ != LifecycleState::kUnconfigured) return IoStatus::kOk;
    return transition(on_configure(), LifecycleState::kInactive, "configure failed");
  }
  /// kInactive -> kActive.
  IoStatus activate() noexcept {
    if (state_ == LifecycleState::kActive) return IoStatus::kOk;
    if (state_ != LifecycleState::kInactive) return IoStatus::kNotOpen;
    return transition(on_activate(), LifecycleState::kActive, "activate failed");
  }
  /// kActive -> kInactive (the implementation writes its safe command first).
  IoStatus deactivate() noexcept {
    if (state_ != LifecycleState::kActive) return IoStatus::kNotOpen;
    return transition(on_deactivate(), LifecycleState::kInactive, "deactivate failed");
  }
  /// kError -> kUnconfigured (configure() again to use the actuator).
  void clear_error() noexcept {
    if (state_ != LifecycleState::kError) return;
    on_clear_error();
    error_ = ActuatorError{};
    state_ = LifecycleState::kUnconfigured;
  }

  /// Fills `out` with the newest measurements (kActive only). A status other than kOk means
  /// `out` must not be trusted; ControlLoop then reports kFaultCommLost to the controller.
  IoStatus read(Measurements<S>& out) noexcept {
    if (state_ != LifecycleState::kActive) return IoStatus::kNotOpen;
    return do_read(out);
  }
  /// Sends `cmd` to the drivers and the brake servo (kActive only).
  IoStatus write(const Command<S>& cmd) noexcept {
    if (state_ == LifecycleState::kError) on_error_period();
    if (state_ != LifecycleState::kActive) return IoStatus::kNotOpen;
    return do_write(cmd);
  }
  /// Faults currently reported (FaultFlag bits).
  virtual std::uint32_t faults() const noexcept = 0;
  /// The true plant state at the last read(), when the implementation is a simulator.
  /// @return false (and `out` untouched) for hardware.
  virtual bool truth(ActuatorTruth& out) const noexcept {
    (void)out;
    return false;
  }

  /// The lifecycle state.
  LifecycleState state() const noexcept { return state_; }
  /// Why the actuator is in kError (status kOk otherwise).
  const ActuatorError& error() const noexcept { return error_; }

 protected:
  /// Opens and checks the devices. Default: nothing to do.
  virtual IoStatus on_configure() noexcept { return IoStatus::kOk; }
  /// Starts driving the devices (enables drivers, feeds watchdogs). Default: nothing to do.
  virtual IoStatus on_activate() noexcept { return IoStatus::kOk; }
  /// Writes the safe command and stops driving. Default: nothing to do.
  virtual IoStatus on_deactivate() noexcept { return IoStatus::kOk; }
  /// Called by clear_error() before the state returns to kUnconfigured.
  virtual void on_clear_error() noexcept {}
  /// Called by write() in kError instead of do_write() (the command is ignored): hardware
  /// re-asserts its own safe command here every period. Default: nothing.
  virtual void on_error_period() noexcept {}
  /// The period's read (state is kActive).
  virtual IoStatus do_read(Measurements<S>& out) noexcept = 0;
  /// The period's write (state is kActive).
  virtual IoStatus do_write(const Command<S>& cmd) noexcept = 0;

  /// Moves to kError with `cause` (a string literal). For implementations that detect a
  /// failure outside a transition (a device that stopped answering for good).
  void set_error(IoStatus status, const char* cause, std::uint32_t faults = kFaultNone) noexcept {
    error_.status = status;
    error_.faults = faults;
    error_.cause = cause != nullptr ? cause : "";
    state_ = LifecycleState::kError;
  }
  /// Sets the state directly (simulators that are ready on construction).
  void force_state(LifecycleState s) noexcept { state_ = s; }

 private:
  IoStatus transition(IoStatus st, LifecycleState to, const char* what) noexcept {
    if (st == IoStatus::kOk) {
      state_ = to;
    } else if (state_ != LifecycleState::kError) {
      set_error(st, what, faults());
    }
    return st;
  }

  LifecycleState state_ = LifecycleState::kUnconfigured;
  ActuatorError error_{};
};

}  // namespace dualmotor
