# tools/python: the Python module `rins` (pybind11), built into build/python so that
# PYTHONPATH=build/python python3 -c "import rins" works. Skipped, with a message, when
# Python 3 (interpreter and headers) or pybind11 is missing.
# The system's Python first (Debian's python3-dev and python3-numpy), not one earlier on PATH;
# -DPython3_EXECUTABLE=... chooses another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python of the bindings and their tests")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
if(NOT Python3_FOUND)
  message(STATUS "rins: Python 3 with its headers not found (python3-dev): the Python bindings are not built")
  return()
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "rins: pybind11 not found (pybind11-dev): the Python bindings are not built")
  return()
endif()
message(STATUS "rins: Python bindings with pybind11 ${pybind11_VERSION} for Python ${Python3_VERSION}")

set(RINS_PYTHON_DIR ${PROJECT_BINARY_DIR}/python)
# THIN_LTO/LTO off (NO_EXTRAS): a link-time optimization of the whole module gains nothing here
# and makes the linker warn about serial LTRANS jobs.
pybind11_add_module(rins_python MODULE NO_EXTRAS
  rins_module.cpp
  bind_scenario.cpp
  bind_simulator.cpp
  bind_filter.cpp
  bind_smoother.cpp)
set_target_properties(rins_python PROPERTIES OUTPUT_NAME rins LIBRARY_OUTPUT_DIRECTORY ${RINS_PYTHON_DIR})
target_link_libraries(rins_python PRIVATE rins_tools_lib)
target_compile_options(rins_python PRIVATE ${RINS_WARNINGS})
target_compile_definitions(rins_python PRIVATE RINS_VERSION="${PROJECT_VERSION}")

if(RINS_BUILD_TESTS)
  set(RINS_PYTHON_TESTS ${PROJECT_SOURCE_DIR}/tests/python)
  add_test(NAME python_import COMMAND ${Python3_EXECUTABLE} -c "import rins; print(rins.__version__)")
  add_test(NAME python_bindings
    COMMAND ${Python3_EXECUTABLE} -m unittest -v test_bindings
    WORKING_DIRECTORY ${RINS_PYTHON_TESTS})
  add_test(NAME python_smooth_vs_cli
    COMMAND ${Python3_EXECUTABLE} -m unittest -v test_smooth_cli
    WORKING_DIRECTORY ${RINS_PYTHON_TESTS})
  add_test(NAME python_calibrate_vs_cli
    COMMAND ${Python3_EXECUTABLE} -m unittest -v test_calibrate_cli
    WORKING_DIRECTORY ${RINS_PYTHON_TESTS})
  set(env PYTHONPATH=${RINS_PYTHON_DIR} RINS_CLI=$<TARGET_FILE:rins> RINS_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    RINS_TEST_OUT=${CMAKE_CURRENT_BINARY_DIR}/test_out)
  if(RINS_SANITIZE MATCHES "address")
    # The module carries AddressSanitizer; the interpreter does not, so it must load the runtime
    # first. Python's own allocations at exit are not ours: no leak check there.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      set(asan_runtime libasan.so)
    else()
      set(asan_runtime libclang_rt.asan-${CMAKE_SYSTEM_PROCESSOR}.so)
    endif()
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${asan_runtime}
      OUTPUT_VARIABLE asan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND env LD_PRELOAD=${asan_runtime} ASAN_OPTIONS=detect_leaks=0)
  endif()
  # The comparisons with the CLI run the CLI as well; each takes seconds.
  set_tests_properties(python_import python_bindings python_smooth_vs_cli python_calibrate_vs_cli PROPERTIES
    ENVIRONMENT "${env}" LABELS quick TIMEOUT 600)
endif()
