# SPDX-License-Identifier: MIT
# dualmotor_pil: the host side of the processor-in-the-loop run (simulator + QEMU + frame link);
# POSIX only. The firmware image it drives is built by firmware/ (see firmware/tests.cmake).
add_library(dualmotor_pil_host STATIC pil_host.cpp)
target_include_directories(dualmotor_pil_host PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_link_libraries(dualmotor_pil_host PUBLIC dualmotor::dualmotor dualmotor_sim
                      PRIVATE dualmotor_dev_flags)
# The same float code as the image: no FMA contraction on either side (bit-identical commands).
target_compile_options(dualmotor_pil_host PRIVATE -ffp-contract=off)

add_executable(dualmotor_pil main.cpp)
target_link_libraries(dualmotor_pil PRIVATE dualmotor_pil_host dualmotor_dev_flags)
