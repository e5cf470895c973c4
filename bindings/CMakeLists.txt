# SPDX-License-Identifier: MIT
# The Python extension `dualmotor._dualmotor` plus the pure-Python package, assembled under
# ${CMAKE_BINARY_DIR}/python/dualmotor so that the build tree is importable (make test), and
# installed by pip through pyproject.toml/setup.py, which drive this same CMake project.
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG REQUIRED)

file(GLOB DUALMOTOR_BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
pybind11_add_module(_dualmotor MODULE ${DUALMOTOR_BINDING_SOURCES})
target_link_libraries(_dualmotor PRIVATE dualmotor::dualmotor dualmotor_dev_flags)
if(TARGET dualmotor_sim)
  target_link_libraries(_dualmotor PRIVATE dualmotor_sim)
endif()
target_compile_definitions(_dualmotor PRIVATE DUALMOTOR_VERSION_STRING="${PROJECT_VERSION}")

set(DUALMOTOR_PY_DIR ${CMAKE_BINARY_DIR}/python/dualmotor)
set_target_properties(_dualmotor PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${DUALMOTOR_PY_DIR})

# Pure-Python layer and marker, copied next to the extension on every build.
file(GLOB DUALMOTOR_PY_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/python/dualmotor/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/python/dualmotor/py.typed)
set(DUALMOTOR_PY_COPIES "")
foreach(f IN LISTS DUALMOTOR_PY_SOURCES)
  get_filename_component(n ${f} NAME)
  add_custom_command(OUTPUT ${DUALMOTOR_PY_DIR}/${n}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${DUALMOTOR_PY_DIR}/${n}
                     DEPENDS ${f})
  list(APPEND DUALMOTOR_PY_COPIES ${DUALMOTOR_PY_DIR}/${n})
endforeach()
# The type stubs, generated from the built extension (never committed): every docstring comes
# from the bindings, most of them from the structs' field lists.
set(DUALMOTOR_PY_STUB ${DUALMOTOR_PY_DIR}/_dualmotor.pyi)
add_custom_command(
  OUTPUT ${DUALMOTOR_PY_STUB}
  COMMAND ${CMAKE_COMMAND} -E env "PYTHONPATH=${CMAKE_BINARY_DIR}/python"
          ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/gen_stubs.py --out ${DUALMOTOR_PY_STUB}
  DEPENDS _dualmotor ${DUALMOTOR_PY_COPIES} ${PROJECT_SOURCE_DIR}/scripts/gen_stubs.py
  COMMENT "Generating the type stubs _dualmotor.pyi"
  VERBATIM)
add_custom_target(dualmotor_python ALL DEPENDS _dualmotor ${DUALMOTOR_PY_COPIES}
                                               ${DUALMOTOR_PY_STUB})

# Install layout used by setup.py (pip): the package directory at the install root.
set(DUALMOTOR_PY_INSTALL_DIR "python" CACHE STRING "Install dir of the Python package (pip build)")
install(TARGETS _dualmotor LIBRARY DESTINATION ${DUALMOTOR_PY_INSTALL_DIR}/dualmotor
        COMPONENT python EXCLUDE_FROM_ALL)
install(FILES ${DUALMOTOR_PY_SOURCES} ${DUALMOTOR_PY_STUB}
        DESTINATION ${DUALMOTOR_PY_INSTALL_DIR}/dualmotor COMPONENT python EXCLUDE_FROM_ALL)

if(DUALMOTOR_BUILD_TESTS)
  add_test(NAME python:pytest
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${PROJECT_SOURCE_DIR}/tests/python
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python:pytest PROPERTIES LABELS "python"
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;DUALMOTOR_FAST=1;MPLBACKEND=Agg")
endif()
