# SPDX-License-Identifier: MIT
# Firmware tests in the main build (included by tests/CMakeLists.txt; CTest label "firmware"):
#   firmware.symbols           scripts/firmware_check.sh on the images (no double helpers, heap,
#                              exception runtime or printf)
#   firmware.bench.qemu        the bench image in QEMU -icount (instructions per step)
#   firmware.wdt.qemu          the watchdog resets a hung MCU, which boots into the safe state
#   firmware.pil.<scenario>    processor in the loop: src/pil's dualmotor_pil runs the scenario
#                              against the pil image in QEMU and compares with the host-only run
#   firmware.pil.inject.<kind> injected link corruption ends in the safe state on both sides
# The images are cross-built by an ExternalProject of firmware/ into <build>/firmware. Without
# the Arm toolchain or qemu-system-arm (scripts/firmware.sh installs both), every test reports
# SKIPPED.

# The host side of the PIL (also added by src/CMakeLists.txt when it lists src/pil).
if(NOT TARGET dualmotor_pil AND TARGET dualmotor_sim)
  add_subdirectory(${PROJECT_SOURCE_DIR}/src/pil ${PROJECT_BINARY_DIR}/src/pil)
endif()

find_program(DUALMOTOR_ARM_CXX arm-none-eabi-g++)
find_program(DUALMOTOR_QEMU_ARM qemu-system-arm)
set(DUALMOTOR_FW_BUILD_DIR ${PROJECT_BINARY_DIR}/firmware)

set(dualmotor_fw_missing "")
if(NOT DUALMOTOR_ARM_CXX)
  list(APPEND dualmotor_fw_missing "gcc-arm-none-eabi")
endif()
if(NOT DUALMOTOR_QEMU_ARM)
  list(APPEND dualmotor_fw_missing "qemu-system-arm")
endif()
if(NOT TARGET dualmotor_pil)
  list(APPEND dualmotor_fw_missing "the dualmotor_sim library (src/)")
endif()

if(dualmotor_fw_missing)
  string(REPLACE ";" ", " dualmotor_fw_missing_text "${dualmotor_fw_missing}")
  message(STATUS "firmware tests: SKIPPED (${dualmotor_fw_missing_text} not available; "
                 "`make firmware` installs the toolchain and QEMU)")
  foreach(t symbols bench.qemu wdt.qemu pil.complete_trial pil.fall)
    add_test(NAME firmware.${t}
             COMMAND ${CMAKE_COMMAND} -E echo "SKIPPED: ${dualmotor_fw_missing_text} not installed")
    set_tests_properties(firmware.${t} PROPERTIES LABELS firmware SKIP_REGULAR_EXPRESSION "SKIPPED:")
  endforeach()
  return()
endif()

include(ExternalProject)
ExternalProject_Add(dualmotor_firmware_images
  SOURCE_DIR ${PROJECT_SOURCE_DIR}/firmware
  BINARY_DIR ${DUALMOTOR_FW_BUILD_DIR}
  CMAKE_ARGS -DCMAKE_TOOLCHAIN_FILE=${PROJECT_SOURCE_DIR}/firmware/cmake/arm-none-eabi.cmake
             -DCMAKE_BUILD_TYPE=Release -DDUALMOTOR_FW_QEMU=${DUALMOTOR_QEMU_ARM}
  BUILD_ALWAYS ON
  INSTALL_COMMAND ""
  BUILD_BYPRODUCTS ${DUALMOTOR_FW_BUILD_DIR}/pil.elf ${DUALMOTOR_FW_BUILD_DIR}/bench.elf
                   ${DUALMOTOR_FW_BUILD_DIR}/wdt.elf
                   ${DUALMOTOR_FW_BUILD_DIR}/stm32f4.elf
  USES_TERMINAL_BUILD ON)

