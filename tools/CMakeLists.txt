# tools/: log readers and writers, the work behind the commands (rins_tools_lib), the `rins` binary.
rins_add_library(tools_lib NOINSTALL
  SOURCES csv.cpp bin_log.cpp finite.cpp log_io.cpp output_folder.cpp pipeline.cpp calibrate.cpp offline.cpp
  HEADERS csv.hpp bin_log.hpp finite.hpp log_io.hpp output_folder.hpp pipeline.hpp calibrate.hpp offline.hpp cli_common.hpp commands.hpp exit_codes.hpp
  PUBLIC rins_config rins_offline rins_analysis rins_filter rins_simulator rins_nav rins_models rins_rotation)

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
  cmd_tune.cpp
  cmd_convert.cpp)
target_link_libraries(rins PRIVATE rins_tools_lib CLI11::CLI11)
target_compile_options(rins PRIVATE ${RINS_WARNINGS})
target_compile_definitions(rins PRIVATE RINS_SOURCE_DIR="${PROJECT_SOURCE_DIR}" RINS_VERSION="${PROJECT_VERSION}")
install(TARGETS rins RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# rins-bin checksums (tools/bin_log.cpp): zlib's CRC-32
find_package(ZLIB REQUIRED)
target_link_libraries(rins_tools_lib PRIVATE ZLIB::ZLIB)
