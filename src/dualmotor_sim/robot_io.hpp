// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Robot description files (JSON): the controller's LiftConfig (actuator, brake and servo
/// calibration, limits, tuning) and the simulated plant's true mechanics (SimConfig), read and
/// written through the structs' field lists (dualmotor/core/fields.hpp). Not real-time.

#include <string>
#include <vector>

#include "dualmotor/control/lift_model.hpp"
#include "dualmotor/sim/sim_params.hpp"
#include "dualmotor/sim/simulated_actuator.hpp"

namespace dualmotor::sim {

/// One robot: what its controller is told (lift) and what the simulated plant really is (sim).
struct Robot {
  std::string name = "prototype";                             ///< short identifier
  std::string notes;                                          ///< free text: sources, assumptions
  LiftConfig<double> lift = LiftConfig<double>::prototype();  ///< the controller's view
  SimConfig sim = prototype_sim_config();                     ///< the simulated plant's truth
};

/// The paper's prototype: LiftConfig::prototype() and prototype_sim_config().
Robot prototype_robot();

/// Outcome of loading a robot: the robot, or one message per line naming the JSON path.
struct RobotLoad {
  bool ok = false;    ///< true when `robot` is valid
  std::string error;  ///< what is wrong and where (when !ok)
  Robot robot;        ///< the robot (meaningful when ok)
};

/// Parses robot JSON text; `origin` (a file name) prefixes the messages. Syntax, duplicate and
/// unknown keys, types, the double range, then LiftConfig::validate() and SimConfig::validate().
/// Missing `lift` fields take LiftConfig::for_actuator(actuator, algorithm)'s values, missing
/// `sim.plant.actuator` fields the controller's actuator, other missing `sim` fields SimConfig's
/// defaults. `check = false` skips the two validate() calls (tests that write every field).
RobotLoad parse_robot(const std::string& text, const std::string& origin, bool check = true);

/// Reads and parses the robot file `path` (an unreadable file is an error, not a throw).
RobotLoad load_robot_file(const std::string& path);

/// The robot as JSON text (every field; `sim.plant.actuator` only where it differs from
/// `lift.actuator`); parse_robot() reads it back bit-identical.
std::string robot_to_json(const Robot& r);

/// Writes robot_to_json(r) to `path`; false (and `error`) when it cannot.
bool save_robot_file(const Robot& r, const std::string& path, std::string& error);

/// True when every field of `a` and `b` is identical (doubles bit for bit); otherwise
/// `difference` (when given) names the first differing field's path.
bool same_robot(const Robot& a, const Robot& b, std::string* difference = nullptr);

/// docs/parameters.md: one table per struct of the robot file (JSON path, unit, the value in
/// each of `robots`, description), generated from the field lists.
std::string parameters_markdown(const std::vector<const Robot*>& robots);

}  // namespace dualmotor::sim
