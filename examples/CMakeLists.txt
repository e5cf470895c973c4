# SPDX-License-Identifier: MIT
add_executable(example_capabilities capabilities.cpp)
target_link_libraries(example_capabilities PRIVATE dualmotor::dualmotor dualmotor_dev_flags)
