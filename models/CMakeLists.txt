# rins_models: Earth (WGS84, GeographicLib), geodesy, the sensor model, the IMU sample, units.
rins_add_library(models CORE
  SOURCES earth.cpp geodesy.cpp imu_model.cpp
  HEADERS earth.hpp geodesy.hpp imu_model.hpp imu_sample.hpp units.hpp
  PUBLIC rins_rotation Eigen3::Eigen
  PRIVATE rins_geographiclib)
# rins_simulator: the truth simulator (not part of the real-time core).
rins_add_library(simulator CORE
  SOURCES simulator.cpp
  HEADERS simulator.hpp
  PUBLIC rins_models rins_rotation Eigen3::Eigen)
