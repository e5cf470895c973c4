// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// `SimulatedActuator<S>`: the simulated lift behind the `Actuator<S>` interface, with fault
/// injection hooks for tests.

#include <cmath>
#include <cstdint>
#include <limits>

#include "dualmotor/actuator.hpp"
#include "dualmotor/clock.hpp"
#include "dualmotor/core/time.hpp"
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
  std::uint64_t seed = 1;     ///< noise seed (same seed -> bit-identical run)
  Tick clock_offset = 0;      ///< controller clock at simulation time 0 [us] (uptime tests)
  bool clock_wrap32 = false;  ///< stamps pass through a wrapping 32-bit microsecond counter
                              ///< extended with TickExtender, as on a microcontroller

  /// Every invalid field.
  Validation validate() const noexcept {
    Validation v = plant.validate();
    v.range("sim", "clock_offset", static_cast<double>(clock_offset), 0.0, 4.0e18, false, false,
            "must lie in [0, 4e18] us");
    encoder1.validate(v, "sim.encoder1");
    encoder2.validate(v, "sim.encoder2");
    load_cell.validate(v, "sim.load_cell");
    return v;
  }

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, robot files, docs/parameters.md). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("plant", &SimConfig::plant, "-", "mechanics, drivers, brake, patient");
    v("encoder1", &SimConfig::encoder1, "-", "EM1 (RE40: 500 CPT x4)");
    v("encoder2", &SimConfig::encoder2, "-", "EM2 (AMT-class, 8192 counts/rev)");
    v("load_cell", &SimConfig::load_cell, "-", "HX711-class strap load cell");
    v("seed", &SimConfig::seed, "-", "noise seed (same seed -> bit-identical run)");
    v("clock_offset", &SimConfig::clock_offset, "us",
      "controller clock at simulation time 0 (uptime tests)");
    v("clock_wrap32", &SimConfig::clock_wrap32, "-",
      "stamps pass through a wrapping 32-bit microsecond counter extended with TickExtender, as on "
      "a microcontroller");
  }
};

/// The sensors a fault can be injected into.
/// @ingroup sim
enum class SensorId : int {
  kEncoder1 = 0,  ///< EM1 encoder
  kEncoder2 = 1,  ///< EM2 encoder
  kLoadCell = 2,  ///< strap load cell
};

