# tools/: log readers and writers, the work behind the commands (rins_tools_lib), the `rins` binary.
rins_add_library(tools_lib NOINSTALL
  SOURCES csv.cpp bin_log.cpp finite.cpp log_io.cpp output_folder.cpp pipeline.cpp align.cpp calibrate.cpp offline.cpp
  HEADERS csv.hpp bin_log.hpp finite.hpp log_io.hpp output_folder.hpp pipeline.hpp align.hpp calibrate.hpp offline.hpp sample_relay.hpp cli_common.hpp commands.hpp exit_codes.hpp processes.hpp monte_carlo.hpp plot.hpp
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
  cmd_study.cpp
  monte_carlo.cpp
  processes.cpp
  cmd_plot.cpp
  cmd_convert.cpp)
target_link_libraries(rins PRIVATE rins_tools_lib CLI11::CLI11)
if(MPI_CXX_FOUND)
  target_link_libraries(rins PRIVATE MPI::MPI_CXX)
  # the C API only: no deprecated C++ bindings
  target_compile_definitions(rins PRIVATE RINS_HAVE_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
endif()
target_compile_options(rins PRIVATE ${RINS_WARNINGS})
target_compile_definitions(rins PRIVATE RINS_SOURCE_DIR="${PROJECT_SOURCE_DIR}" RINS_VERSION="${PROJECT_VERSION}"
  RINS_PLOT_SCRIPT_SOURCE="${PROJECT_SOURCE_DIR}/tools/plot/rins_plot.py")
install(TARGETS rins RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The plot script of `rins plot` / `--plots`, found by the binary at <bindir>/../share/rins (tools/plot.hpp).
install(FILES plot/rins_plot.py DESTINATION ${CMAKE_INSTALL_DATADIR}/rins)

# rins-bin checksums (tools/bin_log.cpp): zlib's CRC-32
find_package(ZLIB REQUIRED)
target_link_libraries(rins_tools_lib PRIVATE ZLIB::ZLIB)
