# rins_offline: the offline methods — RTS and CHOLMOD batch smoothers, the paper's batch fit,
# the calibration table in report units.
rins_add_library(offline
  SOURCES smoother.cpp paper_fit.cpp report.cpp
  HEADERS smoother.hpp paper_fit.hpp report.hpp
  PUBLIC rins_filter rins_nav rins_models rins_rotation Eigen3::Eigen
  PRIVATE rins_cholmod)
