// SPDX-License-Identifier: MIT
// Both umbrella headers compile in the firmware configuration (-fno-exceptions -fno-rtti).
#include <dualmotor/dualmotor.hpp>
#include <dualmotor/sim/sim.hpp>

int dualmotor_noexcept_umbrella() { return dualmotor::kVersionMajor; }
