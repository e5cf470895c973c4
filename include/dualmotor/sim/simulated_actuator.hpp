// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// `SimulatedActuator<S>`: the simulated lift behind the `Actuator<S>` interface, with fault
/// injection hooks for tests.

#include <cmath>
#include <cstdint>
#include <limits>

#include "dualmotor/actuator.hpp"
#include "dualmotor/sim/plant.hpp"
#include "dualmotor/sim/sensors.hpp"

namespace dualmotor::sim {

/// Everything the simulated lift needs: the plant and its sensors.
/// @ingroup sim
struct SimConfig {
  PlantConfig plant{};                               ///< mechanics, drivers, brake, patient
  EncoderConfig encoder1{2000.0, 1000.0, 0.0, 0.0};  ///< EM1 (RE40: 500 CPT x4)
  EncoderConfig encoder2{8192.0, 1000.0, 0.0, 0.0};  ///< EM2 (AMT-class, 8192 counts/rev)
  LoadCellConfig load_cell{};                        ///< HX711-class strap load cell
  std::uint64_t seed = 1;  ///< noise seed (same seed -> bit-identical run)

  /// Every invalid field.
  Validation validate() const noexcept {
    Validation v = plant.validate();
    encoder1.validate(v, "sim.encoder1");
    encoder2.validate(v, "sim.encoder2");
    load_cell.validate(v, "sim.load_cell");
    return v;
  }
};

/// The sensors a fault can be injected into.
/// @ingroup sim
enum class SensorId : int {
  kEncoder1 = 0,  ///< EM1 encoder
  kEncoder2 = 1,  ///< EM2 encoder
  kLoadCell = 2,  ///< strap load cell
};

/// The simulated lift as an `Actuator<S>`.
///
/// `write()` stores the command (it acts from the next physics step; the servo angle enters
/// its delay line), `advance(dt_control)` runs `round(dt_control / dt)` physics steps (at least
/// one) and samples the sensors after each, `read()` returns what the sensors have published by
/// now, each value with its own stamp. The physics is double precision whatever `S` is (see
/// docs/simulator.md); `S` is the controller's scalar.
///
/// Fault hooks: `inject_faults()` (kFaultEm1Driver / kFaultEm2Driver also disable that driver's
/// bridge, kFaultBrake leaves the servo limp, the other bits are reported only),
/// `set_power(false)` (power loss: drivers and servo off, kFaultPowerLoss), `freeze_sensor()`
/// (no new samples: stale stamps), `nan_sensor()` (the sensor reads NaN).
/// @ingroup sim
template <typename S = double>
class SimulatedActuator final : public Actuator<S> {
 public:
  /// Builds the lift from `cfg` (which should pass cfg.validate()) and resets it.
  explicit SimulatedActuator(const SimConfig& cfg) noexcept
      : cfg_(cfg),
        plant_(cfg.plant),
        enc1_(cfg.encoder1),
        enc2_(cfg.encoder2),
        cell_(cfg.load_cell, cfg.seed) {
    reset();
  }

  /// Back to t = 0 (same seed: the same run again); faults and sensor hooks cleared.
  void reset() noexcept {
    plant_.reset();
    enc1_.reset();
    enc2_.reset();
    cell_.reset();
    injected_ = kFaultNone;
    powered_ = true;
    for (bool& b : nan_) b = false;
    enc1_.freeze(false);
    enc2_.freeze(false);
    cell_.freeze(false);
    last_ = Command<S>{};
    last_.brake_angle = S(cfg_.plant.brake.initial_angle);
    apply_power();
    enc1_.update(0.0, cfg_.plant.dt, plant_.theta1());  // the encoders sample at t = 0
    enc2_.update(0.0, cfg_.plant.dt, plant_.theta2());
  }

  /// Fills `out` with the sensors' newest published samples. @rt_safe
  IoStatus read(Measurements<S>& out) noexcept override {
    measure(out);
    return IoStatus::kOk;
  }

