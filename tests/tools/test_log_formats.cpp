// The log formats of --log-format (tools/log_io.hpp, tools/bin_log.hpp): round trips, the same
// log in every format gives the same results, the axis mappings against hand-computed values,
// csv-map units, and bad input with its file:line or file:offset.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>

#include "config/scenario.hpp"
#include "models/units.hpp"
#include "tools/calibrate.hpp"
#include "tools/log_io.hpp"
#include "tools/pipeline.hpp"

namespace rins::test {
namespace {

namespace fs = std::filesystem;
using tools::LogFormat;
using tools::LogFormatSpec;

const std::string kScenarioPath = std::string(RINS_SOURCE_DIR) + "/config/zhang2015.yaml";

fs::path out_dir(const std::string& name) {
  const fs::path dir = fs::path(RINS_BINARY_DIR) / "test_log_formats_out" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& p, const std::string& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << b;
}

config::Scenario scenario(double duration_s, bool fixed_imu = false) {
  config::Scenario s = config::load_scenario(kScenarioPath);
  s.sim.duration_s = duration_s;
  if (fixed_imu) s.sim.scheme.segments.clear();  // the gimbals locked at their start angles
  return s;
}

/// A simulated log with an extra column temp_c (a made-up temperature, exact in binary).
fs::path simulated_log(const config::Scenario& s, const fs::path& dir, bool with_temperature = true) {
  const tools::SimulateSummary sim = tools::simulate_to_files(s, dir / "sim");
  if (!with_temperature) return sim.imu_path;
  const auto samples = tools::read_imu_log(sim.imu_path.string());
  const std::string extra[] = {"temp_c"};
  tools::ImuLogWriter w((dir / "imu_temp.csv").string(), extra);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double temp[] = {20.0 + 0.125 * static_cast<double>(i % 64)};
    w.write(samples[i], temp);
  }
  w.close();
  return dir / "imu_temp.csv";
}

/// rins calibrate --no-smooth --no-fit of a log.
tools::CalibrateSummary calibrate_log(const config::Scenario& s, const fs::path& log, const LogFormatSpec& format,
                                      const fs::path& out) {
  tools::CalibrateInputs in;
  in.source.log_path = log.string();
  in.source.log_format = format;
  in.out_dir = out;
  in.smooth = false;
  in.fit = false;
  return tools::calibrate(s, in);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const tools::LogError& e) {
    return e.what();
  }
  return "(no LogError)";
}

std::string read_error(const fs::path& path, LogFormat format) {
  return error_of([&] {
    tools::ImuLogReader r(path.string(), LogFormatSpec{format, {}});
    models::ImuSample s;
    while (r.next(s)) {
    }
  });
}

TEST(LogFormats, CsvToBinToCsvIsBitIdentical) {
  const fs::path dir = out_dir("round_trip");
  const fs::path csv = simulated_log(scenario(30.0), dir);
  const auto bin = tools::convert_log(csv.string(), {}, {}, (dir / "imu.rbin").string(), LogFormat::RinsBin);
  EXPECT_EQ(bin.rows, 601u);
  EXPECT_EQ(bin.extra_columns, 1u);
  EXPECT_NEAR(bin.rate_hz, 20.0, 1e-9);
  tools::convert_log((dir / "imu.rbin").string(), {LogFormat::RinsBin, {}}, {}, (dir / "back.csv").string(),
                     LogFormat::RinsCsv);
  const std::string original = bytes(csv);
  ASSERT_GT(original.size(), 10000u);
  EXPECT_TRUE(original == bytes(dir / "back.csv"));
  // the binary file: header, 601 records of 10 doubles in one block (+ count and CRC), end record
  const std::string b = bytes(dir / "imu.rbin");
  EXPECT_EQ(b.substr(0, 8), std::string("RINSBIN\0", 8));
  tools::BinLogReader r((dir / "imu.rbin").string(), {});
  EXPECT_EQ(r.columns().size(), 10u);
  EXPECT_EQ(r.columns()[9], "temp_c");
  EXPECT_EQ(r.units()[4], "m/s");
  EXPECT_EQ(b.size(), r.bytes_read() + 601u * 80u + 8u + 16u);
}

