# SPDX-License-Identifier: MIT
# DUALMOTOR_FUZZ: libFuzzer harnesses (tests/fuzz). Requires clang (libFuzzer ships with it);
# everything built in that tree gets coverage instrumentation plus ASan and UBSan, and the
# harness executables link libFuzzer's main. Used by scripts/fuzz.sh (`make fuzz`).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "DUALMOTOR_FUZZ needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14); "
                      "the compiler is ${CMAKE_CXX_COMPILER_ID}")
endif()
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                    -fno-sanitize-recover=undefined -g)
add_link_options(-fsanitize=address,undefined)