  /// Same as read() but const (for recorders and tests). @rt_safe
  void measure(Measurements<S>& out) const noexcept {
    const double t = plant_.time();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    out.time = S(t);
    SensorSample s;
    if (enc1_.read(t, s)) {
      out.theta1 = S(nan_[0] ? nan : s.value);
      out.w1 = S(nan_[0] ? nan : s.rate);
      out.encoder_stamp = S(s.stamp);
    }
    if (enc2_.read(t, s)) {
      out.theta2 = S(nan_[1] ? nan : s.value);
      out.w2 = S(nan_[1] ? nan : s.rate);
      if (S(s.stamp) < out.encoder_stamp) out.encoder_stamp = S(s.stamp);
    }
    if (cell_.read(t, s)) {
      out.force = S(nan_[2] ? nan : s.value);
      out.force_stamp = S(s.stamp);
    } else {
      out.force = S(nan_[2] ? nan : 0.0);
      out.force_stamp = S(-1);  // nothing converted yet
    }
    out.faults = faults();
  }

  /// Sends `cmd` to the simulated drivers and servo. @rt_safe
  IoStatus write(const Command<S>& cmd) noexcept override {
    last_ = cmd;
    PlantCommand c;
    c.em1_velocity_mode = cmd.em1_mode == Em1Mode::kVelocity;
    c.em1_velocity = static_cast<double>(cmd.em1_velocity);
    c.em1_torque = static_cast<double>(cmd.em1_torque);
    c.em2_torque = static_cast<double>(cmd.em2_torque);
    c.brake_angle = static_cast<double>(cmd.brake_angle);
    plant_.set_command(c);
    return IoStatus::kOk;
  }

  /// Faults currently reported (FaultFlag bits). @rt_safe
  std::uint32_t faults() const noexcept override {
    return injected_ | (powered_ ? 0u : static_cast<std::uint32_t>(kFaultPowerLoss));
  }

  /// Runs the physics for one control period `dt_control` [s] with the last command. @rt_safe
  void advance(S dt_control) noexcept {
    const double ratio = static_cast<double>(dt_control) / cfg_.plant.dt;
    long n = std::isfinite(ratio) ? std::lround(ratio) : 1;
    if (n < 1) n = 1;
    for (long k = 0; k < n; ++k) {
      plant_.step();
      sample_sensors();
    }
  }

  /// Adds fault bits (see the class comment for their effect). @rt_safe
  void inject_faults(std::uint32_t bits) noexcept {
    injected_ |= bits;
    apply_power();
  }
  /// Removes fault bits. @rt_safe
  void clear_faults(std::uint32_t bits) noexcept {
    injected_ &= ~bits;
    apply_power();
  }
  /// Power on/off (off: both drivers and the servo lose power; kFaultPowerLoss). @rt_safe
  void set_power(bool on) noexcept {
    powered_ = on;
    apply_power();
  }
  /// Freezes (true) or releases a sensor. @rt_safe
  void freeze_sensor(SensorId id, bool on) noexcept {
    if (id == SensorId::kEncoder1) enc1_.freeze(on);
    if (id == SensorId::kEncoder2) enc2_.freeze(on);
    if (id == SensorId::kLoadCell) cell_.freeze(on);
  }
  /// Makes a sensor read NaN (true) or normal again. @rt_safe
  void nan_sensor(SensorId id, bool on) noexcept { nan_[static_cast<int>(id)] = on; }

  double time() const noexcept { return plant_.time(); }             ///< simulation time [s]
  const Plant& plant() const noexcept { return plant_; }             ///< the true state
  Plant& plant() noexcept { return plant_; }                         ///< the plant (scenario hooks)
  const Command<S>& last_command() const noexcept { return last_; }  ///< last write()
  const SimConfig& config() const noexcept { return cfg_; }          ///< parameters

 private:
  void apply_power() noexcept {
    PlantPower p;
    p.em1 = powered_ && (injected_ & kFaultEm1Driver) == 0;
    p.em2 = powered_ && (injected_ & kFaultEm2Driver) == 0;
    p.servo = powered_ && (injected_ & kFaultBrake) == 0;
    plant_.set_power(p);
  }
  void sample_sensors() noexcept {
    const double t = plant_.time(), dt = cfg_.plant.dt;
    enc1_.update(t, dt, plant_.theta1());
    enc2_.update(t, dt, plant_.theta2());
    cell_.update(t, dt, plant_.strap_tension());
  }

  SimConfig cfg_;
  Plant plant_;
  Encoder enc1_, enc2_;
  LoadCell cell_;
  std::uint32_t injected_ = kFaultNone;
  bool powered_ = true;
  bool nan_[3] = {false, false, false};
  Command<S> last_{};
};

}  // namespace dualmotor::sim
