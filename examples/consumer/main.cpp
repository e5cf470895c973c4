// SPDX-License-Identifier: MIT
// Uses the installed dualmotor package: validates the prototype and prints its HF force.
#include <cstdio>

#include <dualmotor/dualmotor.hpp>

int main() {
  const auto params = dualmotor::prototype_params<double>();
  if (!params.validate().ok()) return 1;
  const auto caps = dualmotor::capabilities(params);
  std::printf("dualmotor %s: HF max force %.0f N\n", dualmotor::kVersion, caps.hf_max_force);
  return caps.hf_max_force > 0.0 ? 0 : 1;
}