TEST(LogFormats, RinsBinGivesTheSameCalibrationToTheLastDigit) {
  const fs::path dir = out_dir("bin_calibrate");
  const config::Scenario s = scenario(120.0);
  const fs::path csv = simulated_log(s, dir);
  tools::convert_log(csv.string(), {}, {}, (dir / "imu.rbin").string(), LogFormat::RinsBin);
  const auto a = calibrate_log(s, csv, {LogFormat::RinsCsv, {}}, dir / "csv");
  const auto b = calibrate_log(s, dir / "imu.rbin", {LogFormat::RinsBin, {}}, dir / "bin");
  EXPECT_EQ(a.samples, 2400u);
  EXPECT_EQ(a.samples, b.samples);
  EXPECT_EQ(a.estimate.sigma, b.estimate.sigma);
  ASSERT_EQ(a.table.size(), b.table.size());
  for (std::size_t i = 0; i < a.table.size(); ++i) EXPECT_EQ(a.table[i].estimate, b.table[i].estimate) << a.table[i].name;
  EXPECT_TRUE(bytes(dir / "csv" / "states.csv") == bytes(dir / "bin" / "states.csv"));
  EXPECT_TRUE(bytes(dir / "csv" / "nav_final.csv") == bytes(dir / "bin" / "nav_final.csv"));
  // the extra column temp_c is carried into states.csv: the value of the sample of each row
  static constexpr std::string_view kT[] = {"t"};
  tools::CsvReader states((dir / "bin" / "states.csv").string(), kT, true, tools::CsvReaderOptions{0.0});
  ASSERT_EQ(states.columns().back(), "temp_c");
  std::vector<double> row;
  std::size_t rows = 0;
  while (states.next(row)) {
    const auto i = static_cast<std::size_t>(std::llround(row[0] * 20.0));  // the log starts at t = 0, 20 Hz
    EXPECT_EQ(row.back(), 20.0 + 0.125 * static_cast<double>(i % 64)) << "t = " << row[0];
    ++rows;
  }
  EXPECT_GT(rows, 1000u);
}

TEST(LogFormats, KfGinsAndPsinsOfAFixedImuNavigateAsTheCsv) {
  const fs::path dir = out_dir("fixed_imu");
  const config::Scenario s = scenario(60.0, /*fixed_imu=*/true);
  const fs::path csv = simulated_log(s, dir, /*with_temperature=*/false);
  for (const auto& smp : tools::read_imu_log(csv.string())) ASSERT_TRUE(smp.enc_x == 0.0 && smp.enc_z == 0.0);
  tools::convert_log(csv.string(), {}, {}, (dir / "imu.kfgins").string(), LogFormat::KfGins);
  tools::convert_log(csv.string(), {}, {}, (dir / "imu.psins").string(), LogFormat::Psins);
  const auto nav = [&](const fs::path& log, LogFormat format, const std::string& name) {
    tools::NavigateInputs in;
    in.log_path = log.string();
    in.out_dir = dir / name;
    in.log_format.format = format;
    return tools::navigate_log(s, in);
  };
  const auto a = nav(csv, LogFormat::RinsCsv, "nav_csv");
  const auto k = nav(dir / "imu.kfgins", LogFormat::KfGins, "nav_kfgins");
  const auto p = nav(dir / "imu.psins", LogFormat::Psins, "nav_psins");
  EXPECT_EQ(a.rows, 1201u);
  EXPECT_EQ(k.rows, a.rows);
  EXPECT_EQ(p.rows, a.rows);
  const std::string ref = bytes(dir / "nav_csv" / "nav.csv");
  EXPECT_TRUE(ref == bytes(dir / "nav_kfgins" / "nav.csv"));
  EXPECT_TRUE(ref == bytes(dir / "nav_psins" / "nav.csv"));
}

TEST(LogFormats, KfGinsFrdAxesMapToRightForwardUp) {
  // a level FRD IMU at rest, forward = north: the specific force is up, along −z_FRD; gyro increments
  // (1, 2, 3) µrad about FRD x (forward), y (right), z (down)
  const fs::path dir = out_dir("kfgins_axes");
  const double dt = 0.005, g = 9.8;
  std::ostringstream text;
  text << "100.000 0 0 0 0 0 0\n";
  text << "100.005 1e-6 2e-6 3e-6 0.001 -0.002 " << -g * dt << "\n";
  write_bytes(dir / "a.txt", text.str());
  tools::ImuLogReader r((dir / "a.txt").string(), LogFormatSpec{LogFormat::KfGins, {}});
  models::ImuSample s;
  ASSERT_TRUE(r.next(s));
  ASSERT_TRUE(r.next(s));
  EXPECT_EQ(s.t, 100.005);
  // s = (right, forward, up) = (y_FRD, x_FRD, −z_FRD)
  EXPECT_EQ(s.dtheta.x(), 2e-6);
  EXPECT_EQ(s.dtheta.y(), 1e-6);
  EXPECT_EQ(s.dtheta.z(), -3e-6);
  EXPECT_EQ(s.dvel.x(), -0.002);
  EXPECT_EQ(s.dvel.y(), 0.001);
  EXPECT_EQ(s.dvel.z(), g * dt);
  EXPECT_EQ(s.enc_x, 0.0);
  EXPECT_EQ(s.enc_z, 0.0);
  EXPECT_FALSE(r.next(s));
  (void)dt;
}

