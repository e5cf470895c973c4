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

/// Most memory a run's log may take [bytes] (the scenario is refused beyond it).
inline constexpr double kMaxLogBytes = 2.0 * 1024 * 1024 * 1024;
/// Most physics steps a run may take (about ten minutes of computing).
inline constexpr double kMaxPhysicsSteps = 2e8;

/// The resources a run of `s` needs: its log (one row per control period) and its physics
/// steps. "" when both are within kMaxLogBytes and kMaxPhysicsSteps, else a message with the
/// estimates and the fields to change (a within-range scenario may still need tens of GB).
std::string scenario_cost_error(const Scenario& s);

/// docs/csv_columns.md: a Markdown table of every column of a scenario run's CSV log (number,
/// name, unit, meaning), generated from visit_recorder_columns() and visit_runner_columns(), the
/// lists that also name and fill the columns.
std::string csv_columns_markdown();

}  // namespace dualmotor::sim
