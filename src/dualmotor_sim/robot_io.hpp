// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Robot description files (JSON): the controller's LiftConfig (actuator, brake and servo
/// calibration, limits, tuning) and the simulated plant's true mechanics (SimConfig), read and
/// written through the structs' field lists (dualmotor/core/fields.hpp). Not real-time.

#include <cstdint>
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

  /// The field list (core/fields.hpp): the Python attributes come from it. The robot file's
  /// top-level keys are read by robot_io.cpp with their own rules (name required, notes a
  /// string or a list of lines, lift and sim through their own field lists, the checksum).
  template <typename V>
  static void visit_fields(V&& v) {
    v("name", &Robot::name, "-", "short identifier");
    v("notes", &Robot::notes, "-", "free text: sources and assumptions");
    v("lift", &Robot::lift, "-", "LiftConfig: the controller's view");
    v("sim", &Robot::sim, "-", "SimConfig: the simulated plant's true mechanics");
  }
};

/// The paper's prototype: LiftConfig::prototype() and prototype_sim_config().
Robot prototype_robot();

/// How a robot's `checksum` (the CRC-32 of its lift configuration, config_checksum(), written
/// "0x" + 8 hex digits; docs/robots.md) is treated when the robot is read.
enum class ChecksumRule {
  kRequire,       ///< present and equal to robot_checksum() (the default everywhere)
  kAllowMissing,  ///< as kRequire, but a robot without one loads, with RobotLoad::warning set
  kIgnore,        ///< not verified, not required (re-stamping a file; fuzzing the deeper code)
};

/// Outcome of loading a robot: the robot, or one message per line naming the JSON path.
struct RobotLoad {
  bool ok = false;             ///< true when `robot` is valid
  std::string error;           ///< what is wrong and where (when !ok)
  std::string warning;         ///< accepted with a reservation (an unstamped robot), else empty
  Robot robot;                 ///< the robot (meaningful when ok)
  bool stamped = false;        ///< the text carries a well-formed `checksum`
  std::uint32_t stamp = 0;     ///< that checksum (when stamped)
  std::uint32_t checksum = 0;  ///< robot_checksum(robot) (when the fields were read)
};

/// Parses robot JSON text; `origin` (a file name) prefixes the messages. Syntax, duplicate and
/// unknown keys, types, the double range, then the checksum (per `rule`), LiftConfig::validate()
/// and SimConfig::validate(). Missing `lift` fields take LiftConfig::for_actuator(actuator,
/// algorithm)'s values, missing `sim.plant.actuator` fields the controller's actuator, other
/// missing `sim` fields SimConfig's defaults. `check = false` skips the two validate() calls and
/// the checksum (tests that write every field, including invalid values).
RobotLoad parse_robot(const std::string& text, const std::string& origin, bool check = true,
                      ChecksumRule rule = ChecksumRule::kRequire);

/// Reads and parses the robot file `path` (an unreadable file is an error, not a throw).
RobotLoad load_robot_file(const std::string& path, ChecksumRule rule = ChecksumRule::kRequire);

/// The checksum a robot file carries: config_checksum(r.lift), the CRC-32 of the controller's
/// configuration as the firmware stores it (LiftConfig<float>: every value as its float bit
/// pattern), so the host and the firmware agree on one number. name, notes and sim (the
/// simulated plant, never loaded into a controller) are not covered.
std::uint32_t robot_checksum(const Robot& r);

/// `c` as a robot file writes it: "0x" and 8 lower-case hex digits.
std::string checksum_text(std::uint32_t c);

/// Outcome of stamp_robot_text() / stamp_robot_file().
struct RobotStamp {
  bool ok = false;             ///< stamped (or already correct)
  std::string error;           ///< why not (when !ok)
  bool changed = false;        ///< the text had no checksum or another one
  std::string text;            ///< the stamped text (when ok)
  std::uint32_t checksum = 0;  ///< the checksum now in the text (when ok)
};

/// Writes robot_checksum() of the robot in `text` into its `checksum` (replacing the value, or
/// appending the key as the object's last member) and leaves every other byte as it is. The
/// robot must otherwise load (every check but the checksum): an invalid robot is not stamped.
RobotStamp stamp_robot_text(const std::string& text, const std::string& origin);

/// stamp_robot_text() on the file `path`, rewritten in place (through a temporary file and a
/// rename) when the checksum changes.
RobotStamp stamp_robot_file(const std::string& path);

/// The robot as JSON text (every field; `sim.plant.actuator` only where it differs from
/// `lift.actuator`; the checksum last); parse_robot() reads it back bit-identical.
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
