# tests/tools: log I/O unit tests and command-line tests of the `rins` binary.
rins_add_test(test_log_io test_log_io.cpp)
rins_add_test(test_csv_writer test_csv_writer.cpp)
rins_add_test(test_input_limits test_input_limits.cpp)
rins_add_test(test_log_formats test_log_formats.cpp)
# --log-format and rins convert on the command line: round trip, bad input of every format (exit 2)
add_test(NAME cli_log_formats
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_log_formats.sh $<TARGET_FILE:rins> ${CMAKE_CURRENT_BINARY_DIR}/cli/log_formats
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_log_formats PROPERTIES TIMEOUT 600)

# rins_cli_test(<name> <exit code> <regex> <args...>): run `rins <args...>`, expect that exit code
# and output (stdout + stderr) matching the regex.
set(RINS_CLI_OUT ${CMAKE_CURRENT_BINARY_DIR}/cli)
set(RINS_CLI_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
function(rins_cli_test name code regex)
  add_test(NAME ${name}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.sh ${code} ${regex} $<TARGET_FILE:rins> ${ARGN}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES TIMEOUT 600)
endfunction()

rins_cli_test(cli_version 0 "^rins [0-9]+\\.[0-9]+" --version)
rins_cli_test(cli_help 0 "navigate +Free-inertial" --help)
rins_cli_test(cli_navigate_help 0 "--truth" navigate --help)

# simulate 60 s, then navigate its log against its truth
rins_cli_test(cli_simulate 0 "simulated 1200 samples" simulate --duration-s 60 --seed 7 --out ${RINS_CLI_OUT}/sim)
set_tests_properties(cli_simulate PROPERTIES FIXTURES_SETUP rins_cli_sim)
rins_cli_test(cli_navigate_truth 0 "horizontal velocity error +max [0-9.]+ mm/s"
  navigate --log ${RINS_CLI_OUT}/sim/imu.csv --truth ${RINS_CLI_OUT}/sim/truth.csv --out ${RINS_CLI_OUT}/nav)
rins_cli_test(cli_navigate_no_truth 0 "final velocity"
  navigate --log ${RINS_CLI_OUT}/sim/imu.csv --out ${RINS_CLI_OUT}/nav_no_truth)
# without --config, navigate takes the resolved scenario beside the log
rins_cli_test(cli_navigate_scenario_beside_log 0 "rins: scenario .*/sim/scenario\\.resolved\\.yaml"
  navigate --log ${RINS_CLI_OUT}/sim/imu.csv --out ${RINS_CLI_OUT}/nav_beside)
# the command-line overrides reach the resolved scenario
add_test(NAME cli_simulate_overrides_resolved
  COMMAND grep -Eq "seed: 7" ${RINS_CLI_OUT}/sim/scenario.resolved.yaml)
set_tests_properties(cli_navigate_truth cli_navigate_no_truth cli_navigate_scenario_beside_log
  cli_simulate_overrides_resolved PROPERTIES FIXTURES_REQUIRED rins_cli_sim)
# --align S: the site attitude found from the log (docs/DESIGN.md §3.5); bad S and a window longer
# than the log are bad input
rins_cli_test(cli_navigate_align 0 "heading [0-9.]+ deg ± [0-9.]+ arcsec, pitch -?[0-9.]+ deg ± [0-9.]+ arcsec, roll -?[0-9.]+ deg ± [0-9.]+ arcsec"
  navigate --log ${RINS_CLI_OUT}/sim/imu.csv --truth ${RINS_CLI_OUT}/sim/truth.csv --align 40 --out ${RINS_CLI_OUT}/nav_align)
rins_cli_test(cli_navigate_align_longer_than_log 2 "rins: error: --align 100: the alignment window is longer than the data"
  navigate --log ${RINS_CLI_OUT}/sim/imu.csv --align 100 --out ${RINS_CLI_OUT}/nav_align_long)
rins_cli_test(cli_navigate_align_not_positive 2 "rins: error: --align: S must be a number of seconds > 0"
  navigate --log ${RINS_CLI_OUT}/sim/imu.csv --align 0 --out ${RINS_CLI_OUT}/nav_align_zero)
rins_cli_test(cli_calibrate_align 0 "alignment \\(--align 40\\).*"
  calibrate --log ${RINS_CLI_OUT}/sim/imu.csv --truth ${RINS_CLI_OUT}/sim/truth.csv --align 40 --no-smooth --no-fit
  --out ${RINS_CLI_OUT}/cal_align)
set_tests_properties(cli_navigate_align cli_navigate_align_longer_than_log cli_navigate_align_not_positive
  cli_calibrate_align PROPERTIES FIXTURES_REQUIRED rins_cli_sim)
rins_cli_test(cli_run 0 "horizontal position error" run --duration-s 60 --out ${RINS_CLI_OUT}/run)

# bad usage
rins_cli_test(cli_no_command 2 "rins: error: no command given")
rins_cli_test(cli_unknown_command 2 "rins: error: .*bogus" bogus)
rins_cli_test(cli_navigate_needs_log 2 "rins: error: .*--log" navigate)
rins_cli_test(cli_negative_duration 2 "rins: error: .*duration" simulate --duration-s -5 --out ${RINS_CLI_OUT}/neg)
rins_cli_test(cli_missing_config 2 "rins: error: no_such.yaml: configuration file not found"
  simulate --config no_such.yaml --out ${RINS_CLI_OUT}/missing)
rins_cli_test(cli_missing_log 2 "rins: error: .*no_such.csv: cannot open"
  navigate --log no_such.csv --out ${RINS_CLI_OUT}/cli_missing_log)

# bad input files: exit 2, the message names the file, the line and the reason
rins_cli_test(cli_bad_nan 2 "rins: error: .*bad_nan\\.csv:4: column 'dtheta_y': NaN"
  navigate --log ${RINS_CLI_DATA}/bad_nan.csv --out ${RINS_CLI_OUT}/cli_bad_nan)
rins_cli_test(cli_bad_header 2 "rins: error: .*bad_header\\.csv:1: column 'dvel_x' is column 6"
  navigate --log ${RINS_CLI_DATA}/bad_header.csv --out ${RINS_CLI_OUT}/cli_bad_header)
rins_cli_test(cli_bad_jump 2 "rins: error: .*bad_jump\\.csv:5: time jump"
  navigate --log ${RINS_CLI_DATA}/bad_jump.csv --out ${RINS_CLI_OUT}/cli_bad_jump)
rins_cli_test(cli_bad_jump_allowed 0 "navigated 5 rows"
  navigate --log ${RINS_CLI_DATA}/bad_jump.csv --max-interval-ratio 3 --out ${RINS_CLI_OUT}/bad_jump_allowed)
# physically implausible samples are bad input, with file:line, column and value
rins_cli_test(cli_bad_rate 2 "rins: error: .*bad_rate\\.csv:4: column 'dtheta_x': mean angular rate 11459\\.[0-9]+ deg/s is beyond the plausible 1000 deg/s"
  navigate --log ${RINS_CLI_DATA}/bad_rate.csv --out ${RINS_CLI_OUT}/cli_bad_rate)
rins_cli_test(cli_bad_rate_calibrate 2 "rins: error: .*bad_rate\\.csv:4: column 'dtheta_x'"
  calibrate --log ${RINS_CLI_DATA}/bad_rate.csv --out ${RINS_CLI_OUT}/cal_bad_rate)
rins_cli_test(cli_bad_rate_allowed 0 "navigated 4 rows"
  navigate --log ${RINS_CLI_DATA}/bad_rate.csv --max-rate-deg-s 0 --out ${RINS_CLI_OUT}/bad_rate_allowed)
rins_cli_test(cli_bad_force 2 "rins: error: .*bad_force\\.csv:4: column 'dvel_z': mean specific force 203\\.[0-9]+ g is beyond the plausible 50 g"
  navigate --log ${RINS_CLI_DATA}/bad_force.csv --out ${RINS_CLI_OUT}/cli_bad_force)
rins_cli_test(cli_bad_encoder 2 "rins: error: .*bad_encoder\\.csv:4: column 'enc_x': encoder rate 3437\\.[0-9]+ deg/s"
  navigate --log ${RINS_CLI_DATA}/bad_encoder.csv --out ${RINS_CLI_OUT}/cli_bad_encoder)
rins_cli_test(cli_bad_max_rate 2 "rins: error: --max-rate-deg-s: must lie in \\[0, 1e\\+06\\], got -1"
  navigate --log ${RINS_CLI_DATA}/good_short.csv --max-rate-deg-s -1 --out ${RINS_CLI_OUT}/cli_bad_max_rate)
rins_cli_test(cli_bad_backwards 2 "rins: error: .*bad_backwards\\.csv:5: time goes backwards"
  navigate --log ${RINS_CLI_DATA}/bad_backwards.csv --out ${RINS_CLI_OUT}/cli_bad_backwards)
rins_cli_test(cli_bad_columns 2 "rins: error: .*bad_columns\\.csv:4: expected 9 fields"
  navigate --log ${RINS_CLI_DATA}/bad_columns.csv --out ${RINS_CLI_OUT}/cli_bad_columns)
rins_cli_test(cli_truth_mismatch 2 "rins: error: .*truth_mismatch\\.csv:4: t = 0\\.11 s does not match the log's t = 0\\.1 s .*good_short\\.csv:4"
  navigate --log ${RINS_CLI_DATA}/good_short.csv --truth ${RINS_CLI_DATA}/truth_mismatch.csv --out ${RINS_CLI_OUT}/cli_truth_mismatch)

rins_cli_test(cli_out_is_a_file 2 "rins: error: cannot create output directory .*good_short\\.csv"
  navigate --log ${RINS_CLI_DATA}/good_short.csv --out ${RINS_CLI_DATA}/good_short.csv)

# rins calibrate: the table and the statistics, the files, bad input
rins_add_test(test_report test_report.cpp)
rins_add_test(test_calibrate test_calibrate.cpp)
# the second thread of calibrate's passes beside the filter and of navigate_source's rows
rins_add_test(test_sample_relay test_sample_relay.cpp)
# the passes beside the filter (on that thread) fail as if they ran after it
add_test(NAME cli_calibrate_failure_order
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_calibrate_order.sh $<TARGET_FILE:rins> ${RINS_CLI_OUT}/calibrate_order
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_calibrate_failure_order PROPERTIES TIMEOUT 600)
rins_add_test(test_output_folder test_output_folder.cpp)
add_test(NAME cli_calibrate
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_calibrate.sh $<TARGET_FILE:rins> ${RINS_CLI_OUT}/calibrate
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_calibrate PROPERTIES TIMEOUT 600)
# tests/bench/peer_compare.sh against a stand-in peer (rins navigate on the kf-gins conversion)
add_test(NAME cli_peer_compare
  COMMAND bash ${PROJECT_SOURCE_DIR}/tests/bench/check_peer_compare.sh $<TARGET_FILE:rins>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_peer_compare PROPERTIES TIMEOUT 1200 LABELS long)
rins_cli_test(cli_calibrate_log_truth 0 "truth: parameters from the scenario, biases and states from the truth file"
  calibrate --log ${RINS_CLI_OUT}/sim/imu.csv --truth ${RINS_CLI_OUT}/sim/truth.csv --out ${RINS_CLI_OUT}/cal_log)
rins_cli_test(cli_calibrate_log_no_truth 0 "^parameter +online +±3σ +smoothed +±3σ +paper fit +±3σ +unit$"
  calibrate --log ${RINS_CLI_OUT}/sim/imu.csv --out ${RINS_CLI_OUT}/cal_log_no_truth)
set_tests_properties(cli_calibrate_log_truth cli_calibrate_log_no_truth PROPERTIES FIXTURES_REQUIRED rins_cli_sim)
rins_cli_test(cli_calibrate_bad_nan 2 "rins: error: .*bad_nan\\.csv:4: column 'dtheta_y': NaN"
  calibrate --log ${RINS_CLI_DATA}/bad_nan.csv --out ${RINS_CLI_OUT}/cal_bad_nan)
rins_cli_test(cli_calibrate_truth_mismatch 2 "rins: error: .*truth_mismatch\\.csv:4: t = 0\\.11 s does not match"
  calibrate --log ${RINS_CLI_DATA}/good_short.csv --truth ${RINS_CLI_DATA}/truth_mismatch.csv --out ${RINS_CLI_OUT}/cal_mismatch)
rins_cli_test(cli_calibrate_seed_with_log 2 "rins: error: --seed excludes --log"
  calibrate --log ${RINS_CLI_DATA}/good_short.csv --seed 3 --out ${RINS_CLI_OUT}/cal_seed_log)
rins_cli_test(cli_calibrate_truth_needs_log 2 "rins: error: --truth requires --log"
  calibrate --truth ${RINS_CLI_DATA}/truth_mismatch.csv --out ${RINS_CLI_OUT}/cal_truth_no_log)
rins_cli_test(cli_calibrate_negative_rate 2 "rins: error: --states-rate-hz"
  calibrate --duration-s 1 --states-rate-hz -1 --out ${RINS_CLI_OUT}/cal_negative_rate)
rins_cli_test(cli_calibrate_negative_nav_rate 2 "rins: error: --nav-rate-hz"
  calibrate --duration-s 1 --nav-rate-hz -1 --out ${RINS_CLI_OUT}/cal_negative_nav_rate)
rins_cli_test(cli_calibrate_online_only 0 "parameter +truth +estimate +±3σ +error/σ +unit"
  calibrate --duration-s 60 --no-smooth --no-fit --out ${RINS_CLI_OUT}/cal_online_only)

# rins smooth: the iterated smoothers, their figures, bad input
rins_cli_test(cli_smooth 0 "^smoother: fixed point \\(the forward filter augmented with the initial states"
  smooth --duration-s 120 --out ${RINS_CLI_OUT}/smooth)
rins_cli_test(cli_smooth_batch 0 "^smoother: batch least squares, CHOLMOD supernodal LLᵀ, natural ordering"
  smooth --duration-s 120 --method batch --out ${RINS_CLI_OUT}/smooth_batch)
rins_cli_test(cli_smooth_rts 0 "^smoother: RTS, [0-9]+ iterations"
  smooth --duration-s 120 --method rts --out ${RINS_CLI_OUT}/smooth_rts)
# the full layout (28 states): its table rows, named after the layout
rins_cli_test(cli_smooth_full_layout 0 "^lever_x_y +[-0-9.]+ +[-0-9.]+ +[0-9.]+ +[-0-9.]+ +mm"
  smooth --config config/zhang2015-full-size-effect.yaml --duration-s 60 --out ${RINS_CLI_OUT}/smooth_full)
rins_cli_test(cli_smooth_simplicial 0 "CHOLMOD simplicial"
  smooth --duration-s 60 --method batch --cholmod simplicial --iterations 1 --out ${RINS_CLI_OUT}/smooth_simplicial)
rins_cli_test(cli_smooth_log_truth 0 "^parameter +truth +estimate +±3σ +error/σ +unit"
  smooth --log ${RINS_CLI_OUT}/sim/imu.csv --truth ${RINS_CLI_OUT}/sim/truth.csv --out ${RINS_CLI_OUT}/smooth_log)
set_tests_properties(cli_smooth_log_truth PROPERTIES FIXTURES_REQUIRED rins_cli_sim)
rins_cli_test(cli_smooth_bad_method 2 "rins: error: .*--method" smooth --method kalman --out ${RINS_CLI_OUT}/smooth_bad)
rins_cli_test(cli_smooth_bad_iterations 2 "rins: error: .*--iterations" smooth --iterations 0 --out ${RINS_CLI_OUT}/smooth_bad)
rins_cli_test(cli_smooth_bad_nan 2 "rins: error: .*bad_nan\\.csv:4: column 'dtheta_y': NaN"
  smooth --log ${RINS_CLI_DATA}/bad_nan.csv --out ${RINS_CLI_OUT}/smooth_bad_nan)
rins_cli_test(cli_help_calibrate 0 "calibrate +Online calibration filter" --help)
rins_cli_test(cli_calibrate_help 0 "--states-rate-hz" calibrate --help)

# exit 1 for a failure that is not the input's fault, exit 2 for the input the engine refuses:
# two variants of the shipped scenario, written at configure time
file(READ ${PROJECT_SOURCE_DIR}/config/zhang2015.yaml RINS_SHIPPED)
# an initial position σ of 100 km (the bound of the key): valid input, but the batch smoother's
# normal matrix is then too ill-conditioned and CHOLMOD stops (a numerical failure). (An attitude σ
# whose square underflows, this test's earlier trigger, is now refused at load time.)
string(REPLACE "    position_m: [0.1, 0.1, 0.1]" "    position_m: [100000, 100000, 100000]" RINS_VAGUE_SIGMA "${RINS_SHIPPED}")
file(WRITE ${RINS_CLI_OUT}/vague_position_sigma.yaml "${RINS_VAGUE_SIGMA}")
rins_cli_test(cli_smooth_factorization_failed 1 "rins: error: batch smoother: CHOLMOD factorization failed"
  smooth --config ${RINS_CLI_OUT}/vague_position_sigma.yaml --method batch --duration-s 20 --out ${RINS_CLI_OUT}/smooth_vague_sigma)
# a random walk on Δβ, which the batch smoother takes as a constant: bad input
string(REPLACE "  noise:\n" "  noise:\n    dbeta_rw_arcsec_per_sqrt_h: 0.01\n" RINS_DBETA_RW "${RINS_SHIPPED}")
file(WRITE ${RINS_CLI_OUT}/dbeta_random_walk.yaml "${RINS_DBETA_RW}")
rins_cli_test(cli_smooth_dbeta_random_walk 2 "rins: error: batch smoother: dbeta_ax has a random walk. the calibration states after the biases .* must be random constants"
  smooth --config ${RINS_CLI_OUT}/dbeta_random_walk.yaml --method batch --duration-s 20 --out ${RINS_CLI_OUT}/smooth_dbeta_rw)
# rins calibrate degrades: the smoother fails on that scenario, the online result is printed and committed, exit 1
add_test(NAME cli_calibrate_smoother_failed
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_calibrate_degraded.sh $<TARGET_FILE:rins> ${RINS_CLI_OUT}/cal_vague_sigma
          ${RINS_CLI_OUT}/vague_position_sigma.yaml
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# a log with 77 dropped rows accepted with --max-interval-ratio 0: the smoothers do not abort
# calibrate; the whole table is printed and the model verdict says it does not fit (exit 4)
add_test(NAME cli_calibrate_dropped_rows
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_calibrate_dropped_rows.sh $<TARGET_FILE:rins> ${RINS_CLI_OUT}/dropped_rows
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# output folders (tools/output_folder.hpp): a failed run leaves an earlier result byte-identical and no
# temporary; a second run into a folder in use fails at once (exit 2) naming the first; a folder
# where nothing can be created fails at once (exit 2), before the work
add_test(NAME cli_failed_run_leaves_earlier_result
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_failed_run.sh $<TARGET_FILE:rins> ${RINS_CLI_OUT}/failed_run ${RINS_CLI_DATA}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME cli_out_in_use
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_concurrent.sh $<TARGET_FILE:rins> ${RINS_CLI_OUT}/in_use
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME cli_out_read_only
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_readonly.sh $<TARGET_FILE:rins> ${RINS_CLI_OUT}/read_only
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_calibrate_smoother_failed cli_failed_run_leaves_earlier_result cli_out_in_use
  cli_out_read_only PROPERTIES TIMEOUT 600)
set_tests_properties(cli_out_read_only PROPERTIES SKIP_RETURN_CODE 77)

# no silent garbage (issue 13): the output edge refuses non-finite numbers (test_finite); logs that
# pass every reader check but make the navigation diverge or the filter's covariance overflow end
# the run with exit 1, a message naming the time and the log line, and an earlier result intact
rins_add_test(test_finite test_finite.cpp)
add_test(NAME cli_numerical_failures
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_numerical.sh $<TARGET_FILE:rins> ${RINS_CLI_OUT}/numerical
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_numerical_failures PROPERTIES TIMEOUT 600)
# process noise scaled by 1e300 (P overflowed: covariance health failures, exit 3 with a table of
# dashes before) is refused by the option's bound; within [1e-6, 1e6] the runs stay healthy and the
# check says inconsistent (exit 3)
rins_cli_test(cli_consistency_unhealthy 2 "rins: error: --noise-scale: must lie in \\[1e-06, 1e\\+06\\], got 1e300"
  consistency --noise-scale 1e300 --runs 2 --duration-s 20 --skip-s 5 --threads 1 --out ${RINS_CLI_OUT}/consistency_unhealthy)
rins_cli_test(cli_consistency_noise_scale_bound_healthy 3 "INCONSISTENT: state"
  consistency --noise-scale 1e6 --runs 2 --duration-s 20 --skip-s 5 --threads 1 --out ${RINS_CLI_OUT}/consistency_1e6)
# a truth file whose row is not a rotation: bad input, not NaN errors in nav.csv
file(READ ${RINS_CLI_DATA}/truth_mismatch.csv RINS_TRUTH_OK)
string(REPLACE "\n0.05,1,0,0,0," "\n0.05,0,0,0,0," RINS_TRUTH_ZERO_Q "${RINS_TRUTH_OK}")
file(WRITE ${RINS_CLI_OUT}/truth_zero_q.csv "${RINS_TRUTH_ZERO_Q}")
rins_cli_test(cli_truth_not_a_rotation 2 "rins: error: .*truth_zero_q\\.csv:3: column 'q_w': q = \\(q_w, q_x, q_y, q_z\\) is not a unit quaternion \\(\\|q\\| = 0\\)"
  navigate --log ${RINS_CLI_DATA}/good_short.csv --truth ${RINS_CLI_OUT}/truth_zero_q.csv --out ${RINS_CLI_OUT}/cli_truth_zero_q)
# the mutation harness (issue 13, test 3): 988 scenario and 1200 log mutations through the commands;
# no crash, and no non-finite number printed or written by a run that exits 0
add_test(NAME cli_mutation_harness
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/mutate_cli.py --rins $<TARGET_FILE:rins> --source ${PROJECT_SOURCE_DIR}
          --work ${RINS_CLI_OUT}/mutate --jobs 2
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_mutation_harness PROPERTIES TIMEOUT 1800 LABELS long)

# the table of exit codes in the help, from tools/exit_codes.hpp
rins_cli_test(cli_help_exit_codes 0 "^  4  rins calibrate: the error model does not fit" --help)

# the model verdict of rins calibrate: fits on the paper's model; on the full size effect (outside
# the 21 states) it says so and exits 4 after writing every output
rins_cli_test(cli_calibrate_model_fits 0 "^model: fits \\(ZUPT NIS mean"
  calibrate --duration-s 600 --no-smooth --no-fit --out ${RINS_CLI_OUT}/cal_model_fits)
rins_cli_test(cli_calibrate_model_does_not_fit 4 "rins: warning: the filter.s error model does not fit this data \\(the gate rejects"
  calibrate --config config/zhang2015-full-size-effect.yaml --layout paper --duration-s 1300 --no-smooth --no-fit
  --out ${RINS_CLI_OUT}/cal_model_misfit)
# the same data with the scenario's own layout (full): the model fits, exit 0
rins_cli_test(cli_calibrate_full_layout_fits 0 "^model: fits \\(ZUPT NIS mean"
  calibrate --config config/zhang2015-full-size-effect.yaml --duration-s 1300 --no-smooth --no-fit
  --out ${RINS_CLI_OUT}/cal_full_layout)
# layout full_scale (K_g and the accelerometer scale factors): the table has their rows, in ppm, and
# states.csv and calibration.yaml (accel.scale_ppm) carry them
rins_cli_test(cli_calibrate_full_scale_layout 0 "^accel_scale_z +0\\.000 +-?[0-9.]+ +[0-9.]+ +-?[0-9.]+ +ppm"
  calibrate --layout full_scale --duration-s 1300 --no-smooth --no-fit --out ${RINS_CLI_OUT}/cal_full_scale)
set_tests_properties(cli_calibrate_full_scale_layout PROPERTIES FIXTURES_SETUP rins_cli_full_scale)
add_test(NAME cli_calibrate_full_scale_layout_files
  COMMAND bash -c "head -1 $0/states.csv | grep -q ',accel_scale_x,accel_scale_x_sigma,accel_scale_x_true,accel_scale_y,' && grep -q '^    scale_ppm: \\[' $0/calibration.yaml" ${RINS_CLI_OUT}/cal_full_scale)
set_tests_properties(cli_calibrate_full_scale_layout_files PROPERTIES FIXTURES_REQUIRED rins_cli_full_scale)
set_tests_properties(cli_calibrate_model_does_not_fit PROPERTIES FIXTURES_SETUP rins_cli_misfit)
add_test(NAME cli_calibrate_model_does_not_fit_writes_everything
  COMMAND bash -c "for f in states.csv calibration.yaml nav_prior.csv nav_final.csv scenario.resolved.yaml; do test -s $0/$f || { echo missing $f; exit 1; }; done" ${RINS_CLI_OUT}/cal_model_misfit)
set_tests_properties(cli_calibrate_model_does_not_fit_writes_everything PROPERTIES FIXTURES_REQUIRED rins_cli_misfit)

# a run too short for the paper's fit says why its column is empty
rins_cli_test(cli_calibrate_fit_column_explained 0
  "paper fit: no Δβ and lever arms from this run: 1 Z-up and 0 Z-down periods fitted, 0 flip stages used"
  calibrate --duration-s 600 --no-smooth --out ${RINS_CLI_OUT}/cal_600)

# bounds on options and resource estimates (issue 13): bad input, refused before any work, exit 2
rins_cli_test(cli_tune_start_scale_bound 2 "rins: error: --start-scale: must lie in \\[1e-06, 1e\\+06\\], got 1e300"
  tune --start-scale 1e300 --out ${RINS_CLI_OUT}/tune_scale)
rins_cli_test(cli_consistency_epoch_below_sample 2
  "rins: error: consistency: the epoch 1e-07 s is shorter than the sample interval 0.05 s"
  consistency --epoch-s 1e-7 --out ${RINS_CLI_OUT}/cons_epoch)
rins_cli_test(cli_consistency_memory_estimate 2 "rins: error: consistency: 100000 runs of 3600 s at epochs of 0.05 s would keep 1562.4 GB of traces"
  consistency --epoch-s 0.05 --runs 100000 --out ${RINS_CLI_OUT}/cons_memory)
rins_cli_test(cli_duration_bound 2 "rins: error: --duration-s: must lie in \\(0, 2678400\\], got 1e308"
  simulate --duration-s 1e308 --out ${RINS_CLI_OUT}/sim_1e308)
rins_cli_test(cli_smooth_memory_estimate 2 "rins: error: the batch smoother, keeping 26784000 epochs of [0-9.]+ kB, would need about [0-9.]+ GB"
  smooth --duration-s 2678400 --method batch --out ${RINS_CLI_OUT}/smooth_month)
rins_cli_test(cli_allan_memory_estimate 2 "rins: error: allan, keeping 26784000000 samples of 6 sensors, would need about [0-9.]+ GB"
  allan --config ${RINS_CLI_DATA}/month_10khz.yaml --out ${RINS_CLI_OUT}/allan_month)
# a scenario value beyond its physical bound is refused at load time with file:line (rate_hz: 1e308
# was a float-to-integer cast beyond range in the simulator)
string(REPLACE "  rate_hz: 20\n" "  rate_hz: 1e308\n" RINS_HUGE_RATE "${RINS_SHIPPED}")
file(WRITE ${RINS_CLI_OUT}/huge_rate.yaml "${RINS_HUGE_RATE}")
rins_cli_test(cli_scenario_rate_bound 2 "rins: error: .*huge_rate\\.yaml:12: run\\.rate_hz: must lie in \\[1, 10000\\]"
  simulate --config ${RINS_CLI_OUT}/huge_rate.yaml --out ${RINS_CLI_OUT}/sim_huge_rate)
# a rotation scheme with more turns than a profile stores: refused before allocating
rins_cli_test(cli_profile_turn_estimate 2 "rins: error: .*rotation scheme 'tiny_turns': [0-9]+ turns over the run of 2678400 s"
  simulate --config ${RINS_CLI_DATA}/tiny_turns.yaml --out ${RINS_CLI_OUT}/sim_tiny_turns)

# --gaps reject|bridge: the readers' gap detection in every format, the bridge, the inflation, a 1 h log with 1 % of its rows deleted
rins_add_test(test_gaps test_gaps.cpp LONG "GapLongRun.*")
rins_cli_test(cli_gaps_unknown_policy 2 "--gaps.*(reject|bridge)" calibrate --log no.csv --gaps skip)
rins_cli_test(cli_gaps_negative_max_gap 2 "--max-gap.*whole number of missing samples >= 0" calibrate --log no.csv --gaps bridge --max-gap -1)
rins_cli_test(cli_gaps_fractional_max_gap 2 "--max-gap.*whole number" navigate --log no.csv --max-gap 2.5)
rins_cli_test(cli_gaps_allan_refuses_bridge 2 "cannot bridge gaps" allan --log no.csv --gaps bridge)

rins_label_quick(${CMAKE_CURRENT_SOURCE_DIR})

