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
# another layout: its blocks are the checks (and the gate's names), in the table and nees.csv
rins_consistency_cli(cli_consistency_full_layout 0 "lever_arm_x +2 +[0-9.]+ "
  consistency --layout full --runs 2 --duration-s 120 --skip-s 10 --gate-blocks installation,lever_arm_x
  --out ${RINS_CONS_OUT}/full_layout)
rins_consistency_cli(cli_consistency_gate_other_layout 2 "unknown check 'installation' of layout paper"
  consistency --runs 2 --duration-s 120 --skip-s 10 --gate-blocks installation --out ${RINS_CONS_OUT}/gate_paper)
rins_consistency_cli(cli_tune_full_layout 0 "tuning 2 parameters over"
  tune --layout full --duration-s 300 --params arw,vrw --max-evals 6 --no-hessian --out ${RINS_CONS_OUT}/tune_full)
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

# `rins consistency` with its defaults (50 runs of 1 h, every check gated; 48-56 s each alone on
# this 2-core machine) on every shipped scenario (issue 9, test 7); zhang2015-full-size-effect runs
# its shipped `layout: full`, whose NEES checks are that layout's blocks.
foreach(scenario zhang2015 zhang2015-x-locked sixteen-position zhang2015-full-size-effect)
  rins_consistency_cli(cli_consistency_shipped_${scenario} 0 "consistent: every gated check passes"
    consistency --config config/${scenario}.yaml --out ${RINS_CONS_OUT}/shipped_${scenario})
  set_tests_properties(cli_consistency_shipped_${scenario} PROPERTIES LABELS long)
endforeach()

# Monte Carlo over MPI ranks (issue 12): the same summary and files as the threaded run, bit for
# bit; skipped (77) without MPI or mpirun.
if(MPI_CXX_FOUND)
  set(RINS_MPI_BUILT 1)
else()
  set(RINS_MPI_BUILT 0)
endif()
add_test(NAME cli_consistency_mpi
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_mpi.sh $<TARGET_FILE:rins> ${RINS_MPI_BUILT} ${RINS_CONS_OUT}/mpi 2
    consistency --runs 8 --duration-s 600
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_consistency_mpi PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
add_test(NAME cli_study_mpi
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_mpi.sh $<TARGET_FILE:rins> ${RINS_MPI_BUILT} ${RINS_CONS_OUT}/study_mpi 2
    study config/zhang2015.yaml config/sixteen-position.yaml --runs 2 --duration-s 200
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_study_mpi PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)

add_test(NAME cli_tune_mpi
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_mpi.sh $<TARGET_FILE:rins> ${RINS_MPI_BUILT} ${RINS_CONS_OUT}/tune_mpi 2
    tune --duration-s 60 --params arw,vrw --max-evals 12
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_tune_mpi PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)

# rins study: the table, study.csv, and Δβ unobserved with X locked against observed with flips
add_test(NAME cli_study
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_study.sh $<TARGET_FILE:rins> ${RINS_CONS_OUT}/study
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_study PROPERTIES TIMEOUT 600)

rins_label_quick(${CMAKE_CURRENT_SOURCE_DIR})
