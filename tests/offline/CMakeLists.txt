rins_add_test(test_smoothers test_smoothers.cpp LONG "Smoothers.IteratedBatchSmootherCalibratesThePaperScenario")
rins_add_test(test_smoother_reference test_smoother_reference.cpp LONG "SmootherReference.*")
rins_add_test(test_smoother_layouts test_smoother_layouts.cpp LONG "SmootherLayouts.*")
rins_add_test(test_offline_accuracy test_offline_accuracy.cpp LONG "OfflineAccuracy.*")

rins_label_quick(${CMAKE_CURRENT_SOURCE_DIR})
