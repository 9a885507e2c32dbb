rins_add_library(nav CORE
  SOURCES compensation.cpp strapdown.cpp navigator.cpp alignment.cpp initial_state.cpp gap_bridge.cpp
  HEADERS compensation.hpp strapdown.hpp navigator.hpp alignment.hpp initial_state.hpp gap_bridge.hpp
  PUBLIC rins_models rins_rotation Eigen3::Eigen)
