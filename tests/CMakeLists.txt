find_package(GTest REQUIRED)
include(GoogleTest)

# rins_add_test(<name> <sources...>): one gtest executable linked against every rins library;
# each TEST becomes a ctest entry. Working directory = source root, so tests can read config/*.yaml.
function(rins_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE rins_tools_lib GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_options(${name} PRIVATE ${RINS_WARNINGS})
  target_compile_definitions(${name} PRIVATE RINS_SOURCE_DIR="${PROJECT_SOURCE_DIR}" RINS_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 1800)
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
