# SPDX-License-Identifier: MIT
# Warning flags for the project's own targets (never set globally).
function(dualmotor_set_warnings target)
  target_compile_options(${target} INTERFACE
    -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
    -Woverloaded-virtual -Wformat=2 -Wimplicit-fallthrough -Wmisleading-indentation
    -Wundef)
  if(DUALMOTOR_WERROR)
    target_compile_options(${target} INTERFACE -Werror)
  endif()
endfunction()
