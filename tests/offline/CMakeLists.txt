rins_add_test(test_smoothers test_smoothers.cpp)
target_include_directories(test_smoothers PRIVATE ${PROJECT_SOURCE_DIR}/tests)
rins_add_test(test_offline_accuracy test_offline_accuracy.cpp)
target_include_directories(test_offline_accuracy PRIVATE ${PROJECT_SOURCE_DIR}/tests)
