// SPDX-License-Identifier: MIT
// Compiled with -fno-exceptions -fno-rtti: every force-controller preset for float and double.
#include <dualmotor/control/force_control.hpp>

namespace {
template <typename S>
S exercise_force_control() {
  const auto p = dualmotor::prototype_params<S>();
  const dualmotor::ForceAlgorithm all[] = {dualmotor::ForceAlgorithm::kOpenLoop,
                                           dualmotor::ForceAlgorithm::kFrictionComp,
                                           dualmotor::ForceAlgorithm::kFrictionCompOffset,
                                           dualmotor::ForceAlgorithm::kPid,
                                           dualmotor::ForceAlgorithm::kDob,
                                           dualmotor::ForceAlgorithm::kFrictionOffsetDob};
  S acc = S(0);
  for (auto a : all) {
    const auto cfg = dualmotor::ForceControlConfig<S>::preset(a, p);
    dualmotor::ForceController<S> fc(cfg, dualmotor::Kinematics<S>(p));
    fc.reset();
    fc.set_offset_active(true);
    dualmotor::ForceControlInput<S> in;
    in.force_desired = S(200);
    in.force_measured = S(190);
    in.force_new = true;
    in.force_age = S(0.01);
    const auto out = fc.step(in, S(0.004));
    acc += out.em2_torque + out.em1_velocity + (cfg.validate().ok() ? S(1) : S(0));
  }
  dualmotor::ForceController<S> def;
  acc += def.step(dualmotor::ForceControlInput<S>{}, S(0.001)).em2_torque;
  return acc;
}
}  // namespace

float dualmotor_noexcept_force_control_float() { return exercise_force_control<float>(); }
double dualmotor_noexcept_force_control_double() { return exercise_force_control<double>(); }
