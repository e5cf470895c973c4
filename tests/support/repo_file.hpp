// SPDX-License-Identifier: MIT
#pragma once
// The path of a file in the source tree, from the source directory CMake passes to the tests
// (DUALMOTOR_SOURCE_DIR; __FILE__ is relative when a compiler cache rewrites paths).
#include <string>

namespace dualmotor::test {

inline std::string repo_file(const std::string& rel) {
  return std::string(DUALMOTOR_SOURCE_DIR) + "/" + rel;
}

}  // namespace dualmotor::test
