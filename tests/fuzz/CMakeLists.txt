# tests/fuzz: fuzz targets of the input readers (README "Sanitizers and fuzzing").
#   fuzz_imu_log   tools::ImuLogReader (every --log)
#   fuzz_truth     tools::TruthReader (every --truth)
#   fuzz_scenario  config::parse_scenario, and the round trip through to_yaml
#   fuzz_bin_log   the rins-bin reader (--log-format rins-bin), raw and inside well-formed files
#   fuzz_text_logs the kf-gins, psins and csv-map readers
# Each defines LLVMFuzzerTestOneInput. In a normal build it is linked with replay_main.cpp and
# its seed corpus (corpus/<target>/) is a quick test, fuzz_replay_<target>. With -DRINS_FUZZ=ON
# (clang; run_fuzz.sh configures such a tree) it is linked with libFuzzer instead, against a
# small library of the log reader sources (and finite.cpp, for the path shown in errors), so
# that only what the targets need is built.
set(RINS_FUZZ_TARGETS imu_log truth scenario bin_log text_logs)

if(RINS_FUZZ)
  add_library(rins_fuzz_log_io STATIC ${PROJECT_SOURCE_DIR}/tools/csv.cpp ${PROJECT_SOURCE_DIR}/tools/log_io.cpp
    ${PROJECT_SOURCE_DIR}/tools/bin_log.cpp ${PROJECT_SOURCE_DIR}/tools/finite.cpp)
  find_package(ZLIB REQUIRED)
  target_include_directories(rins_fuzz_log_io PUBLIC ${RINS_STAGE}/tools_lib)
  target_link_libraries(rins_fuzz_log_io PUBLIC rins_simulator rins_nav rins_models rins_rotation rins_config ZLIB::ZLIB)
  target_compile_options(rins_fuzz_log_io PRIVATE ${RINS_WARNINGS})
  set(RINS_FUZZ_LOG_LIB rins_fuzz_log_io)
else()
  set(RINS_FUZZ_LOG_LIB rins_tools_lib)
endif()

foreach(t ${RINS_FUZZ_TARGETS})
  if(t STREQUAL "scenario")
    set(lib rins_config)
  else()
    set(lib ${RINS_FUZZ_LOG_LIB})
  endif()
  if(RINS_FUZZ)
    add_executable(fuzz_${t} fuzz_${t}.cpp)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(fuzz_${t} fuzz_${t}.cpp replay_main.cpp)
    add_test(NAME fuzz_replay_${t} COMMAND fuzz_${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
    set_tests_properties(fuzz_replay_${t} PROPERTIES TIMEOUT 300)
  endif()
  target_link_libraries(fuzz_${t} PRIVATE ${lib})
  target_compile_options(fuzz_${t} PRIVATE ${RINS_WARNINGS})
endforeach()

if(NOT RINS_FUZZ)
  # A short libFuzzer campaign in its own clang build tree, 120 s shared among the targets;
  # skipped, visibly, where clang or its fuzzer runtime is not installed.
  list(LENGTH RINS_FUZZ_TARGETS n_targets)
  math(EXPR seconds_per_target "120 / ${n_targets}")
  add_test(NAME fuzz_short
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${PROJECT_BINARY_DIR}/fuzz-clang ${seconds_per_target})
  set_tests_properties(fuzz_short PROPERTIES LABELS long TIMEOUT 1800 SKIP_RETURN_CODE 77)
  rins_label_quick(${CMAKE_CURRENT_SOURCE_DIR})
endif()
