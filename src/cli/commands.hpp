// SPDX-License-Identifier: MIT
#pragma once
// Subcommands of the `dualmotor` CLI that live in their own source files (src/cli/*.cpp). Each
// registers itself on the app and returns the function main() calls when it was parsed (an
// empty function when the subcommand is not available in this build).
#include <CLI/CLI.hpp>
#include <functional>

namespace dualmotor::cli {

/// What main() runs for a parsed subcommand; its result is the exit code.
using Runner = std::function<int()>;

/// `dualmotor virtual-prototype`: the lift controller over the real device protocols on
/// pseudo-terminals against simulated devices (src/cli/virtual_prototype.cpp).
Runner add_virtual_prototype(CLI::App& app);

/// `dualmotor campaign`: the Monte-Carlo fall-safety campaign on all local cores
/// (src/cli/campaign.cpp).
Runner add_campaign(CLI::App& app);

}  // namespace dualmotor::cli
