find_package(GTest REQUIRED)
include(GoogleTest)

# Labels: every test is `quick` or `long`. `ctest -L quick` (well under a minute on 2 cores) is
# the check while working; the whole suite is the gate. Long ones simulate hours or many runs.
#
# rins_add_test(<name> <sources...> [LONG <gtest filter>]): one gtest executable linked against
# every rins library; each TEST becomes a ctest entry, labelled `long` when it matches the filter
# (e.g. "TuneRecovery.*:Consistency.TunedFilterIsConsistentOverFiftyRuns"), `quick` otherwise.
# Working directory = source root, so tests can read config/*.yaml.
function(rins_add_test name)
  cmake_parse_arguments(A "" "LONG" "" ${ARGN})
  add_executable(${name} ${A_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE rins_tools_lib GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_options(${name} PRIVATE ${RINS_WARNINGS})
  target_compile_definitions(${name} PRIVATE RINS_SOURCE_DIR="${PROJECT_SOURCE_DIR}" RINS_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(A_LONG)
    gtest_discover_tests(${name} TEST_FILTER "-${A_LONG}" TEST_LIST ${name}_quick WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
      DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 1800 LABELS quick)
    gtest_discover_tests(${name} TEST_FILTER "${A_LONG}" TEST_LIST ${name}_long WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
      DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 1800 LABELS long)
  else()
    gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60
      PROPERTIES TIMEOUT 1800 LABELS quick)
  endif()
endfunction()

# Label the plain add_test entries of a directory `quick` unless they are labelled already (called
# at the end of each test folder's CMakeLists.txt: test properties are set where tests are made).
function(rins_label_quick dir)
  get_property(tests DIRECTORY ${dir} PROPERTY TESTS)
  foreach(t ${tests})
    get_test_property(${t} LABELS labels)
    if(NOT labels)
      set_tests_properties(${t} PROPERTIES LABELS quick)
    endif()
  endforeach()
endfunction()

add_subdirectory(unit)
add_subdirectory(physics)
add_subdirectory(config)
add_subdirectory(tools)
add_subdirectory(offline)
add_subdirectory(fit)
add_subdirectory(allan)
add_subdirectory(consistency)
add_subdirectory(tune)
add_subdirectory(layering)
add_subdirectory(fuzz)
add_subdirectory(plot)

# The installed package: a host program (tests/embed, its own CMake project) built against a
# clean `cmake --install` prefix; its link line holds the real-time core only.
add_test(NAME embed_installed_package
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/embed/run_embed.sh ${PROJECT_BINARY_DIR} $<TARGET_FILE:rins>
    ${CMAKE_CURRENT_BINARY_DIR}/embed)
set_tests_properties(embed_installed_package PROPERTIES TIMEOUT 900 LABELS long)

rins_label_quick(${CMAKE_CURRENT_SOURCE_DIR})
