// Writing speed of the CSV outputs: the rows of nav_prior.csv / nav_final.csv (tools::NavWriter,
// 11 columns, the navigation of the paper's scenario at 200 Hz) and of an IMU log (rins-csv,
// tools::ImuLogWriter, 9 columns), each written whole per iteration into a file of the temporary
// directory. The rows are computed beforehand; the counters are rows/s and bytes/s of the file
// (formatting and the copy into the page cache; the disk is not waited for).

#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <vector>

#include "nav/navigator.hpp"
#include "recorded.hpp"
#include "tools/log_io.hpp"

namespace {

namespace fs = std::filesystem;
using rins::bench::recorded;
using rins::bench::Recorded;

const std::vector<rins::nav::NavState>& nav_states() {
  static const std::vector<rins::nav::NavState> states = [] {
    const Recorded& r = recorded(200.0);
    rins::nav::Navigator nav(r.x0, r.first, r.scenario.prior, r.scenario.nav.vertical);
    std::vector<rins::nav::NavState> out{nav.state()};
    out.reserve(r.samples.size() + 1);
    for (const auto& s : r.samples) {
      nav.push(s);
      out.push_back(nav.state());
    }
    return out;
  }();
  return states;
}

template <class Write>
void count(benchmark::State& state, const fs::path& path, std::size_t rows_per_iteration, Write write) {
  for (auto _ : state) write();
  const auto rows = static_cast<double>(rows_per_iteration) * static_cast<double>(state.iterations());
  state.counters["rows_per_s"] = benchmark::Counter(rows, benchmark::Counter::kIsRate);
  state.counters["MB_per_s"] = benchmark::Counter(
      static_cast<double>(fs::file_size(path)) * static_cast<double>(state.iterations()) / 1e6, benchmark::Counter::kIsRate);
  state.counters["rows"] = static_cast<double>(rows_per_iteration);
  fs::remove(path);
}

void BM_WriteNavCsv(benchmark::State& state) {
  const auto& xs = nav_states();
  const fs::path path = fs::temp_directory_path() / "rins_bench_write_nav.csv";
  count(state, path, xs.size(), [&] {
    rins::tools::NavWriter w(path.string(), false);
    for (const auto& x : xs) w.write(x);
    w.close();
  });
}

void BM_WriteImuCsv(benchmark::State& state) {
  const Recorded& r = recorded(200.0);
  const fs::path path = fs::temp_directory_path() / "rins_bench_write_imu.csv";
  count(state, path, r.samples.size() + 1, [&] {
    rins::tools::ImuLogWriter w(path.string());
    w.write(r.first);
    for (const auto& s : r.samples) w.write(s);
    w.close();
  });
}

BENCHMARK(BM_WriteNavCsv)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_WriteImuCsv)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
