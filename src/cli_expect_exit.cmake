# SPDX-License-Identifier: MIT
# Runs CMD with ARGS (;-list); passes when it exits with CODE (or, with CODE "nonzero", any
# non-zero code) and its stderr+stdout match REGEX. With STDOUT set, stdout goes to that file
# (e.g. /dev/full: a full disk) instead of being captured.
if(DEFINED STDOUT AND NOT STDOUT STREQUAL "")
  execute_process(COMMAND ${CMD} ${ARGS} RESULT_VARIABLE rc OUTPUT_FILE ${STDOUT}
                  ERROR_VARIABLE err)
  set(out "")
else()
  execute_process(COMMAND ${CMD} ${ARGS} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
endif()
if(CODE STREQUAL "nonzero")
  if(rc EQUAL 0)
    message(FATAL_ERROR "expected a non-zero exit code, got 0\nstdout: ${out}\nstderr: ${err}")
  endif()
elseif(NOT rc EQUAL CODE)
  message(FATAL_ERROR "expected exit code ${CODE}, got ${rc}\nstdout: ${out}\nstderr: ${err}")
endif()
if(NOT "${err}${out}" MATCHES "${REGEX}")
  message(FATAL_ERROR "exit code ${rc}, but the message does not match '${REGEX}':\n${err}${out}")
endif()
if("${err}${out}" MATCHES "wrote |[Ii]nternal error|terminate called")
  message(FATAL_ERROR "a failed run must not report success or an internal error:\n${err}${out}")
endif()
message(STATUS "exit code ${rc}: ${err}")
