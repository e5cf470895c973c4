# SPDX-License-Identifier: MIT
# libFuzzer harnesses (DUALMOTOR_FUZZ=ON, clang; see cmake/DualmotorFuzz.cmake). One executable
# per harness; seed corpora in corpus/<harness>/. Run them with `make fuzz` / `make fuzz-smoke`.
# Only the parsers under test are compiled (not the whole simulator library), so that the smoke
# run's build stays short.
find_package(nlohmann_json 3 REQUIRED)

set(src ${PROJECT_SOURCE_DIR}/src)
file(GLOB scenario_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/scenarios/*.json)
list(SORT scenario_files)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_scenarios.cpp)
add_custom_command(
  OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} "-DOUT=${embedded}" "-DFILES=${scenario_files}"
          -P ${src}/embed_scenarios.cmake
  DEPENDS ${scenario_files} ${src}/embed_scenarios.cmake
  VERBATIM)
add_library(dualmotor_fuzz_parsers STATIC ${src}/scenario_io.cpp ${src}/robot_io.cpp ${embedded})
target_include_directories(dualmotor_fuzz_parsers PUBLIC ${src})
target_link_libraries(dualmotor_fuzz_parsers PUBLIC dualmotor::dualmotor
                      PRIVATE nlohmann_json::nlohmann_json dualmotor_dev_flags)

set(DUALMOTOR_FUZZ_HARNESSES
    fuzz_scenario_json fuzz_robot_json fuzz_odrive_reply fuzz_frame_decoder fuzz_lift_step)
add_custom_target(fuzz_all)
foreach(h IN LISTS DUALMOTOR_FUZZ_HARNESSES)
  add_executable(${h} ${h}.cpp)
  target_link_libraries(${h} PRIVATE dualmotor::dualmotor dualmotor_dev_flags)
  target_link_options(${h} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_all ${h})
endforeach()
target_link_libraries(fuzz_scenario_json PRIVATE dualmotor_fuzz_parsers)
target_link_libraries(fuzz_robot_json PRIVATE dualmotor_fuzz_parsers)
