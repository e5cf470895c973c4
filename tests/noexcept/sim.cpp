// SPDX-License-Identifier: MIT
// Compiled with -fno-exceptions -fno-rtti: every simulator template for float and double.
#include <dualmotor/sim/sim.hpp>

namespace {
template <typename S>
S exercise() {
  using namespace dualmotor::sim;
  static SimulatedActuator<S> sim(prototype_sim_config(7));
  dualmotor::Command<S> cmd;
  cmd.em2_torque = S(0.1);
  cmd.brake_angle = S(1);
  sim.write(cmd);
  sim.advance(S(0.004));
  dualmotor::Measurements<S> m;
  sim.read(m);
  static Recorder<S> rec(4, 1);
  const S extra[1] = {S(1)};
  rec.record(sim, 1, extra, 1);
  Trajectory traj;
  traj.add(0.0, 1.0, 0.0);
  double y = 0, v = 0, a = 0;
  traj.evaluate(0.5, y, v, a);
  return m.force + rec.value(0, kColX0) + S(y) + (sim.config().validate().ok() ? S(1) : S(0));
}
}  // namespace

float dualmotor_noexcept_sim_float() { return exercise<float>(); }
double dualmotor_noexcept_sim_double() { return exercise<double>(); }
