// SPDX-License-Identifier: MIT
// Compiled with -fno-exceptions -fno-rtti: every friction model for float and double.
#include <dualmotor/core/friction.hpp>

namespace {
template <typename S>
S exercise_friction() {
  const dualmotor::TanhFriction<S> tanh_model;
  const dualmotor::CoulombViscous<S> coulomb;
  const dualmotor::Stribeck<S> stribeck;
  dualmotor::LuGre<S> lugre;
  lugre.reset();
  S acc = tanh_model.torque(S(2), S(100)) + coulomb.torque(S(-1), S(0)) +
          stribeck.torque(S(0.5), S(50)) + lugre.step(S(1), S(100), S(0.004)) +
          lugre.steady_state_torque(S(1), S(100)) + lugre.torque(S(1), S(100)) +
          tanh_model.max_torque(S(1000), S(300)) + coulomb.max_torque(S(0), S(1)) +
          stribeck.max_torque(S(1), S(1)) + lugre.max_torque(S(1), S(1));
  const S w[3] = {S(1), S(-2), S(3)};
  const S load[3] = {S(10), S(20), S(30)};
  const S tau[3] = {S(0.1), S(-0.2), S(0.3)};
  const auto fit = dualmotor::fit_tanh_friction(w, load, tau, 3, S(1));
  acc += fit.params.b + (tanh_model.validate().ok() ? S(1) : S(0)) +
         (lugre.config().validate().ok() ? S(1) : S(0)) + (stribeck.validate().ok() ? S(1) : S(0)) +
         (coulomb.validate().ok() ? S(1) : S(0));
  return acc;
}
}  // namespace

float dualmotor_noexcept_friction_float() { return exercise_friction<float>(); }
double dualmotor_noexcept_friction_double() { return exercise_friction<double>(); }
