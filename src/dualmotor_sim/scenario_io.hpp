// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Scenario files: JSON <-> sim::Scenario, with error messages that name the field path, and the
/// scenarios embedded in the library at build time (examples/scenarios/*.json).

#include <string>
#include <vector>

#include "dualmotor/sim/scenario.hpp"

namespace dualmotor::sim {

/// Outcome of loading a scenario: the scenario, or a message saying what is wrong and where.
struct ScenarioLoad {
  bool ok = false;    ///< true when `scenario` is valid
  std::string error;  ///< one problem per line, each naming its field path (when !ok)
  Scenario scenario;  ///< the scenario (meaningful when ok)
};

/// Parses scenario JSON text. `origin` (a file name or "builtin:NAME") prefixes the messages.
/// Checks the syntax, the types, unknown and missing fields, then Scenario::validate().
ScenarioLoad parse_scenario(const std::string& text, const std::string& origin);

/// Reads and parses the scenario file `path` (an unreadable file is an error, not a throw).
ScenarioLoad load_scenario_file(const std::string& path);

/// The embedded scenario `name` (see builtin_scenario_names()); unknown names are an error
/// that lists the known ones.
ScenarioLoad builtin_scenario(const std::string& name);

/// Names of the embedded scenarios, sorted.
std::vector<std::string> builtin_scenario_names();

/// JSON text of the embedded scenario `name`; empty when unknown.
std::string builtin_scenario_text(const std::string& name);

/// The scenario as JSON text (every field written; parse_scenario() reads it back unchanged).
std::string scenario_to_json(const Scenario& s);

/// Parses a force-controller identifier ("open_loop", "friction_comp", "friction_comp_offset",
/// "pid", "dob", "friction_offset_dob", or a paper letter "a".."e"); false when unknown.
bool parse_algorithm(const std::string& name, ForceAlgorithm& out);

}  // namespace dualmotor::sim
