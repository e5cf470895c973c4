# SPDX-License-Identifier: MIT
cmake_minimum_required(VERSION 3.20)

file(STRINGS "${CMAKE_CURRENT_LIST_DIR}/VERSION" DUALMOTOR_VERSION LIMIT_COUNT 1)
project(dualmotor VERSION ${DUALMOTOR_VERSION} LANGUAGES CXX
        DESCRIPTION "Control library for dual-motor actuators (ceiling patient lift)")

# Top-level detection: when added with add_subdirectory, build only the library.
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(DUALMOTOR_IS_TOP_LEVEL ON)
else()
  set(DUALMOTOR_IS_TOP_LEVEL OFF)
endif()

option(DUALMOTOR_BUILD_TESTS "Build the test suites" ${DUALMOTOR_IS_TOP_LEVEL})
option(DUALMOTOR_BUILD_EXAMPLES "Build the C++ examples" ${DUALMOTOR_IS_TOP_LEVEL})
option(DUALMOTOR_BUILD_CLI "Build the dualmotor command-line program" ${DUALMOTOR_IS_TOP_LEVEL})
option(DUALMOTOR_BUILD_BENCHMARKS "Build the Google Benchmark suites" ${DUALMOTOR_IS_TOP_LEVEL})
option(DUALMOTOR_BUILD_PYTHON "Build the Python extension module" OFF)
option(DUALMOTOR_BUILD_DOCS "Add the 'docs' target (Doxygen)" ${DUALMOTOR_IS_TOP_LEVEL})
option(DUALMOTOR_WERROR "Treat compiler warnings as errors" OFF)
option(DUALMOTOR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DUALMOTOR_FUZZ "Build the libFuzzer harnesses in tests/fuzz (clang only; make fuzz)" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
include(cmake/DualmotorWarnings.cmake)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
if(DUALMOTOR_FUZZ)
  include(cmake/DualmotorFuzz.cmake)
endif()

# ---- the core library (header-centric; Eigen and the standard library only) ----
configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/dualmotor/version.hpp @ONLY)

add_library(dualmotor INTERFACE)
add_library(dualmotor::dualmotor ALIAS dualmotor)
target_compile_features(dualmotor INTERFACE cxx_std_17)
target_include_directories(dualmotor INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dualmotor INTERFACE Eigen3::Eigen)
set_target_properties(dualmotor PROPERTIES EXPORT_NAME dualmotor)

# Internal (not exported) target carrying the project's warning and sanitizer flags.
add_library(dualmotor_dev_flags INTERFACE)
dualmotor_set_warnings(dualmotor_dev_flags)
if(DUALMOTOR_SANITIZE)
  target_compile_options(dualmotor_dev_flags INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all
    # GCC's -Wmaybe-uninitialized gives false positives under the sanitizers' instrumentation
    # (e.g. inside libstdc++'s <regex>); the normal build keeps it.
    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  target_link_options(dualmotor_dev_flags INTERFACE -fsanitize=address,undefined)
endif()

# ---- install and package config ----
set(DUALMOTOR_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/dualmotor)
install(TARGETS dualmotor EXPORT dualmotorTargets)
install(DIRECTORY include/dualmotor DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/dualmotor/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dualmotor)
install(EXPORT dualmotorTargets NAMESPACE dualmotor:: DESTINATION ${DUALMOTOR_CMAKE_DIR})
configure_package_config_file(cmake/dualmotorConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/dualmotorConfig.cmake INSTALL_DESTINATION ${DUALMOTOR_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/dualmotorConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/dualmotorConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/dualmotorConfigVersion.cmake
        DESTINATION ${DUALMOTOR_CMAKE_DIR})

# ---- everything else ----
# src/ holds the simulator-side library (scenarios, experiments) and the CLI; the tests, the
# benchmarks and the Python module link that library when it is built.
if(DUALMOTOR_BUILD_CLI OR DUALMOTOR_BUILD_EXAMPLES OR DUALMOTOR_BUILD_TESTS OR
   DUALMOTOR_BUILD_PYTHON OR DUALMOTOR_BUILD_BENCHMARKS)
  add_subdirectory(src)
endif()
if(DUALMOTOR_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(DUALMOTOR_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(DUALMOTOR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DUALMOTOR_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(DUALMOTOR_BUILD_PYTHON)
  add_subdirectory(bindings)
endif()
if(DUALMOTOR_BUILD_DOCS)
  add_subdirectory(docs)
endif()
