# SPDX-License-Identifier: MIT
# dualmotor_sim: the simulator-side library (scenario files, experiments, writers), always built
# when src/ is added (the tests and the Python module link it); the `dualmotor` CLI on top.
find_package(nlohmann_json 3 REQUIRED)

# ---- the scenario files, embedded at build time (regenerated when a file changes) ----
file(GLOB DUALMOTOR_SCENARIO_FILES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/examples/scenarios/*.json)
list(SORT DUALMOTOR_SCENARIO_FILES)
set(DUALMOTOR_EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_scenarios.cpp)
add_custom_command(
  OUTPUT ${DUALMOTOR_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} "-DOUT=${DUALMOTOR_EMBEDDED}" "-DFILES=${DUALMOTOR_SCENARIO_FILES}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_scenarios.cmake
  DEPENDS ${DUALMOTOR_SCENARIO_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_scenarios.cmake
  COMMENT "Embedding ${CMAKE_CURRENT_LIST_DIR}/../examples/scenarios/*.json"
  VERBATIM)

file(GLOB DUALMOTOR_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM DUALMOTOR_SIM_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(dualmotor_sim STATIC ${DUALMOTOR_SIM_SOURCES} ${DUALMOTOR_EMBEDDED})
target_include_directories(dualmotor_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dualmotor_sim PUBLIC dualmotor::dualmotor
                      PRIVATE nlohmann_json::nlohmann_json dualmotor_dev_flags)
set_target_properties(dualmotor_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Device adapters, transports and the Linux platform layer (dualmotor_hw), and the virtual
# prototype (simulated devices over pseudo-terminals).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/hw/CMakeLists.txt)
  add_subdirectory(hw)
endif()

if(NOT DUALMOTOR_BUILD_CLI)
  return()
endif()
find_package(CLI11 REQUIRED)
file(GLOB DUALMOTOR_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(dualmotor_cli main.cpp ${DUALMOTOR_CLI_SOURCES})
set_target_properties(dualmotor_cli PROPERTIES OUTPUT_NAME dualmotor)
target_link_libraries(dualmotor_cli PRIVATE dualmotor::dualmotor dualmotor_sim dualmotor_dev_flags
                      nlohmann_json::nlohmann_json
                      CLI11::CLI11)
target_include_directories(dualmotor_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
if(TARGET dualmotor_hw)
  target_link_libraries(dualmotor_cli PRIVATE dualmotor_hw)
endif()
install(TARGETS dualmotor_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(DUALMOTOR_BUILD_TESTS)
  enable_testing()  # the root enables testing only after adding src/
  include(${CMAKE_CURRENT_SOURCE_DIR}/cli_tests.cmake)
endif()
