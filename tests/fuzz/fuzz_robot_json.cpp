// SPDX-License-Identifier: MIT
// libFuzzer harness: robot description JSON (src/robot_io.cpp). Any text gives a valid robot or
// an error naming the origin; never an exception or a crash. The text is read twice: with the
// checksum required (the loader as shipped), and with it ignored, so that mutated inputs, whose
// checksum is almost never right, still reach the field readers and validate(). A robot that
// loads validates; robot_to_json() writes it stamped, and that reads back, checksum verified,
// as the same robot; stamping the input gives a text that loads with the checksum required.
#include <string>

#include "dualmotor_sim/robot_io.hpp"
#include "fuzz_common.hpp"

using dualmotor::fuzz::require;
using dualmotor::sim::ChecksumRule;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const dualmotor::sim::RobotLoad strict = dualmotor::sim::parse_robot(text, "fuzz.json");
  const dualmotor::sim::RobotLoad r =
      dualmotor::sim::parse_robot(text, "fuzz.json", true, ChecksumRule::kIgnore);
  if (!strict.ok) {
    require(!strict.error.empty(), "a refused robot carries a message");
    require(strict.error.rfind("fuzz.json", 0) == 0, "the message names the file");
  } else {
    require(r.ok, "a robot accepted with its checksum is accepted without it");
    require(strict.stamped && strict.stamp == strict.checksum, "accepted: the checksum matched");
  }
  if (!r.ok) {
    require(!r.error.empty(), "a refused robot carries a message");
    require(r.error.rfind("fuzz.json", 0) == 0, "the message names the file");
    return 0;
  }
  require(r.robot.lift.validate().ok(), "an accepted robot's lift config validates");
  const std::string again = dualmotor::sim::robot_to_json(r.robot);
  const dualmotor::sim::RobotLoad r2 = dualmotor::sim::parse_robot(again, "again.json");
  require(r2.ok, "a written robot reads back, its checksum verified");
  std::string diff;
  require(dualmotor::sim::same_robot(r.robot, r2.robot, &diff), "the round trip is exact");
  const dualmotor::sim::RobotStamp s = dualmotor::sim::stamp_robot_text(text, "fuzz.json");
  if (s.ok) {
    require(dualmotor::sim::parse_robot(s.text, "stamped.json").ok, "a stamped robot loads");
  }
  return 0;
}
