// SPDX-License-Identifier: MIT
// `dualmotor robot`: checks robot files' checksums, and re-stamps them after an intentional edit
// (or after a lift config field was added, which changes every robot's checksum).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.hpp"

namespace dualmotor::cli {
namespace {

struct RobotArgs {
  std::vector<std::string> stamp;
  std::vector<std::string> check;
};

int run(const RobotArgs& a) {
  int rc = 0;
  for (const std::string& f : a.check) {
    const sim::RobotLoad l = sim::load_robot_file(f);
    if (l.ok) {
      std::printf("%s: checksum %s verified\n", f.c_str(), sim::checksum_text(l.checksum).c_str());
    } else {
      std::fprintf(stderr, "dualmotor: %s\n", l.error.c_str());
      rc = 2;
    }
  }
  for (const std::string& f : a.stamp) {
    const sim::RobotStamp s = sim::stamp_robot_file(f);
    if (!s.ok) {
      std::fprintf(stderr, "dualmotor: %s\n", s.error.c_str());
      rc = 2;
    } else if (s.changed) {
      std::printf("%s: stamped %s\n", f.c_str(), sim::checksum_text(s.checksum).c_str());
    } else {
      std::printf("%s: checksum %s already current\n", f.c_str(),
                  sim::checksum_text(s.checksum).c_str());
    }
  }
  return rc;
}

}  // namespace

Runner add_robot(CLI::App& app) {
  auto args = std::make_shared<RobotArgs>();
  CLI::App* c = app.add_subcommand(
      "robot", "Robot files' checksums: verify them (--check) or re-stamp them (--stamp)");
  c->add_option("--check", args->check,
                "Robot files to verify (exit 2 when one does not load or its checksum differs)")
      ->expected(1, -1);
  c->add_option("--stamp", args->stamp,
                "Robot files to re-stamp in place with the CRC-32 of their lift configuration "
                "(after an intentional edit; the robot must otherwise load)")
      ->expected(1, -1);
  c->require_option(1, 2);
  return [args] { return run(*args); };
}

}  // namespace dualmotor::cli
