# rins_analysis: Allan deviation, Monte Carlo consistency, observability, noise tuning (NLopt).
rins_add_library(analysis
  SOURCES allan.cpp consistency.cpp observability.cpp tuning.cpp
  HEADERS allan.hpp consistency.hpp observability.hpp tuning.hpp
  PUBLIC rins_filter rins_simulator rins_nav rins_models rins_rotation Eigen3::Eigen
  PRIVATE NLopt::nlopt)
