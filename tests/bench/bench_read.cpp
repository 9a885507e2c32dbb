// Reading speed of the IMU log formats (--log-format): 1 h at 200 Hz (720 001 rows) of a fixed
// IMU of the paper's scenario, written once per process in every format into the temporary
// directory, then read whole through tools::ImuLogReader (every check on) per iteration.
// Counters: rows/s and bytes/s of the file (the page cache holds it: this is the parser's speed).

#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "config/scenario.hpp"
#include "models/simulator.hpp"
#include "models/units.hpp"
#include "tools/log_io.hpp"

namespace {

namespace fs = std::filesystem;
using rins::tools::LogFormat;

struct Files {
  fs::path dir;
  rins::config::LogMapping map;  // of foreign.csv
};

/// foreign.csv: the same data as another program would write it (rates in deg/s, mg, ms).
void write_foreign(const fs::path& csv, const fs::path& out) {
  rins::tools::ImuLogReader r(csv.string());
  std::ofstream f(out);
  f << "time_ms,gx_dps,gy_dps,gz_dps,ax_mg,ay_mg,az_mg\n";
  f.precision(17);
  const double mg = 1e-3 * rins::units::kStandardGravity;
  rins::models::ImuSample s;
  double t_prev = 0.0;
  for (bool first = true; r.next(s); first = false) {
    const double dt = first ? 1.0 : s.t - t_prev;
    t_prev = s.t;
    const Eigen::Vector3d w = s.dtheta / dt / rins::units::kDegToRad, a = s.dvel / dt / mg;
    f << s.t * 1000.0 << ',' << w.x() << ',' << w.y() << ',' << w.z() << ',' << a.x() << ',' << a.y() << ',' << a.z()
      << '\n';
  }
}

const Files& files() {
  static const Files f = [] {
    Files out;
    out.dir = fs::temp_directory_path() / "rins_bench_read";
    fs::create_directories(out.dir);
    const fs::path csv = out.dir / "imu.csv";
    if (!fs::exists(out.dir / "done")) {
      auto sc = rins::config::load_scenario(std::string(RINS_SOURCE_DIR) + "/config/zhang2015.yaml");
      sc.sim.rate_hz = 200.0;
      sc.sim.duration_s = 3600.0;
      sc.sim.scheme.segments.clear();  // a fixed IMU: every format can hold it
      rins::models::Simulator sim(sc.sim);
      rins::tools::ImuLogWriter w(csv.string());
      w.write(sim.initial_sample());
      rins::models::ImuSample s;
      rins::models::TruthState t;
      while (sim.next(s, t)) w.write(s);
      w.close();
      for (const auto& [format, name] : {std::pair{LogFormat::RinsBin, "imu.rbin"}, std::pair{LogFormat::KfGins, "imu.kfgins"},
                                         std::pair{LogFormat::Psins, "imu.psins"}})
        rins::tools::convert_log(csv.string(), {}, {}, (out.dir / name).string(), format);
      write_foreign(csv, out.dir / "foreign.csv");
      std::ofstream(out.dir / "done") << "ok\n";
    }
    out.map.time = "time_ms";
    out.map.time_unit = rins::config::LogMapping::TimeUnit::Ms;
    out.map.gyro = {"gx_dps", "gy_dps", "gz_dps"};
    out.map.accel = {"ax_mg", "ay_mg", "az_mg"};
    out.map.kind = rins::config::LogMapping::Kind::Rates;
    out.map.gyro_unit = rins::config::LogMapping::AngleUnit::Deg;
    out.map.accel_unit = rins::config::LogMapping::AccelUnit::MilliG;
    out.map.encoders.clear();
    return out;
  }();
  return f;
}

void read(benchmark::State& state, LogFormat format, const char* name) {
  const Files& f = files();
  const fs::path path = f.dir / name;
  const auto size = static_cast<double>(fs::file_size(path));
  std::size_t rows = 0;
  for (auto _ : state) {
    rins::tools::ImuLogReader r(path.string(), {format, f.map});
    rins::models::ImuSample s;
    while (r.next(s)) ++rows;
    benchmark::DoNotOptimize(s.dvel);
  }
  state.counters["rows_per_s"] = benchmark::Counter(static_cast<double>(rows), benchmark::Counter::kIsRate);
  state.counters["MB_per_s"] = benchmark::Counter(
      size * static_cast<double>(state.iterations()) / 1e6, benchmark::Counter::kIsRate);
  state.counters["rows"] = static_cast<double>(rows / std::max<std::size_t>(1, state.iterations()));
}

void BM_ReadRinsCsv(benchmark::State& state) { read(state, LogFormat::RinsCsv, "imu.csv"); }
void BM_ReadRinsBin(benchmark::State& state) { read(state, LogFormat::RinsBin, "imu.rbin"); }
void BM_ReadKfGins(benchmark::State& state) { read(state, LogFormat::KfGins, "imu.kfgins"); }
void BM_ReadPsins(benchmark::State& state) { read(state, LogFormat::Psins, "imu.psins"); }
void BM_ReadCsvMap(benchmark::State& state) { read(state, LogFormat::CsvMap, "foreign.csv"); }
BENCHMARK(BM_ReadRinsCsv)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_ReadRinsBin)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_ReadKfGins)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_ReadPsins)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_ReadCsvMap)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
