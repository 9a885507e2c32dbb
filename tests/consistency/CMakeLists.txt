# tests/consistency: the chi-square quantile, Monte Carlo consistency of the calibration filter
# (`rins consistency`), observability of rotation schemes (`rins observability`).
rins_add_test(test_chi2 test_chi2.cpp)
rins_add_test(test_consistency test_consistency.cpp
  LONG "Consistency.ZuptsAtEverySampleStayConsistentThroughTheFlips:Consistency.TunedFilterIsConsistentOverFiftyRuns")
rins_add_test(test_observability test_observability.cpp)

# command line (short runs): rins_consistency_cli(<name> <exit code> <regex> <args...>)
set(RINS_CONS_OUT ${CMAKE_CURRENT_BINARY_DIR}/cli)
function(rins_consistency_cli name code regex)
  add_test(NAME ${name}
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/tools/expect_exit.sh ${code} ${regex} $<TARGET_FILE:rins> ${ARGN}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES TIMEOUT 600)
endfunction()
rins_consistency_cli(cli_consistency_nis 0 "nis +3 .* ok"
  consistency --runs 6 --duration-s 300 --zupt-sigma-mm-s 0.001 --gate-blocks nis,velocity --out ${RINS_CONS_OUT}/tuned)
rins_consistency_cli(cli_consistency_mistuned 3 "INCONSISTENT: .*attitude"
  consistency --runs 10 --duration-s 600 --zupt-sigma-mm-s 0.001 --noise-scale 0.1 --out ${RINS_CONS_OUT}/mistuned)
rins_consistency_cli(cli_consistency_files 0 "nees\\.csv"
  consistency --runs 2 --duration-s 120 --skip-s 10 --gate-blocks none --out ${RINS_CONS_OUT}/files)
add_test(NAME cli_consistency_csv_header
  COMMAND grep -q "^t,state,state_post,state_lower,state_upper,attitude," ${RINS_CONS_OUT}/files/nees.csv)
set_tests_properties(cli_consistency_files PROPERTIES FIXTURES_SETUP rins_cons_files)
set_tests_properties(cli_consistency_csv_header PROPERTIES FIXTURES_REQUIRED rins_cons_files)
rins_consistency_cli(cli_consistency_bad_gate 2 "rins: error: --gate-blocks: unknown check 'bogus'"
  consistency --gate-blocks attitude,bogus --out ${RINS_CONS_OUT}/bad)
rins_consistency_cli(cli_consistency_bad_skip 2 "rins: error: --skip-s"
  consistency --duration-s 10 --skip-s 20 --out ${RINS_CONS_OUT}/bad_skip)
rins_consistency_cli(cli_consistency_help 0 "Exit status 3" consistency --help)
rins_consistency_cli(cli_observability 0 "dbeta_ax +arcsec .* observable .* unobservable .* observable"
  observability --duration-s 1300 --out ${RINS_CONS_OUT}/observability)
rins_consistency_cli(cli_observability_one 0 "zhang2015-x-locked"
  observability --config config/zhang2015-x-locked.yaml --duration-s 300 --out ${RINS_CONS_OUT}/observability_one)
rins_consistency_cli(cli_observability_missing 2 "rins: error: no_such.yaml: configuration file not found"
  observability --config no_such.yaml --out ${RINS_CONS_OUT}/observability_missing)

# `rins consistency` with its defaults (50 runs of 1 h, every check gated; ~45 s on one core) on
# the paper's scenario. Not on zhang2015-x-locked and sixteen-position: with the defaults their
# gyro_bias per-epoch fraction is 0.885 and 0.895 (a drift component that the scheme observes
# weakly keeps its draw for the whole run), and not on zhang2015-full-size-effect, whose truth the
# 21-state layout does not fit (all three measured in docs/VALIDATION.md).
rins_consistency_cli(cli_consistency_shipped_zhang2015 0 "consistent: every gated check passes"
  consistency --config config/zhang2015.yaml --out ${RINS_CONS_OUT}/shipped_zhang2015)
set_tests_properties(cli_consistency_shipped_zhang2015 PROPERTIES LABELS long)

rins_label_quick(${CMAKE_CURRENT_SOURCE_DIR})
