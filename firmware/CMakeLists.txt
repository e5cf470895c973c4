# SPDX-License-Identifier: MIT
# Cortex-M4F firmware images of dualmotor (a separate project: configure with the toolchain file
# cmake/arm-none-eabi.cmake; scripts/firmware.sh does everything).
#   bench    QEMU mps2-an386: LiftController<float> on an in-image scenario, instruction counts,
#            semihosting output and exit status (a test image; CTest runs it in QEMU)
#   pil      QEMU mps2-an386: the processor-in-the-loop image (ControlLoop + LiftTask +
#            LiftController over the frame link on UART0; the host side is src/pil)
#   wdt      QEMU mps2-an386: the CMSDK watchdog resets a hung MCU, which boots into the safe
#            state (semihosting test image)
#   stm32f4  STM32F405/407 register-level board layer and control loop (built, not run)
cmake_minimum_required(VERSION 3.20)
project(dualmotor_firmware LANGUAGES C CXX ASM)

if(NOT CMAKE_CROSSCOMPILING)
  message(FATAL_ERROR "configure with -DCMAKE_TOOLCHAIN_FILE=${CMAKE_CURRENT_SOURCE_DIR}/cmake/arm-none-eabi.cmake")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "build type" FORCE)
endif()

option(DUALMOTOR_FW_TEST_IMAGES "build the semihosting test images (bench)" ON)
set(DUALMOTOR_FW_EIGEN_DIR /usr/include/eigen3 CACHE PATH "Eigen 3 headers")
set(DUALMOTOR_FW_QEMU qemu-system-arm CACHE FILEPATH "QEMU for the test images")

set(FW_ROOT ${CMAKE_CURRENT_SOURCE_DIR})
set(FW_COMMON_SOURCES ${FW_ROOT}/common/startup.S ${FW_ROOT}/common/runtime.cpp
                      ${FW_ROOT}/common/systick_clock.cpp)

# One firmware image: sources, board directory (linker script <board>/<ld>), extra flags.
function(dualmotor_fw_image name board ld)
  add_executable(${name} ${ARGN} ${FW_COMMON_SOURCES})
  set_target_properties(${name} PROPERTIES SUFFIX ".elf")
  target_compile_features(${name} PRIVATE cxx_std_17)
  set_target_properties(${name} PROPERTIES CXX_EXTENSIONS OFF)
  target_include_directories(${name} PRIVATE ${FW_ROOT}/common ${FW_ROOT}/board/${board}
                                             ${FW_ROOT}/../include)
  target_include_directories(${name} SYSTEM PRIVATE ${DUALMOTOR_FW_EIGEN_DIR})
  target_compile_options(${name} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wshadow
                                         -Wdouble-promotion -Wno-psabi>)
  target_link_options(${name} PRIVATE -T${FW_ROOT}/board/${board}/${ld} -L${FW_ROOT}/common
                      -Wl,-Map=$<TARGET_FILE_DIR:${name}>/${name}.map -Wl,--cref)
  set_property(TARGET ${name} APPEND PROPERTY LINK_DEPENDS ${FW_ROOT}/board/${board}/${ld}
                                                           ${FW_ROOT}/common/sections.ld)
  add_custom_command(TARGET ${name} POST_BUILD
                     COMMAND ${CMAKE_SIZE} $<TARGET_FILE:${name}>
                     COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:${name}>
                             $<TARGET_FILE_DIR:${name}>/${name}.bin
                     VERBATIM)
endfunction()

enable_testing()

if(DUALMOTOR_FW_TEST_IMAGES)
  dualmotor_fw_image(bench mps2_an386 mps2_an386.ld
                     ${FW_ROOT}/apps/bench/main.cpp ${FW_ROOT}/board/mps2_an386/vectors.cpp
                     ${FW_ROOT}/board/mps2_an386/cmsdk_uart.cpp)
  target_include_directories(bench PRIVATE ${FW_ROOT}/apps/bench)
  add_test(NAME firmware.bench.qemu
           COMMAND ${FW_ROOT}/tools/run-qemu.sh $<TARGET_FILE:bench>)
  set_tests_properties(firmware.bench.qemu PROPERTIES TIMEOUT 120 LABELS firmware
                       ENVIRONMENT "QEMU=${DUALMOTOR_FW_QEMU}"
                       FAIL_REGULAR_EXPRESSION "FATAL|bench: FAIL")
  # Watchdog: a hung MCU is reset and boots into the safe state (case 21 of the fault campaign).
  dualmotor_fw_image(wdt mps2_an386 mps2_an386.ld
                     ${FW_ROOT}/apps/wdt/main.cpp ${FW_ROOT}/board/mps2_an386/vectors.cpp)
  add_test(NAME firmware.wdt.qemu COMMAND ${FW_ROOT}/tools/run-qemu.sh $<TARGET_FILE:wdt>)
  set_tests_properties(firmware.wdt.qemu PROPERTIES TIMEOUT 120 LABELS firmware
                       ENVIRONMENT "QEMU=${DUALMOTOR_FW_QEMU}"
                       PASS_REGULAR_EXPRESSION "wdt: PASS" FAIL_REGULAR_EXPRESSION "FATAL|wdt: FAIL")
  # Processor in the loop: the host program (src/pil, main build) runs it against the simulator.
  dualmotor_fw_image(pil mps2_an386 mps2_an386.ld
                     ${FW_ROOT}/apps/pil/main.cpp ${FW_ROOT}/board/mps2_an386/vectors.cpp
                     ${FW_ROOT}/board/mps2_an386/cmsdk_uart.cpp)
endif()

dualmotor_fw_image(stm32f4 stm32f4 stm32f405.ld
                   ${FW_ROOT}/apps/stm32f4/main.cpp ${FW_ROOT}/board/stm32f4/vectors.cpp
                   ${FW_ROOT}/board/stm32f4/board.cpp ${FW_ROOT}/board/stm32f4/periph.cpp)