add_test(NAME firmware.symbols
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/firmware_check.sh ${DUALMOTOR_FW_BUILD_DIR}/pil.elf
                 ${DUALMOTOR_FW_BUILD_DIR}/bench.elf ${DUALMOTOR_FW_BUILD_DIR}/stm32f4.elf
                 ${DUALMOTOR_FW_BUILD_DIR}/wdt.elf)
# Strict: any double helper, heap, exception runtime or printf symbol fails the test.
set_tests_properties(firmware.symbols PROPERTIES LABELS firmware TIMEOUT 60)

add_test(NAME firmware.bench.qemu
         COMMAND ${PROJECT_SOURCE_DIR}/firmware/tools/run-qemu.sh ${DUALMOTOR_FW_BUILD_DIR}/bench.elf)
set_tests_properties(firmware.bench.qemu PROPERTIES LABELS firmware TIMEOUT 120
                     ENVIRONMENT "QEMU=${DUALMOTOR_QEMU_ARM}"
                     FAIL_REGULAR_EXPRESSION "FATAL|bench: FAIL")

# The watchdog image: a hung MCU is reset by the CMSDK watchdog and boots into the safe state.
add_test(NAME firmware.wdt.qemu
         COMMAND ${PROJECT_SOURCE_DIR}/firmware/tools/run-qemu.sh ${DUALMOTOR_FW_BUILD_DIR}/wdt.elf)
set_tests_properties(firmware.wdt.qemu PROPERTIES LABELS firmware TIMEOUT 120
                     ENVIRONMENT "QEMU=${DUALMOTOR_QEMU_ARM}"
                     PASS_REGULAR_EXPRESSION "wdt: PASS" FAIL_REGULAR_EXPRESSION "FATAL|wdt: FAIL")

set(dualmotor_pil_cmd $<TARGET_FILE:dualmotor_pil> --image ${DUALMOTOR_FW_BUILD_DIR}/pil.elf
                      --qemu ${DUALMOTOR_QEMU_ARM})
# Equivalence: the whole scenario, the MCU's modes period by period equal to the host-only
# float run, the stopping distance within 3 mm (bit-identical commands are reported).
foreach(scn complete_trial fall)
  add_test(NAME firmware.pil.${scn} COMMAND ${dualmotor_pil_cmd} --scenario ${scn} --expect equal)
  set_tests_properties(firmware.pil.${scn} PROPERTIES LABELS firmware TIMEOUT 180
                       SKIP_RETURN_CODE 77 PASS_REGULAR_EXPRESSION "\nPASS\n")
endforeach()
# Link corruption (fall scenario, 470 periods; injected at period 420, in Assistance: brake open,
# EM2 in force control).
foreach(kind sensor_crc sensor_truncate sensor_sequence sensor_drop output_crc)
  add_test(NAME firmware.pil.inject.${kind}
           COMMAND ${dualmotor_pil_cmd} --scenario fall --periods 470 --inject ${kind} --at 420
                   --expect safe)
  set_tests_properties(firmware.pil.inject.${kind} PROPERTIES LABELS firmware TIMEOUT 60
                       SKIP_RETURN_CODE 77 PASS_REGULAR_EXPRESSION "\nPASS\n")
endforeach()
# Instruction counts of the PIL image over a whole trial (QEMU -icount; slow, so not in
# `make test`: configure with -DDUALMOTOR_FIRMWARE_BENCH=ON, run `ctest -L firmware-bench`).
option(DUALMOTOR_FIRMWARE_BENCH "register the -icount PIL runs (label firmware-bench)" OFF)
if(NOT DUALMOTOR_FIRMWARE_BENCH)
  return()
endif()
add_test(NAME firmware.pil.icount.complete_trial
         COMMAND ${dualmotor_pil_cmd} --scenario complete_trial --icount --expect equal)
set_tests_properties(firmware.pil.icount.complete_trial PROPERTIES LABELS firmware-bench
                     TIMEOUT 600 SKIP_RETURN_CODE 77 PASS_REGULAR_EXPRESSION "\nPASS\n")
