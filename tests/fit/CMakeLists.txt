# tests/fit: the paper's batch calibration (filter/offline/paper_fit.hpp, rins fit).
rins_add_test(test_paper_fit test_paper_fit.cpp LONG "PaperFit.LeverZYOverTwentySeeds")

# the command line: the paper's experiment simulated for 1300 s (one Z-up and one Z-down period)
add_test(NAME cli_fit
  COMMAND bash ${PROJECT_SOURCE_DIR}/tests/tools/expect_exit.sh 0 "dbeta_ax +-5\\.[0-9]+ +-[0-9.]+ +[0-9.]+"
    $<TARGET_FILE:rins> fit --duration-s 1300 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_fit
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_fit PROPERTIES TIMEOUT 300)
add_test(NAME cli_fit_outputs
  COMMAND bash -c "head -1 fit_periods.csv | grep -q '^period,z_down,' && grep -q '^dbeta_ay,arcsec,' fit.csv && test -s scenario.resolved.yaml"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/cli_fit)
set_tests_properties(cli_fit_outputs PROPERTIES DEPENDS cli_fit)

rins_label_quick(${CMAKE_CURRENT_SOURCE_DIR})
