// SPDX-License-Identifier: MIT
// Placeholder: the subcommand is not built yet.
#include "cli/commands.hpp"

namespace dualmotor::cli {

Runner add_campaign(CLI::App& app) {
  (void)app;
  return {};
}

}  // namespace dualmotor::cli
