// SPDX-License-Identifier: MIT
// Minimal example: check a parameter set, then compute what the actuator can do.
#include <cstdio>

#include <dualmotor/dualmotor.hpp>

int main() {
  auto params = dualmotor::prototype_params<double>();
  params.R2 = -18.0;  // a mistake, to show the validation report
  const dualmotor::Validation v = params.validate();
  char msg[512];
  v.format(msg, sizeof msg);
  std::printf("invalid parameters are reported, not thrown:\n  %s\n", msg);

  params = dualmotor::prototype_params<double>();
  const auto caps = dualmotor::capabilities(params);
  std::printf("HS nominal force %.1f N at %.2f m/s\n", caps.hs_nominal_force,
              caps.hs_nominal_speed);
  return 0;
}
