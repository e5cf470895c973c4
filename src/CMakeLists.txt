# SPDX-License-Identifier: MIT
find_package(CLI11 REQUIRED)

if(NOT DUALMOTOR_BUILD_CLI)
  return()
endif()
add_executable(dualmotor_cli main.cpp)
set_target_properties(dualmotor_cli PROPERTIES OUTPUT_NAME dualmotor)
target_link_libraries(dualmotor_cli PRIVATE dualmotor::dualmotor dualmotor_dev_flags CLI11::CLI11)
install(TARGETS dualmotor_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
