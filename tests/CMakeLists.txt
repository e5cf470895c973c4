# SPDX-License-Identifier: MIT
find_package(Catch2 2.13 REQUIRED)
include(Catch)

# Catch2's main, compiled once.
add_library(dualmotor_test_main STATIC support/catch_main.cpp support/alloc_counter.cpp)
target_link_libraries(dualmotor_test_main PUBLIC Catch2::Catch2 dualmotor::dualmotor dualmotor_dev_flags)
target_include_directories(dualmotor_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(dualmotor_test_main PUBLIC DUALMOTOR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Every tests/test_*.cpp is one test executable; each Catch2 test case becomes a CTest test.
file(GLOB DUALMOTOR_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src IN LISTS DUALMOTOR_TEST_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE dualmotor_test_main)
  if(TARGET dualmotor_sim)
    target_link_libraries(${name} PRIVATE dualmotor_sim)
  endif()
  if(TARGET dualmotor_hw)
    target_link_libraries(${name} PRIVATE dualmotor_hw)
  endif()
  # The fault-injection campaign's binaries (test_fault*) also carry the label "fault".
  set(labels "unit")
  if(name MATCHES "^test_fault")
    set(labels "unit;fault")
  endif()
  catch_discover_tests(${name} TEST_PREFIX "${name}:" PROPERTIES LABELS "${labels}")
  # Long randomised runs are tagged [.stress] (hidden from the default run) and get a label.
  file(READ ${src} content)
  string(FIND "${content}" "[.stress]" has_stress)
  if(NOT has_stress EQUAL -1)
    add_test(NAME ${name}:stress COMMAND ${name} "[stress]")
    set_tests_properties(${name}:stress PROPERTIES LABELS "stress"
                         ENVIRONMENT "DUALMOTOR_TEST_CASES=200000")
  endif()
endforeach()

# Firmware tests (cross-compiled images run in QEMU; labelled "firmware", skipped where the
# toolchain or QEMU is missing).
if(EXISTS ${PROJECT_SOURCE_DIR}/firmware/tests.cmake)
  include(${PROJECT_SOURCE_DIR}/firmware/tests.cmake)
endif()

# The core must compile without exceptions and RTTI, for float and double (firmware build).
# Each area adds a translation unit under tests/noexcept/ that instantiates its blocks.
file(GLOB DUALMOTOR_NOEXCEPT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/noexcept/*.cpp)
add_library(dualmotor_core_noexcept OBJECT ${DUALMOTOR_NOEXCEPT_SOURCES})
target_link_libraries(dualmotor_core_noexcept PRIVATE dualmotor::dualmotor dualmotor_dev_flags)
target_compile_options(dualmotor_core_noexcept PRIVATE -fno-exceptions -fno-rtti)