TEST(LogFormats, PsinsRowsAreWmVmT) {
  const fs::path dir = out_dir("psins_rows");
  write_bytes(dir / "a.txt", "1e-6\t2e-6\t3e-6\t0.1\t0.2\t0.3\t0.01\n2e-6, 3e-6, 4e-6, 0.1, 0.2, 0.3, 0.02\n");
  tools::ImuLogReader r((dir / "a.txt").string(), LogFormatSpec{LogFormat::Psins, {}});
  models::ImuSample s;
  ASSERT_TRUE(r.next(s));
  ASSERT_TRUE(r.next(s));
  EXPECT_EQ(s.t, 0.02);
  EXPECT_EQ(s.dtheta, Eigen::Vector3d(2e-6, 3e-6, 4e-6));
  EXPECT_EQ(s.dvel, Eigen::Vector3d(0.1, 0.2, 0.3));
}

/// The log as another program would write it: rates in deg/s, specific force in mg, time in ms,
/// the axes s turned 180° about x (x, −y, −z: FRD against FLU, docs/DESIGN.md §3.3), the encoders
/// in degrees (θz' = −θz about the flipped z), a temperature column.
void write_foreign(const fs::path& csv, const fs::path& out) {
  const auto samples = tools::read_imu_log(csv.string());
  std::ofstream f(out);
  f << "time_ms,gx_dps,gy_dps,gz_dps,ax_mg,ay_mg,az_mg,outer_deg,inner_deg,temp_c\n";
  f.precision(17);
  const double mg = 1e-3 * units::kStandardGravity;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto& s = samples[i];
    const double dt = i == 0 ? 1.0 : s.t - samples[i - 1].t;  // the first row's increments are not used
    const Eigen::Vector3d w = s.dtheta / dt / units::kDegToRad, a = s.dvel / dt / mg;
    f << s.t * 1000.0 << ',' << w.x() << ',' << -w.y() << ',' << -w.z() << ',' << a.x() << ',' << -a.y() << ','
      << -a.z() << ',' << s.enc_x / units::kDegToRad << ',' << -s.enc_z / units::kDegToRad << ',' << 21.5 << '\n';
  }
}

const char* kForeignLogSection = R"(
log:
  time: time_ms
  time_unit: ms
  gyro: [gx_dps, gy_dps, gz_dps]
  accel: [ax_mg, ay_mg, az_mg]
  kind: rates
  gyro_unit: deg
  accel_unit: mg
  axes: [x, -y, -z]
  encoders: [outer_deg, inner_deg]
  encoder_unit: deg
)";

