// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Umbrella header: the whole real-time core (model and control blocks). The simulator has its
/// own umbrella, `dualmotor/sim/sim.hpp`.

#include "dualmotor/actuator.hpp"
#include "dualmotor/control/brake.hpp"
#include "dualmotor/control/fall.hpp"
#include "dualmotor/control/filters.hpp"
#include "dualmotor/control/force_control.hpp"
#include "dualmotor/control/fsm.hpp"
#include "dualmotor/control/lift_controller.hpp"
#include "dualmotor/control/pid.hpp"
#include "dualmotor/control/safety.hpp"
#include "dualmotor/control/weighing.hpp"
#include "dualmotor/core/capabilities.hpp"
#include "dualmotor/core/dynamics.hpp"
#include "dualmotor/core/friction.hpp"
#include "dualmotor/core/kinematics.hpp"
#include "dualmotor/core/params.hpp"
#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/validation.hpp"
#include "dualmotor/version.hpp"