/// The simulated lift as an `Actuator<S>`. It is ready on construction (state kActive: a
/// simulator has no devices to open); the lifecycle calls work as on hardware (deactivate()
/// makes read()/write() return kNotOpen until activate()).
///
/// `write()` stores the command (it acts from the next physics step; the servo angle enters
/// its delay line), `advance(dt_control)` runs `round(dt_control / dt)` physics steps (at least
/// one) and samples the sensors after each (SimulatedClock::sleep_until() calls advance_to()),
/// `read()` returns what the sensors have published by now, each value with its own integer
/// stamp on the controller clock (`clock_offset` + simulation time, optionally through a
/// wrapping 32-bit counter). The physics is double precision whatever `S` is (see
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

  /// Back to t = 0 (same seed: the same run again); faults and sensor hooks cleared; kActive.
  void reset() noexcept {
    this->force_state(LifecycleState::kActive);
    ext_ = TickExtender(static_cast<std::uint32_t>(cfg_.clock_offset), cfg_.clock_offset);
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

  /// Same as read() but const and whatever the lifecycle state (recorders, tests). @rt_safe
  void measure(Measurements<S>& out) const noexcept {
    const double t = plant_.time();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    out.time = stamp(t);
    SensorSample s;
    if (enc1_.read(t, s)) {
      out.theta1 = S(nan_[0] ? nan : s.value);
      out.w1 = S(nan_[0] ? nan : s.rate);
      out.encoder_stamp = stamp(s.stamp);
    }
    if (enc2_.read(t, s)) {
      out.theta2 = S(nan_[1] ? nan : s.value);
      out.w2 = S(nan_[1] ? nan : s.rate);
      const Tick k = stamp(s.stamp);
      if (k < out.encoder_stamp) out.encoder_stamp = k;
    }
    if (cell_.read(t, s)) {
      out.force = S(nan_[2] ? nan : s.value);
      out.force_stamp = stamp(s.stamp);
    } else {
      out.force = S(nan_[2] ? nan : 0.0);
      out.force_stamp = kNoStamp;  // nothing converted yet
    }
    out.faults = faults();
  }

  /// The controller clock at simulation time `t` [s]: `clock_offset + round(t * 1e6)` us, or
  /// its image through a wrapping 32-bit counter and the TickExtender. @rt_safe
  Tick stamp(double t) const noexcept {
    const Tick k = cfg_.clock_offset + static_cast<Tick>(std::llround(t * 1e6));
    if (!cfg_.clock_wrap32) return k;
    return ext_.past(static_cast<std::uint32_t>(k));
  }
  /// The controller clock now [us] (SimulatedClock::now()). @rt_safe
  Tick now() const noexcept { return stamp(plant_.time()); }

  /// Runs the physics until the controller clock reaches `deadline` [us] (at least one physics
  /// step when it lies ahead; nothing when it has passed). @rt_safe
  void advance_to(Tick deadline) noexcept {
    const Tick ahead = deadline - now();
    if (ahead <= 0) return;
    advance_steps(std::llround(static_cast<double>(ahead) * 1e-6 / cfg_.plant.dt));
  }

  /// The true state (simulator only). @rt_safe
  bool truth(ActuatorTruth& out) const noexcept override {
    const Plant& p = plant_;
    out.time = p.time();
    out.x0 = p.x0();
    out.v0 = p.v0();
    out.w1 = p.w1();
    out.w2 = p.w2();
    out.em1_contribution = p.em1_contribution();
    out.em2_contribution = p.em2_contribution();
    out.tau1 = p.tau1();
    out.tau2 = p.tau2();
    out.force = p.strap_tension();
    out.brake_angle = p.servo().angle();
    out.brake_torque = p.brake_torque();
    out.brake_stuck = p.stuck();
    out.patient_y = p.patient().y();
    out.patient_yd = p.patient().yd();
    return true;
  }

  /// Sends `cmd` to the simulated drivers and servo (whatever the lifecycle state; tests).
  /// @rt_safe
  void apply(const Command<S>& cmd) noexcept {
    last_ = cmd;
    PlantCommand c;
    c.em1_velocity_mode = cmd.em1_mode == Em1Mode::kVelocity;
    c.em1_velocity = static_cast<double>(cmd.em1_velocity);
    c.em1_torque = static_cast<double>(cmd.em1_torque);
    c.em2_torque = static_cast<double>(cmd.em2_torque);
    c.brake_angle = static_cast<double>(cmd.brake_angle);
    plant_.set_command(c);
  }

  /// Faults currently reported (FaultFlag bits). @rt_safe
  std::uint32_t faults() const noexcept override {
    return injected_ | (powered_ ? 0u : static_cast<std::uint32_t>(kFaultPowerLoss));
  }

  /// Runs the physics for one control period `dt_control` [s] with the last command. @rt_safe
  void advance(S dt_control) noexcept {
    const double ratio = static_cast<double>(dt_control) / cfg_.plant.dt;
    advance_steps(std::isfinite(ratio) ? std::llround(ratio) : 1);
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

 protected:
  /// Fills `out` with the sensors' newest published samples. @rt_safe
  IoStatus do_read(Measurements<S>& out) noexcept override {
    measure(out);
    return IoStatus::kOk;
  }
  /// Sends `cmd` to the simulated drivers and servo. @rt_safe
  IoStatus do_write(const Command<S>& cmd) noexcept override {
    apply(cmd);
    return IoStatus::kOk;
  }

 private:
  void advance_steps(long long n) noexcept {
    if (n < 1) n = 1;
    for (long long k = 0; k < n; ++k) {
      plant_.step();
      sample_sensors();
      if (cfg_.clock_wrap32) {
        ext_.extend(static_cast<std::uint32_t>(
            cfg_.clock_offset + static_cast<Tick>(std::llround(plant_.time() * 1e6))));
      }
    }
  }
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
  TickExtender ext_{};
};

/// The simulated lift's clock: now() is its controller clock, sleep_until() runs its physics up
/// to the deadline (so a ControlLoop over a SimulatedActuator runs as fast as the CPU allows, in
/// lockstep with simulated time).
/// @ingroup sim
template <typename S = double>
class SimulatedClock final : public Clock {
 public:
  /// The clock of `sim` (which outlives it).
  explicit SimulatedClock(SimulatedActuator<S>& sim) noexcept : sim_(sim) {}
  /// The simulated controller clock [us]. @rt_safe
  Tick now() noexcept override { return sim_.now(); }
  /// Advances the plant to `deadline`. @rt_safe
  bool sleep_until(Tick deadline) noexcept override {
    sim_.advance_to(deadline);
    return true;
  }

 private:
  SimulatedActuator<S>& sim_;
};

}  // namespace dualmotor::sim
