// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Umbrella header: the whole real-time core.

#include "dualmotor/actuator.hpp"
#include "dualmotor/core/capabilities.hpp"
#include "dualmotor/core/dynamics.hpp"
#include "dualmotor/core/kinematics.hpp"
#include "dualmotor/core/params.hpp"
#include "dualmotor/core/scalar.hpp"
#include "dualmotor/core/validation.hpp"
#include "dualmotor/version.hpp"
