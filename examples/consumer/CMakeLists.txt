# SPDX-License-Identifier: MIT
# A separate project that uses the installed package (scripts/install_check.sh builds it).
cmake_minimum_required(VERSION 3.20)
project(dualmotor_consumer LANGUAGES CXX)
find_package(dualmotor 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE dualmotor::dualmotor)
