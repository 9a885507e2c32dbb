# tests/plot: `rins plot` and `--plots` (tools/plot.hpp, tools/plot/rins_plot.py; issue 11).
# run_plots.sh <rins> <out> <case>; the chromium case loads the report of the calibrate case.
set(RINS_PLOT_OUT ${CMAKE_CURRENT_BINARY_DIR}/out)
foreach(case calibrate calibrate_exit4 navigate consistency allan tune observability no_matplotlib no_python installed bad_folder chromium)
  add_test(NAME plot_${case}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_plots.sh $<TARGET_FILE:rins> ${RINS_PLOT_OUT} ${case}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(plot_${case} PROPERTIES TIMEOUT 600)
endforeach()
# calibrate runs 1300 s twice with the smoother (about 25 s on an idle 2-core machine): long, and
# so is the Chromium test of its report
set_tests_properties(plot_calibrate PROPERTIES FIXTURES_SETUP rins_plot_report LABELS long)
set_tests_properties(plot_chromium PROPERTIES FIXTURES_REQUIRED rins_plot_report SKIP_RETURN_CODE 77 LABELS long)
rins_label_quick(${CMAKE_CURRENT_SOURCE_DIR})
