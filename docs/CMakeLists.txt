# SPDX-License-Identifier: MIT
find_package(Doxygen OPTIONAL_COMPONENTS dot)
if(NOT DOXYGEN_FOUND)
  message(STATUS "Doxygen not found: the 'docs' target is not available")
  return()
endif()
set(DOXYGEN_PROJECT_NAME "dualmotor")
set(DOXYGEN_PROJECT_NUMBER ${PROJECT_VERSION})
set(DOXYGEN_PROJECT_BRIEF "Control library for dual-motor actuators")
set(DOXYGEN_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set(DOXYGEN_WARN_AS_ERROR FAIL_ON_WARNINGS)
set(DOXYGEN_WARN_IF_UNDOCUMENTED YES)
set(DOXYGEN_WARN_NO_PARAMDOC NO)
set(DOXYGEN_EXTRACT_ALL NO)
set(DOXYGEN_QUIET YES)
set(DOXYGEN_GENERATE_LATEX NO)
set(DOXYGEN_USE_MDFILE_AS_MAINPAGE ${PROJECT_SOURCE_DIR}/README.md)
set(DOXYGEN_STRIP_FROM_PATH ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR})
set(DOXYGEN_STRIP_FROM_INC_PATH ${PROJECT_SOURCE_DIR}/include)
set(DOXYGEN_EXCLUDE_SYMBOLS "detail" "*::detail::*")
set(DOXYGEN_ALIASES "rt_safe=\\par Real-time safe:^^noexcept, allocation-free, bounded time.")
set(DOXYGEN_MARKDOWN_SUPPORT YES)
set(DOXYGEN_HAVE_DOT ${DOXYGEN_DOT_FOUND})
set(DOXYGEN_IMAGE_PATH ${PROJECT_SOURCE_DIR}/docs)
doxygen_add_docs(docs
  ${PROJECT_SOURCE_DIR}/include/dualmotor
  ${CMAKE_CURRENT_BINARY_DIR}/../generated/dualmotor
  ${PROJECT_SOURCE_DIR}/README.md
  ${PROJECT_SOURCE_DIR}/docs
  COMMENT "Doxygen API reference (warnings are errors)")
