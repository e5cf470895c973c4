// SPDX-License-Identifier: MIT
// libFuzzer harness: robot description JSON (src/robot_io.cpp). Any text gives a valid robot or
// an error naming the origin; never an exception or a crash. A robot that loads validates, and
// robot_to_json() reads back as the same robot.
#include <string>

#include "dualmotor_sim/robot_io.hpp"
#include "fuzz_common.hpp"

using dualmotor::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const dualmotor::sim::RobotLoad r = dualmotor::sim::parse_robot(text, "fuzz.json");
  if (!r.ok) {
    require(!r.error.empty(), "a refused robot carries a message");
    require(r.error.rfind("fuzz.json", 0) == 0, "the message names the file");
    return 0;
  }
  require(r.robot.lift.validate().ok(), "an accepted robot's lift config validates");
  const std::string again = dualmotor::sim::robot_to_json(r.robot);
  const dualmotor::sim::RobotLoad r2 = dualmotor::sim::parse_robot(again, "again.json");
  require(r2.ok, "a written robot reads back");
  std::string diff;
  require(dualmotor::sim::same_robot(r.robot, r2.robot, &diff), "the round trip is exact");
  return 0;
}
