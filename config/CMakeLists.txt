# rins_config: the YAML scenario schema with validation (config/scenario.hpp, config/README.md).
if(TARGET yaml-cpp::yaml-cpp)   # yaml-cpp >= 0.8 names its target yaml-cpp::yaml-cpp
  set(RINS_YAML_CPP_TARGET yaml-cpp::yaml-cpp)
else()
  set(RINS_YAML_CPP_TARGET yaml-cpp)
endif()
rins_add_library(config
  SOURCES scenario.cpp
  HEADERS scenario.hpp
  PUBLIC rins_filter rins_simulator rins_nav rins_models rins_rotation
  PRIVATE ${RINS_YAML_CPP_TARGET})
