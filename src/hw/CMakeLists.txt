# NOTE (temporary): other engineers share this tree. Build only in build/hwvp; commit only your own
# files with `git add <paths>` (never -A/-a/stash/reset). See the note at the top of docs/hardware.md.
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
