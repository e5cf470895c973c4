// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// The simulator's "true" friction on one motor line: the core's load-dependent LuGre model
/// (core/friction.hpp) behind the plant's small friction interface, with an off switch for
/// frictionless (conservative) tests.

#include "dualmotor/core/friction.hpp"
#include "dualmotor/core/validation.hpp"

/// @defgroup sim Simulator
/// The simulated lift: plant, patient, drivers, sensors, the simulated Actuator, the recorder.

namespace dualmotor::sim {

/// One line's friction: LuGre (`Fc`, `Fs`, Stribeck speed, bristles `sigma0`, `sigma1`, viscous
/// `b`, dry torque per newton of strap force `mu_load`) at the motor shaft. The load is the
/// strap tension: in the planetary differential both lines transmit torques proportional to it.
/// @ingroup sim
struct LineFrictionConfig {
  bool enabled = false;         ///< false: frictionless line (no torque, no state)
  LuGreConfig<double> lugre{};  ///< the model's parameters (used when enabled)

  /// Appends every invalid field (prefix `section`); nothing to check when disabled.
  void validate(Validation& v, const char* section) const noexcept {
    if (enabled) lugre.validate(v, section);
  }
};

/// State and update of one line's friction (double precision, see docs/simulator.md).
/// @ingroup sim
class LineFriction {
 public:
  LineFriction() = default;
  /// Uses `cfg` (which should pass its validate()).
  explicit LineFriction(const LineFrictionConfig& cfg) noexcept
      : enabled_(cfg.enabled), model_(cfg.lugre) {}

  /// Bristles relaxed (z = 0), torque 0. @rt_safe
  void reset() noexcept {
    model_.reset();
    torque_ = 0.0;
  }
  /// Advances over `dt` at the (frozen) speed `w` [rad/s] with mesh load `load` [N]; returns the
  /// step's mean friction torque [N m], signed with `w` (the plant subtracts it). @rt_safe
  double step(double w, double load, double dt) noexcept {
    torque_ = enabled_ ? model_.step(w, load, dt) : 0.0;
    return torque_;
  }
  /// Torque returned by the last step [N m]. @rt_safe
  double torque() const noexcept { return torque_; }
  /// Bristle deflection z [rad]. @rt_safe
  double bristle() const noexcept { return enabled_ ? model_.z() : 0.0; }
  /// Energy stored in the bristles, `sigma0 z^2 / 2` [J]. @rt_safe
  double stored_energy() const noexcept { return enabled_ ? model_.stored_energy() : 0.0; }
  /// Sliding friction torque at constant speed `w` and load [N m]. @rt_safe
  double steady_state_torque(double w, double load) const noexcept {
    return enabled_ ? model_.steady_state_torque(w, load) : 0.0;
  }
  /// True when the line has friction.
  bool enabled() const noexcept { return enabled_; }

 private:
  bool enabled_ = false;
  LuGre<double> model_{};
  double torque_ = 0.0;
};

}  // namespace dualmotor::sim
