// SPDX-License-Identifier: MIT
// Uses the installed dualmotor package: validates the prototype, prints its HF force, and runs
// one period of the lift controller (which, with no measurements yet, holds the safe state).
#include <cmath>
#include <cstdio>

#include <dualmotor/dualmotor.hpp>

int main() {
  const auto params = dualmotor::prototype_params<double>();
  if (!params.validate().ok()) return 1;
  const auto caps = dualmotor::capabilities(params);
  const auto cfg = dualmotor::LiftConfig<double>::prototype();
  if (!cfg.validate().ok()) return 1;
  dualmotor::LiftController<double> lift(cfg);
  const dualmotor::Command<double> cmd = lift.step({}, {}, 0.004);
  std::printf("dualmotor %s: HF max force %.0f N; first command em2_torque %.3f N m\n",
              dualmotor::kVersion, caps.hf_max_force, cmd.em2_torque);
  return std::isfinite(cmd.em2_torque) && caps.hf_max_force > 0.0 ? 0 : 1;
}
