# tools/: log readers and writers, the work behind the commands (rins_tools_lib), the `rins` binary.
add_library(rins_tools_lib
  csv.cpp
  log_io.cpp
  pipeline.cpp
  calibrate.cpp
  offline.cpp)
target_include_directories(rins_tools_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rins_tools_lib PUBLIC rins_config rins_filter rins_nav rins_models rins_rotation)

add_executable(rins
  rins_main.cpp
  cli_common.cpp
  cmd_simulate.cpp
  cmd_navigate.cpp
  cmd_allan.cpp
  cmd_run.cpp
  cmd_calibrate.cpp
  cmd_fit.cpp
  cmd_smooth.cpp
  cmd_consistency.cpp
  cmd_observability.cpp
  cmd_tune.cpp)
target_link_libraries(rins PRIVATE rins_tools_lib CLI11::CLI11)
target_compile_definitions(rins PRIVATE RINS_SOURCE_DIR="${PROJECT_SOURCE_DIR}" RINS_VERSION="${PROJECT_VERSION}")
