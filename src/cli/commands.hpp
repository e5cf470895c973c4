// SPDX-License-Identifier: MIT
#pragma once
// Subcommands of the `dualmotor` CLI that live in their own source files (src/cli/*.cpp). Each
// registers itself on the app and returns the function main() calls when it was parsed (an
// empty function when the subcommand is not available in this build).
#include <CLI/CLI.hpp>
#include <functional>

#include "dualmotor_sim/robot_io.hpp"

namespace dualmotor::cli {

/// What main() runs for a parsed subcommand; its result is the exit code.
using Runner = std::function<int()>;

/// `dualmotor virtual-prototype`: the lift controller over the real device protocols on
/// pseudo-terminals against simulated devices (src/cli/virtual_prototype.cpp). `robot` (read
/// when the runner runs, after `--robot FILE` was loaded into it) gives the controller's
/// configuration and the simulated devices' mechanics.
Runner add_virtual_prototype(CLI::App& app, const sim::Robot& robot);

/// `dualmotor campaign`: the Monte-Carlo fall-safety campaign on all local cores
/// (src/cli/campaign.cpp). `robot` (read when the runner runs) is the nominal hardware the
/// campaign samples around.
Runner add_campaign(CLI::App& app, const sim::Robot& robot);

/// `dualmotor robot --check FILE... | --stamp FILE...`: verifies robot files' checksums, or
/// re-stamps them in place (src/cli/robot.cpp; docs/robots.md).
Runner add_robot(CLI::App& app);

}  // namespace dualmotor::cli
