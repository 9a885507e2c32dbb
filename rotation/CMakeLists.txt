rins_add_library(rotation CORE
  SOURCES scheme.cpp kinematics.cpp encoder.cpp
  HEADERS scheme.hpp kinematics.hpp encoder.hpp
  PUBLIC Eigen3::Eigen)
