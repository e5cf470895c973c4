// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Umbrella header of the simulator (real-time parts; CSV output is in recorder_io.hpp).

#include "dualmotor/sim/brake.hpp"
#include "dualmotor/sim/drivers.hpp"
#include "dualmotor/sim/line_friction.hpp"
#include "dualmotor/sim/noise.hpp"
#include "dualmotor/sim/patient.hpp"
#include "dualmotor/sim/plant.hpp"
#include "dualmotor/sim/recorder.hpp"
#include "dualmotor/sim/runner.hpp"
#include "dualmotor/sim/scenario.hpp"
#include "dualmotor/sim/sensors.hpp"
#include "dualmotor/sim/sim_params.hpp"
#include "dualmotor/sim/simulated_actuator.hpp"
