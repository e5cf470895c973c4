// SPDX-License-Identifier: MIT
// Compiled with -fno-exceptions -fno-rtti: the firmware build of the core, float and double.
#include <dualmotor/dualmotor.hpp>

namespace {
template <typename S>
S exercise() {
  const auto p = dualmotor::prototype_params<S>();
  const dualmotor::Dynamics<S> dyn(p, S(1));
  typename dualmotor::Dynamics<S>::Vec2 q(S(0.1), S(2));
  dualmotor::DynamicsInput<S> in;
  in.tau2 = S(0.5);
  const auto qd = dyn.derivative(q, in);
  const auto caps = dualmotor::capabilities(p);
  return qd(0) + caps.hf_max_force + (p.validate().ok() ? S(1) : S(0));
}
}  // namespace

float dualmotor_noexcept_model_float() { return exercise<float>(); }
double dualmotor_noexcept_model_double() { return exercise<double>(); }
