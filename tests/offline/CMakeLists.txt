rins_add_test(test_smoothers test_smoothers.cpp)
rins_add_test(test_offline_accuracy test_offline_accuracy.cpp)

rins_label_quick(${CMAKE_CURRENT_SOURCE_DIR})
