cmake_minimum_required(VERSION 3.20)
project(rins VERSION 0.2.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Hours of simulated data in the tests: never build them unoptimized by accident.
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g")
# The static libraries also go into the Python module (a shared object).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(RINS_BUILD_TESTS "Build the test suite" ON)
option(RINS_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(RINS_BUILD_PYTHON "Build the Python bindings into build/python (needs pybind11-dev, python3-dev)" ON)

# Code for this machine's CPU only (-march=native: AVX2/FMA where there are): faster Eigen
# kernels, binaries that may not run on another CPU. Off by default: the build is portable.
option(RINS_NATIVE "Compile every target with -march=native (not portable)" OFF)
if(RINS_NATIVE)
  add_compile_options(-march=native)
endif()

# Sanitizers for every target of the build, tests included (README "Sanitizers and fuzzing"):
# e.g. -DRINS_SANITIZE=address,undefined. A finding stops the program (no recovery).
set(RINS_SANITIZE "" CACHE STRING "Sanitizers for every target: a -fsanitize= list, e.g. address,undefined (empty: none)")
if(RINS_SANITIZE)
  add_compile_options(-fsanitize=${RINS_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${RINS_SANITIZE})
endif()
# The fuzz targets of tests/fuzz, linked with libFuzzer (clang only; tests/fuzz/run_fuzz.sh
# configures such a build tree): every target gets libFuzzer's coverage instrumentation.
option(RINS_FUZZ "Build the fuzz targets of tests/fuzz with libFuzzer (clang)" OFF)
if(RINS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RINS_FUZZ=ON needs clang++ (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

include(GNUInstallDirs)
set(RINS_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/rins)
# Our own warnings, PRIVATE to every target of the project (never pushed onto an embedder).
set(RINS_WARNINGS -Wall -Wextra -Wpedantic)

# ---- dependencies ------------------------------------------------------------------------------
# The real-time core (rins::filter and what it links) needs Eigen and GeographicLib only.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_library(GEOGRAPHICLIB_LIBRARY NAMES GeographicLib REQUIRED)
find_path(GEOGRAPHICLIB_INCLUDE_DIR GeographicLib/NormalGravity.hpp REQUIRED)
# The offline methods and the analyses: CHOLMOD (SuiteSparse, GPL modules) and NLopt.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY NAMES cholmod REQUIRED)
find_library(SUITESPARSECONFIG_LIBRARY NAMES suitesparseconfig REQUIRED)
find_package(NLopt REQUIRED)
# The scenario loader and the command line.
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
# Optional: Monte Carlo over processes (`mpirun -np N rins consistency|tune|study`). Found, it is
# linked into the `rins` binary only (tools/processes.cpp), never into the libraries; not found,
# everything builds as without it. -DRINS_MPI=OFF leaves it out even where it is installed.
option(RINS_MPI "use MPI in the rins command line when found" ON)
if(RINS_MPI)
  find_package(MPI COMPONENTS CXX QUIET)
endif()
if(MPI_CXX_FOUND)
  message(STATUS "rins: MPI ${MPI_CXX_VERSION} found: rins runs Monte Carlo over mpirun ranks")
else()
  message(STATUS "rins: MPI not found or RINS_MPI=OFF: rins runs on threads only")
endif()

# Imported-style interface targets for the libraries without a CMake package on Debian 12;
# exported with the package so that an embedder's link line names them.
add_library(rins_geographiclib INTERFACE)
set_target_properties(rins_geographiclib PROPERTIES EXPORT_NAME geographiclib)
target_include_directories(rins_geographiclib INTERFACE ${GEOGRAPHICLIB_INCLUDE_DIR})
target_link_libraries(rins_geographiclib INTERFACE ${GEOGRAPHICLIB_LIBRARY})
add_library(rins_cholmod INTERFACE)
set_target_properties(rins_cholmod PROPERTIES EXPORT_NAME cholmod)
target_include_directories(rins_cholmod INTERFACE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(rins_cholmod INTERFACE ${CHOLMOD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY})
install(TARGETS rins_geographiclib EXPORT rinsCoreTargets)
install(TARGETS rins_cholmod EXPORT rinsTargets)

# rins_add_library(<name> [CORE] [NOINSTALL] SOURCES <.cpp...> HEADERS <.hpp...> [PUBLIC <deps>] [PRIVATE <deps>])
# One library of one job: target rins_<name>, alias rins::<name>. Its headers are staged in
# build/stage/<name>/<path from the source root>, and that folder is the only include directory
# the target gives: a source can include only the headers of the targets it links, so the build
# enforces the layering of docs/DESIGN.md §4. Installed as include/rins/<path> and lib/; CORE
# targets (Eigen and GeographicLib only) go into their own export set, rinsCoreTargets.
set(RINS_STAGE ${PROJECT_BINARY_DIR}/stage)
function(rins_add_library name)
  cmake_parse_arguments(A "CORE;NOINSTALL" "" "SOURCES;HEADERS;PUBLIC;PRIVATE" ${ARGN})
  add_library(rins_${name} ${A_SOURCES})
  add_library(rins::${name} ALIAS rins_${name})
  set_target_properties(rins_${name} PROPERTIES EXPORT_NAME ${name})
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  foreach(h ${A_HEADERS})
    get_filename_component(dir ${rel}/${h} DIRECTORY)
    file(MAKE_DIRECTORY ${RINS_STAGE}/${name}/${dir})
    file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/${h} ${RINS_STAGE}/${name}/${rel}/${h} SYMBOLIC)
    if(NOT A_NOINSTALL)
      install(FILES ${h} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rins/${dir})
    endif()
  endforeach()
  target_include_directories(rins_${name} PUBLIC $<BUILD_INTERFACE:${RINS_STAGE}/${name}>)
  if(NOT A_NOINSTALL)
    target_include_directories(rins_${name} PUBLIC
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/rins> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  endif()
  target_link_libraries(rins_${name} PUBLIC ${A_PUBLIC} PRIVATE ${A_PRIVATE})
  target_compile_options(rins_${name} PRIVATE ${RINS_WARNINGS})
  if(RINS_SANITIZE)  # a sanitized library needs the sanitizer runtime in whatever links it
    target_link_options(rins_${name} INTERFACE -fsanitize=${RINS_SANITIZE})
  endif()
  if(A_NOINSTALL)
  elseif(A_CORE)
    install(TARGETS rins_${name} EXPORT rinsCoreTargets)
  else()
    install(TARGETS rins_${name} EXPORT rinsTargets)
  endif()
endfunction()

# One folder, one job; dependencies only point down the table of docs/DESIGN.md §4.
add_subdirectory(rotation)
add_subdirectory(models)
add_subdirectory(nav)
add_subdirectory(filter)
add_subdirectory(config)
add_subdirectory(tools)

# ---- the installed package: find_package(rins) -------------------------------------------------
install(EXPORT rinsCoreTargets NAMESPACE rins:: DESTINATION ${RINS_INSTALL_CMAKEDIR})
install(EXPORT rinsTargets NAMESPACE rins:: DESTINATION ${RINS_INSTALL_CMAKEDIR})
include(CMakePackageConfigHelpers)
file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/rinsConfig.cmake @ONLY CONTENT [[
# rins: find_package(rins) gives
#   rins::filter    the real-time core (Eigen, GeographicLib only): <rins/filter/engine.hpp>
#   rins::nav rins::models rins::rotation   the layers below it
#   rins::simulator the truth simulator
#   (the targets below only when NLopt and yaml-cpp are found on the machine)
#   rins::offline   smoothers (CHOLMOD), the paper's batch fit, the calibration table
#   rins::analysis  Allan deviation, consistency, observability, tuning (NLopt)
#   rins::config    the YAML scenario loader (yaml-cpp)
include(CMakeFindDependencyMacro)
find_dependency(Eigen3 3.4 NO_MODULE)
include(${CMAKE_CURRENT_LIST_DIR}/rinsCoreTargets.cmake)
# The offline and analysis targets, when their dependencies are on this machine.
find_package(NLopt QUIET)
find_package(yaml-cpp QUIET)
if(NLopt_FOUND AND yaml-cpp_FOUND)
  include(${CMAKE_CURRENT_LIST_DIR}/rinsTargets.cmake)
endif()
]])
write_basic_package_version_file(${PROJECT_BINARY_DIR}/rinsConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/rinsConfig.cmake ${PROJECT_BINARY_DIR}/rinsConfigVersion.cmake
  DESTINATION ${RINS_INSTALL_CMAKEDIR})

if(RINS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
elseif(RINS_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(RINS_BUILD_BENCHMARKS)
  add_subdirectory(tests/bench)
endif()
if(RINS_BUILD_PYTHON)
  add_subdirectory(tools/python)
endif()
