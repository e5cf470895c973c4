# SPDX-License-Identifier: MIT
# dualmotor_hw: the POSIX platform layer (termios serial, monotonic clock, real-time helpers,
# pseudo-terminals) and the virtual prototype's device emulators. The device drivers themselves
# are header-only in include/dualmotor/hw/ (shared with the firmware).
add_library(dualmotor_hw STATIC
  posix_serial.cpp
  monotonic_clock.cpp
  realtime.cpp
  pty.cpp
  loop_runner.cpp
  virtual/odrive_emulator.cpp
  virtual/virtual_prototype.cpp)
target_include_directories(dualmotor_hw PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
find_package(Threads REQUIRED)
target_link_libraries(dualmotor_hw
  PUBLIC dualmotor::dualmotor Threads::Threads util
  PRIVATE dualmotor_dev_flags)
set_target_properties(dualmotor_hw PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The `dualmotor virtual-prototype` subcommand (the CLI is built after this directory).
if(DUALMOTOR_BUILD_TESTS AND DUALMOTOR_BUILD_CLI)
  enable_testing()
  add_test(NAME cli:virtual_prototype_fall
           COMMAND dualmotor_cli virtual-prototype --scenario fall --duration 8)
  set_tests_properties(cli:virtual_prototype_fall PROPERTIES LABELS "cli"
    PASS_REGULAR_EXPRESSION "Against the direct simulation: modes identical")
  add_test(NAME cli:virtual_prototype_json
           COMMAND dualmotor_cli virtual-prototype --scenario fall --duration 3 --json --no-compare)
  set_tests_properties(cli:virtual_prototype_json PROPERTIES LABELS "cli"
    PASS_REGULAR_EXPRESSION "\"link_budget\"")
  add_test(NAME cli:virtual_prototype_bad_scenario
           COMMAND dualmotor_cli virtual-prototype --scenario nope)
  set_tests_properties(cli:virtual_prototype_bad_scenario PROPERTIES LABELS "cli" WILL_FAIL TRUE)
  add_test(NAME cli:virtual_prototype_bad_duration
           COMMAND dualmotor_cli virtual-prototype --duration -1)
  set_tests_properties(cli:virtual_prototype_bad_duration PROPERTIES LABELS "cli" WILL_FAIL TRUE)
  add_test(NAME cli:virtual_prototype_budget
           COMMAND dualmotor_cli virtual-prototype --scenario fall --duration 1 --checksum)
  set_tests_properties(cli:virtual_prototype_budget PROPERTIES LABELS "cli" WILL_FAIL TRUE)
endif()
