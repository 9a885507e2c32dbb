add_test(NAME layering_includes_point_down COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.sh ${PROJECT_SOURCE_DIR})

rins_label_quick(${CMAKE_CURRENT_SOURCE_DIR})
