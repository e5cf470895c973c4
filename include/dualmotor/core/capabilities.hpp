// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Force, speed and inertia capabilities of an actuator, computed from its parameters.

#include <algorithm>

#include "dualmotor/core/dynamics.hpp"

namespace dualmotor {

/// What the actuator can do at its output in each mode (paper Table "specs"), computed from
/// motor, driver and gearbox limits with the lossless model (friction not deducted).
/// @ingroup core
template <typename S = double>
struct Capabilities {
  S hf_max_force = S(0);          ///< HF: peak force, EM1 (driver and gearbox limits) [N]
  S hf_continuous_force = S(0);   ///< HF: force at EM1's continuous torque [N]
  S hf_loaded_speed = S(0);       ///< HF: speed at the peak force [m/s]
  S hf_no_load_speed = S(0);      ///< HF: speed at zero force [m/s]
  S hf_reflected_inertia = S(0);  ///< HF: `I1 R1^2 / r^2` [kg]
  S hs_nominal_force = S(0);      ///< HS: force at EM2's continuous torque [N]
  S hs_peak_force = S(0);         ///< HS: force at EM2's peak torque [N]
  S hs_nominal_speed = S(0);      ///< HS: speed at the nominal force [m/s]
  S hs_peak_speed = S(0);         ///< HS: speed at the peak force [m/s]
  S hs_reflected_inertia = S(0);  ///< HS: `I2 R2^2 / r^2` [kg]
  S brake_max_force = S(0);       ///< strap force the fully closed brake holds, `R2 tau_B / r` [N]

  /// The field list: `v(name, member pointer, unit, doc)` for every field, in order
  /// (bindings, docs). Never called in a control step.
  template <typename V>
  static void visit_fields(V&& v) {
    v("hf_max_force", &Capabilities::hf_max_force, "N",
      "HF: peak force, EM1 (driver and gearbox limits)");
    v("hf_continuous_force", &Capabilities::hf_continuous_force, "N",
      "HF: force at EM1's continuous torque");
    v("hf_loaded_speed", &Capabilities::hf_loaded_speed, "m/s", "HF: speed at the peak force");
    v("hf_no_load_speed", &Capabilities::hf_no_load_speed, "m/s", "HF: speed at zero force");
    v("hf_reflected_inertia", &Capabilities::hf_reflected_inertia, "kg",
      "HF: EM1's inertia at the strap, I1 R1^2 / r^2");
    v("hs_nominal_force", &Capabilities::hs_nominal_force, "N",
      "HS: force at EM2's continuous torque");
    v("hs_peak_force", &Capabilities::hs_peak_force, "N", "HS: force at EM2's peak torque");
    v("hs_nominal_speed", &Capabilities::hs_nominal_speed, "m/s", "HS: speed at the nominal force");
    v("hs_peak_speed", &Capabilities::hs_peak_speed, "m/s", "HS: speed at the peak force");
    v("hs_reflected_inertia", &Capabilities::hs_reflected_inertia, "kg",
      "HS: EM2's inertia at the strap, I2 R2^2 / r^2");
    v("brake_max_force", &Capabilities::brake_max_force, "N",
      "strap force the fully closed brake holds, R2 tau_B / r");
  }
};

/// Computes the capabilities of `p` (which should pass `p.validate()`).
/// @ingroup core
template <typename S>
Capabilities<S> capabilities(const ActuatorParams<S>& p) noexcept {
  const Dynamics<S> dyn(p);
  Capabilities<S> c;
  const S tau1_max = p.em1.usable_peak_torque();
  c.hf_max_force = tau1_max * p.R1 / p.r;
  c.hf_continuous_force = std::min(p.em1.continuous_torque, tau1_max) * p.R1 / p.r;
  c.hf_loaded_speed = p.em1.max_speed_at(tau1_max) * p.r / p.R1;
  c.hf_no_load_speed = p.em1.no_load_speed() * p.r / p.R1;
  c.hf_reflected_inertia = dyn.reflected_inertia_em1();
  c.hs_nominal_force = p.em2.continuous_torque * p.R2 / p.r;
  c.hs_peak_force = p.em2.usable_peak_torque() * p.R2 / p.r;
  c.hs_nominal_speed = p.em2.max_speed_at(p.em2.continuous_torque) * p.r / p.R2;
  c.hs_peak_speed = p.em2.max_speed_at(p.em2.usable_peak_torque()) * p.r / p.R2;
  c.hs_reflected_inertia = dyn.reflected_inertia_em2();
  c.brake_max_force = p.brake.max_torque * p.R2 / p.r;
  return c;
}

}  // namespace dualmotor
