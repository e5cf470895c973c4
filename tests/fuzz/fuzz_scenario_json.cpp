// SPDX-License-Identifier: MIT
// libFuzzer harness: scenario JSON (src/scenario_io.cpp). Any text must give either a valid
// scenario or an error that names the origin; never an exception, a crash or a hang. A scenario
// that loads must validate and must survive a write/read round trip unchanged.
#include <string>

#include "dualmotor_sim/scenario_io.hpp"
#include "fuzz_common.hpp"

using dualmotor::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const dualmotor::sim::ScenarioLoad r = dualmotor::sim::parse_scenario(text, "fuzz.json");
  if (!r.ok) {
    require(!r.error.empty(), "a refused scenario carries a message");
    require(r.error.rfind("fuzz.json", 0) == 0, "the message names the file");
    return 0;
  }
  require(r.error.empty(), "an accepted scenario carries no error");
  require(r.scenario.validate().ok(), "an accepted scenario validates");
  const std::string again = dualmotor::sim::scenario_to_json(r.scenario);
  const dualmotor::sim::ScenarioLoad r2 = dualmotor::sim::parse_scenario(again, "again.json");
  require(r2.ok, "a written scenario reads back");
  require(dualmotor::sim::scenario_to_json(r2.scenario) == again, "the round trip is exact");
  return 0;
}
