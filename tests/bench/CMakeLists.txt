# Benchmarks (Google Benchmark), not part of ctest: ./build/tests/bench/rins_bench
find_package(benchmark REQUIRED)
add_executable(rins_bench bench_nav.cpp bench_filter.cpp bench_week.cpp bench_read.cpp bench_smoother.cpp bench_allan.cpp bench_write.cpp)
target_link_libraries(rins_bench PRIVATE rins_tools_lib rins_config rins_filter rins_simulator benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(rins_bench PRIVATE RINS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(rins_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # support/week_run.hpp
target_compile_options(rins_bench PRIVATE ${RINS_WARNINGS})

# Check for speed work (not ctest): the filter's end state after the 1 h paper scenario, written
# and compared between builds (see the file's header).
add_executable(rins_filter_digest filter_digest.cpp)
target_link_libraries(rins_filter_digest PRIVATE rins_config rins_filter rins_simulator)
target_compile_definitions(rins_filter_digest PRIVATE RINS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(rins_filter_digest PRIVATE ${RINS_WARNINGS})
