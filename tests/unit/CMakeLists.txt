rins_add_test(test_rotation test_rotation.cpp)
rins_add_test(test_servo_profile test_servo_profile.cpp)
rins_add_test(test_servo_lever_arm test_servo_lever_arm.cpp)
rins_add_test(test_simulator test_simulator.cpp)
rins_add_test(test_accel_scale test_accel_scale.cpp)
rins_add_test(test_error_model test_error_model.cpp)
rins_add_test(test_no_allocation test_no_allocation.cpp)
rins_add_test(test_structured_propagation test_structured_propagation.cpp)
# Eigen's run-time heap guard, in this test's own code only (the libraries are built without it;
# the test counts every malloc of the process instead).
target_compile_definitions(test_no_allocation PRIVATE EIGEN_RUNTIME_NO_MALLOC)

rins_label_quick(${CMAKE_CURRENT_SOURCE_DIR})