TEST(LogFormats, CsvMapInDegPerSecondMgMillisecondsAndFlippedAxesGivesTheSameEstimate) {
  const fs::path dir = out_dir("csv_map");
  config::Scenario s = scenario(600.0);
  const fs::path csv = simulated_log(s, dir, false);
  write_foreign(csv, dir / "foreign.csv");
  const std::string yaml = bytes(kScenarioPath) + kForeignLogSection;
  const config::Scenario mapped = config::parse_scenario(yaml, "mapped.yaml");
  EXPECT_EQ(mapped.log.kind, config::LogMapping::Kind::Rates);
  {  // the mapping alone. Each time carries a few roundings of |t|·ε (t·1000 written, read, ·1e-3),
    // so the interval dt, a difference of two of them, is off by up to ~4ε|t| absolute; an increment
    // rate·dt inherits that relative error ε_dt = 4ε|t|/dt (1e-11 at t = 600 s, dt = 50 ms), plus a
    // few ε of the unit conversions. Encoder angles carry no dt: a few ε of their value.
    tools::ImuLogReader a(csv.string());
    tools::ImuLogReader b((dir / "foreign.csv").string(), LogFormatSpec{LogFormat::CsvMap, mapped.log});
    ASSERT_EQ(b.extra_columns().size(), 1u);
    EXPECT_EQ(b.extra_columns()[0], "temp_c");
    constexpr double eps = std::numeric_limits<double>::epsilon();
    models::ImuSample x, y;
    double t_prev = 0.0;
    while (a.next(x)) {
      ASSERT_TRUE(b.next(y));
      EXPECT_NEAR(y.t, x.t, 4.0 * eps * std::abs(x.t));
      if (b.csv().line() > 2) {  // row 1 is t0 (increments unused, 0 for rates)
        const double rel = 4.0 * eps * std::abs(x.t) / (x.t - t_prev) + 16.0 * eps;
        for (int i = 0; i < 3; ++i) {
          EXPECT_NEAR(y.dtheta[i], x.dtheta[i], rel * std::abs(x.dtheta[i])) << "t = " << x.t;
          EXPECT_NEAR(y.dvel[i], x.dvel[i], rel * std::abs(x.dvel[i])) << "t = " << x.t;
        }
      }
      EXPECT_NEAR(y.enc_x, x.enc_x, 8.0 * eps * std::abs(x.enc_x));
      EXPECT_NEAR(y.enc_z, x.enc_z, 8.0 * eps * std::abs(x.enc_z));
      EXPECT_EQ(b.extra_values()[0], 21.5);
      t_prev = x.t;
    }
    EXPECT_FALSE(b.next(y));
  }
  const auto a = calibrate_log(s, csv, {LogFormat::RinsCsv, {}}, dir / "csv");
  const auto b = calibrate_log(s, dir / "foreign.csv", {LogFormat::CsvMap, mapped.log}, dir / "mapped");
  ASSERT_EQ(a.table.size(), b.table.size());
  // the inputs differ by the rounding bounds above (at most ~1e-11 relative, in dt); the filter is a
  // smooth map of its inputs, so each estimate moves by a like fraction of its σ: 1e-9 σ leaves a
  // margin of ~40 over the measured 2.4e-11 σ (docs/VALIDATION.md)
  double worst = 0.0;
  for (std::size_t i = 0; i < a.table.size(); ++i) {
    worst = std::max(worst, std::abs(b.table[i].estimate - a.table[i].estimate) / a.table[i].sigma);
    EXPECT_NEAR(b.table[i].estimate, a.table[i].estimate, 1e-9 * a.table[i].sigma) << a.table[i].name;
    EXPECT_NEAR(b.table[i].sigma, a.table[i].sigma, 1e-9 * a.table[i].sigma) << a.table[i].name;
  }
  std::printf("csv-map against rins-csv: largest |estimate difference| / sigma = %.3g\n", worst);
}

TEST(LogFormats, BadBinaryInputNamesTheOffset) {
  const fs::path dir = out_dir("bad_bin");
  const fs::path csv = simulated_log(scenario(10.0), dir, false);
  tools::convert_log(csv.string(), {}, {}, (dir / "good.rbin").string(), LogFormat::RinsBin);
  const std::string good = bytes(dir / "good.rbin");
  tools::BinLogReader header((dir / "good.rbin").string(), {});
  const std::size_t h = header.bytes_read();
  const auto variant = [&](const std::string& name, const std::string& b) {
    write_bytes(dir / name, b);
    return read_error(dir / name, LogFormat::RinsBin);
  };
  std::string magic = good;
  magic[0] = 'X';
  EXPECT_NE(variant("magic.rbin", magic).find("magic.rbin:offset 0: not a rins-bin log: bad magic"), std::string::npos);
  std::string version = good;
  version[8] = 2;
  EXPECT_NE(variant("version.rbin", version).find("version.rbin:offset 8: format version 2 is not supported"),
            std::string::npos);
  std::string header_crc = good;
  header_crc[40] ^= 1;  // in the column table
  EXPECT_NE(variant("header.rbin", header_crc).find("header checksum mismatch"), std::string::npos);
  std::string record = good;
  record[h + 4 + 8 * 9 * 5 + 3] ^= 0x10;  // record 6
  EXPECT_NE(variant("crc.rbin", record).find("crc.rbin:offset " + std::to_string(h) + ": block checksum mismatch"),
            std::string::npos);
  const std::string cut = good.substr(0, h + 4 + 8 * 9 * 7 + 5);
  EXPECT_NE(variant("cut.rbin", cut).find("truncated record"), std::string::npos);
  const std::string no_end = good.substr(0, good.size() - 16);
  EXPECT_NE(variant("no_end.rbin", no_end).find("the file ends without the end record"), std::string::npos);
  EXPECT_NE(variant("trailing.rbin", good + "x").find("bytes after the end record"), std::string::npos);
  // a refused header closes its file (the reader threw from its constructor): no descriptor leaks
  const auto open_files = [] { return std::distance(fs::directory_iterator("/proc/self/fd"), fs::directory_iterator()); };
  const auto before = open_files();
  for (int i = 0; i < 100; ++i) variant("magic.rbin", magic);
  EXPECT_EQ(open_files(), before);
  // a CSV read as rins-bin, and a rins-bin read as CSV
  EXPECT_NE(read_error(csv, LogFormat::RinsBin).find("bad magic"), std::string::npos);
  EXPECT_NE(read_error(dir / "good.rbin", LogFormat::RinsCsv).find("good.rbin:1:"), std::string::npos);
}

