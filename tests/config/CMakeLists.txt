# tests/config: loading, unit conversion, round trip and validation of the scenario files.
rins_add_test(test_config test_config.cpp)

rins_label_quick(${CMAKE_CURRENT_SOURCE_DIR})
