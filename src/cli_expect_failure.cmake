# SPDX-License-Identifier: MIT
# Runs CMD with ARGS (;-list); passes when it exits non-zero and its stderr matches REGEX.
execute_process(COMMAND ${CMD} ${ARGS} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0)
  message(FATAL_ERROR "expected a non-zero exit code, got 0\nstdout: ${out}\nstderr: ${err}")
endif()
if(NOT "${err}${out}" MATCHES "${REGEX}")
  message(FATAL_ERROR "exit code ${rc}, but the message does not match '${REGEX}':\n${err}${out}")
endif()
message(STATUS "exit code ${rc}: ${err}")
