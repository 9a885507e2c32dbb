# tests/allan: the Allan deviation (filter/analysis/allan) and `rins allan`.
rins_add_test(test_allan test_allan.cpp)
rins_add_test(test_allan_ieee952 test_allan_ieee952.cpp LONG "Ieee952.RecoversQuantizationWhiteFlickerAndRateRandomWalk")

add_test(NAME cli_allan
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_allan.sh $<TARGET_FILE:rins> ${CMAKE_CURRENT_BINARY_DIR}/cli
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_allan PROPERTIES TIMEOUT 600)

rins_label_quick(${CMAKE_CURRENT_SOURCE_DIR})
