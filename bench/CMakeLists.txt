# SPDX-License-Identifier: MIT
# Google Benchmark suites. `make bench` runs them in a Release build and writes JSON under
# build/release/bench/; `make test` runs each once (one iteration) as a smoke test.
find_package(benchmark REQUIRED)

add_library(dualmotor_bench_support STATIC support/bench_alloc.cpp)
target_link_libraries(dualmotor_bench_support PUBLIC dualmotor::dualmotor benchmark::benchmark)
target_include_directories(dualmotor_bench_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

file(GLOB DUALMOTOR_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src IN LISTS DUALMOTOR_BENCH_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE dualmotor_bench_support benchmark::benchmark_main
                                        dualmotor_dev_flags)
  if(TARGET dualmotor_sim)
    target_link_libraries(${name} PRIVATE dualmotor_sim)
  endif()
  if(DUALMOTOR_BUILD_TESTS)
    add_test(NAME ${name}:smoke COMMAND ${name} --benchmark_min_time=0)
    set_tests_properties(${name}:smoke PROPERTIES LABELS "bench-smoke")
  endif()
endforeach()
