// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Assistance force controllers (paper Fig. "controller" a-e), one composable block.
///
/// INTERFACE SKELETON: the types and signatures below are the contract used by the lift
/// controller; the implementation (friction compensation, nullspace offset, PID, DOB) is filled
/// in by the control-blocks work.

#include <cstdint>

#include "dualmotor/core/kinematics.hpp"
#include "dualmotor/core/validation.hpp"

namespace dualmotor {

/// The paper's five assistance controllers and the recommended combination.
enum class ForceAlgorithm : std::uint8_t {
  kOpenLoop = 0,             ///< a) `tau2 = F_d r / R2`
  kFrictionComp = 1,         ///< b) a + friction compensation (paper tanh model)
  kFrictionCompOffset = 2,   ///< c) b + EM1 nullspace speed offset
  kPid = 3,                  ///< d) feedforward + PID on the load-cell force
  kDob = 4,                  ///< e) disturbance observer with a Q-filter
  kFrictionOffsetDob = 5,    ///< b + c + e combined
};

/// Inputs of a force controller for one control period.
template <typename S = double>
struct ForceControlInput {
  S force_desired = S(0);   ///< desired strap force F_d (the unloading force) [N]
  S force_measured = S(0);  ///< newest load-cell value [N]
  S force_age = S(0);       ///< age of that value, `time - force_stamp` (>= 0) [s]
  bool force_new = false;   ///< true on the first period in which this value is seen
  S v0 = S(0);              ///< output (strap) speed [m/s]
  S w1 = S(0);              ///< EM1 speed [rad/s]
  S w2 = S(0);              ///< EM2 speed [rad/s]
};

/// Outputs of a force controller for one control period.
template <typename S = double>
struct ForceControlOutput {
  S em2_torque = S(0);       ///< EM2 torque command, within the configured limit [N m]
  S em1_velocity = S(0);     ///< EM1 speed set-point [rad/s] (0 unless the offset is used)
  S friction_torque = S(0);  ///< friction compensation included in em2_torque [N m]
  S feedback_force = S(0);   ///< PID correction or DOB estimate d_hat, at the strap [N]
  bool saturated = false;    ///< true when em2_torque was limited this period
};

}  // namespace dualmotor
