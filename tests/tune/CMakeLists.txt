# tests/tune: the noise tuner (filter/analysis/tuning.hpp) and `rins tune`.
rins_add_test(test_tuning test_tuning.cpp)
# the issue's recovery test: one 1 h run, x5 off (about 150 filter runs of 0.45 s each)
rins_add_test(test_tune_recovery test_tune_recovery.cpp LONG "TuneRecovery.*")

add_test(NAME cli_tune
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_tune.sh $<TARGET_FILE:rins> ${CMAKE_CURRENT_BINARY_DIR}/cli
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_tune PROPERTIES TIMEOUT 600)


rins_label_quick(${CMAKE_CURRENT_SOURCE_DIR})
