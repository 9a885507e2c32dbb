rins_add_test(test_navigation_physics test_navigation_physics.cpp)
rins_add_test(test_calibration_accuracy test_calibration_accuracy.cpp LONG "Calibration.TwentySeedsStayInsideTwoSigma")
rins_add_test(test_filter_host_api test_filter_host_api.cpp)
rins_add_test(test_servo_compensation test_servo_compensation.cpp)
rins_add_test(test_engine test_engine.cpp LONG "Engine.ModelFitsThePapersModelOnEverySeed")
rins_add_test(test_week_run test_week_run.cpp LONG "SevenDays.*")
rins_add_test(test_full_layout test_full_layout.cpp LONG "FullLayout.*")

rins_label_quick(${CMAKE_CURRENT_SOURCE_DIR})
