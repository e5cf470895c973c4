// SPDX-License-Identifier: MIT
// docs/parameters.md is generated from the field lists: this test fails when it is out of date
// (DUALMOTOR_UPDATE_DOCS=1 rewrites it).
#include <catch2/catch.hpp>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "dualmotor_sim/robot_io.hpp"
#include "support/repo_file.hpp"

using namespace dualmotor::sim;

namespace {
using dualmotor::test::repo_file;
}  // namespace

TEST_CASE("docs/parameters.md is the generated parameter table", "[robot][docs]") {
  const RobotLoad alt = load_robot_file(repo_file("robots/alt_333_16.json"));
  REQUIRE(alt.ok);
  const Robot proto = prototype_robot();
  const std::string text = parameters_markdown({&proto, &alt.robot});
  CHECK(text.find("| `R1` | - | 600 | 333 |") != std::string::npos);
  CHECK(text.find("### `sim.plant.friction2.lugre`") != std::string::npos);
  const std::string path = repo_file("docs/parameters.md");
  const char* update = std::getenv("DUALMOTOR_UPDATE_DOCS");
  if (update != nullptr && std::string(update) == "1") {
    std::ofstream(path, std::ios::binary) << text;
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  INFO(
      "regenerate: DUALMOTOR_UPDATE_DOCS=1 tests/test_robot_params, or dualmotor parameters "
      "--robot robots/alt_333_16.json > docs/parameters.md");
  const std::string file = ss.str();
  std::size_t line = 1, i = 0;
  while (i < file.size() && i < text.size() && file[i] == text[i]) line += file[i++] == '\n';
  INFO("docs/parameters.md differs from the generated table at line " << line);
  CHECK((file == text));
}
