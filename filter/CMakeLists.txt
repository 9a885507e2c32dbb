# rins_filter: the real-time core — state layout, error model, propagation, EKF, the online
# calibration filter. Links Eigen and GeographicLib (through models) only.
rins_add_library(filter CORE
  SOURCES error_model.cpp propagation.cpp calibration_filter.cpp engine.cpp gap_noise.cpp alignment.cpp
  HEADERS state_layout.hpp layout_ops.hpp error_model.hpp propagation.hpp ekf.hpp calibration_filter.hpp engine.hpp gap_noise.hpp alignment.hpp
  PUBLIC rins_nav rins_models rins_rotation Eigen3::Eigen)

add_subdirectory(offline)
add_subdirectory(analysis)