TEST(LogFormats, BadTextInputNamesTheLine) {
  const fs::path dir = out_dir("bad_text");
  write_bytes(dir / "kf.txt", "1.00 0 0 0 0 0 0\n1.01 0 0 0 0 0 0.098\n1.02 0 0 0 0 0.098\n");
  EXPECT_NE(read_error(dir / "kf.txt", LogFormat::KfGins).find("kf.txt:3: expected 7 fields"), std::string::npos);
  write_bytes(dir / "kf2.txt", "1.00 0 0 0 0 0 0\n1.01 0 0 x 0 0 0.098\n");
  EXPECT_NE(read_error(dir / "kf2.txt", LogFormat::KfGins).find("kf2.txt:2: column 'dtheta_z': not a number"),
            std::string::npos);
  write_bytes(dir / "ps.txt", "0 0 0 0 0 0 0.01\n0 0 0 0 0 0 0.005\n");
  EXPECT_NE(read_error(dir / "ps.txt", LogFormat::Psins).find("ps.txt:2: time goes backwards: t = 0.005 s"),
            std::string::npos);
  // csv-map: a column the section names is missing from the header
  config::LogMapping m;
  m.gyro = {"gx", "gy", "gz"};
  write_bytes(dir / "map.csv", "t,gx,gy,dvel_x,dvel_y,dvel_z,enc_x,enc_z\n0,0,0,0,0,0,0,0\n");
  const std::string e = error_of([&] { tools::ImuLogReader r((dir / "map.csv").string(), {LogFormat::CsvMap, m}); });
  EXPECT_NE(e.find("map.csv:1: missing column 'gz' (named by log.gyro of the scenario)"), std::string::npos);
}

TEST(LogFormats, BadLogSectionKeysNameTheLine) {
  const std::string base = bytes(kScenarioPath);
  const auto base_lines = static_cast<int>(std::count(base.begin(), base.end(), '\n'));
  const auto error = [&](const std::string& section) {
    try {
      config::parse_scenario(base + section, "s.yaml");
    } catch (const config::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  const std::string at = "s.yaml:" + std::to_string(base_lines + 3) + ": log.";
  EXPECT_NE(error("log:\n  time: t\n  gyro_units: deg\n").find(at + "gyro_units: unknown key (did you mean 'gyro_unit'?)"),
            std::string::npos);
  EXPECT_NE(error("log:\n  time: t\n  gyro_unit: grad\n").find(at + "gyro_unit: must be one of: rad, deg, mrad, arcsec"),
            std::string::npos);
  EXPECT_NE(error("log:\n  time: t\n  axes: [x, y, -z]\n").find(at + "axes: must be a proper rotation"),
            std::string::npos);
  EXPECT_NE(error("log:\n  time: t\n  gyro: [a, b]\n").find(at + "gyro: expected a list of 3 names"), std::string::npos);
  EXPECT_NE(error("log:\n  time: t\n  accel_unit: m/s2\n").find(at + "accel_unit: m/s2 is a unit of specific force"),
            std::string::npos);
  EXPECT_NE(error("log:\n  time: t\n  axes: [y, x, -z]\n").find(at + "axes: with encoders"), std::string::npos);
  EXPECT_EQ(error("log:\n  time: t\n  axes: [y, x, -z]\n  encoders: []\n"), "(no error)");
  // the resolved scenario keeps the section
  const config::Scenario s = config::parse_scenario(base + kForeignLogSection, "s.yaml");
  const config::Scenario back = config::parse_scenario(config::to_yaml(s), "resolved.yaml");
  EXPECT_EQ(back.log.axes, s.log.axes);
  EXPECT_EQ(back.log.encoders, s.log.encoders);
  EXPECT_EQ(back.log.accel_unit, config::LogMapping::AccelUnit::MilliG);
  EXPECT_EQ(back.log.time_unit, config::LogMapping::TimeUnit::Ms);
}

}  // namespace
}  // namespace rins::test
