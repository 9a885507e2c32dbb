// Log readers and writers (tools/log_io.hpp, tools/csv.hpp): exact round trips, and every kind of
// bad input rejected with `<file>:<line>: <reason>`.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "config/scenario.hpp"
#include "nav/alignment.hpp"
#include "tools/log_io.hpp"
#include "tools/pipeline.hpp"
#include "models/units.hpp"

namespace fs = std::filesystem;
using namespace rins;
using rins::tools::CsvReaderOptions;
using rins::tools::LogError;

namespace {

constexpr const char* kHeader = "t,dtheta_x,dtheta_y,dtheta_z,dvel_x,dvel_y,dvel_z,enc_x,enc_z";

/// A fresh directory for the running test.
fs::path test_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir =
      fs::path(RINS_BINARY_DIR) / "test_tmp" / "log_io" / (std::string(info->test_suite_name()) + "." + info->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string write_file(const std::string& name, const std::string& text) {
  const fs::path path = test_dir() / name;
  std::ofstream(path, std::ios::binary) << text;
  return path.string();
}

/// A valid row at time t (increments on the order of a 20 Hz navigation-grade IMU).
std::string row(double t, const std::string& tail = "") {
  return std::to_string(t) + ",1e-6,-2e-6,3e-6,0.0001,-0.0002,0.49,0.1,-0.2" + tail + "\n";
}

/// Body of a valid log: header and rows at 0, 0.05, ..., (n−1)·0.05.
std::string valid_log(int n) {
  std::string s = std::string(kHeader) + "\n";
  for (int i = 0; i < n; ++i) s += row(0.05 * i);
  return s;
}

/// Reads the whole IMU log, expecting a LogError; returns its message.
std::string imu_error(const std::string& path, CsvReaderOptions options = {}) {
  try {
    tools::read_imu_log(path, options);
  } catch (const LogError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no LogError for " << path;
  return {};
}

/// The message must name the file, the line and contain every one of `parts`.
void expect_message(const std::string& message, const std::string& path, int line,
                    std::initializer_list<std::string> parts) {
  EXPECT_NE(message.find(path + ":" + std::to_string(line) + ": "), std::string::npos)
      << "message '" << message << "' does not name " << path << ":" << line;
  for (const auto& p : parts)
    EXPECT_NE(message.find(p), std::string::npos) << "message '" << message << "' lacks '" << p << "'";
}

/// Log with row `bad_row` (0-based, data row; file line bad_row + 2) replaced by `text`.
std::string log_with_row(int bad_row, const std::string& text, int n = 6) {
  std::string s = std::string(kHeader) + "\n";
  for (int i = 0; i < n; ++i) s += i == bad_row ? text + "\n" : row(0.05 * i);
  return write_file("bad.csv", s);
}

void expect_same(const models::ImuSample& a, const models::ImuSample& b) {
  // bitwise: == on doubles, and the sign of zero
  EXPECT_EQ(a.t, b.t);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(a.dtheta[i], b.dtheta[i]);
    EXPECT_EQ(a.dvel[i], b.dvel[i]);
    EXPECT_EQ(std::signbit(a.dvel[i]), std::signbit(b.dvel[i]));
  }
  EXPECT_EQ(a.enc_x, b.enc_x);
  EXPECT_EQ(a.enc_z, b.enc_z);
}

}  // namespace

// ---- round trips ------------------------------------------------------------------------------

TEST(ImuLog, RoundTripIsBitExact) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<models::ImuSample> in;
  double t = 0.0;
  for (int k = 0; k < 2000; ++k) {
    models::ImuSample s;
    s.t = t;
    t += 0.05 * (1.0 + 1e-3 * u(rng));
    for (int i = 0; i < 3; ++i) {
      s.dtheta[i] = 1e-5 * u(rng);
      s.dvel[i] = std::ldexp(u(rng), static_cast<int>(40 * u(rng)));
    }
    s.enc_x = std::numbers::pi * u(rng);
    s.enc_z = std::numbers::pi * u(rng);
    in.push_back(s);
  }
  // awkward values: extremes, a subnormal, negative zero, exact thirds
  in[1].dtheta = {std::numeric_limits<double>::min(), std::numeric_limits<double>::denorm_min(), -0.0};
  in[2].dvel = {std::numeric_limits<double>::max(), -std::numeric_limits<double>::max(), 1.0 / 3.0};
  in[3].enc_x = std::numbers::pi;
  const std::string path = (test_dir() / "imu.csv").string();
  tools::write_imu_log(path, in);
  // the values are not physical (random encoder jumps, DBL_MAX increments): the number format is
  // under test here, so the plausibility checks of the reader are off
  tools::CsvReaderOptions no_physics;
  no_physics.max_rate_deg_s = 0.0;
  no_physics.max_specific_force_g = 0.0;
  const auto out = tools::read_imu_log(path, no_physics);
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t k = 0; k < in.size(); ++k) expect_same(out[k], in[k]);
  // with them on, the same file is refused at the first implausible row, naming it
  try {
    tools::read_imu_log(path);
    ADD_FAILURE() << "the implausible log was accepted";
  } catch (const tools::LogError& e) {
    EXPECT_NE(std::string(e.what()).find("imu.csv:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("is beyond the plausible"), std::string::npos) << e.what();
  }
}

TEST(ImuLog, HeaderIsExactlyTheDocumentedOne) {
  const std::string path = (test_dir() / "imu.csv").string();
  tools::write_imu_log(path, std::vector<models::ImuSample>(1));
  std::ifstream f(path);
  std::string header;
  std::getline(f, header);
  EXPECT_EQ(header, kHeader);
}

TEST(ImuLog, ExtraColumnsAreKeptByName) {
  const std::string path = (test_dir() / "imu.csv").string();
  {
    const std::vector<std::string> extra = {"temp_c", "supply_v"};
    tools::ImuLogWriter w(path, extra);
    models::ImuSample s;
    for (int k = 0; k < 3; ++k) {
      s.t = 0.05 * k;
      const double values[] = {20.0 + k, 5.0};
      w.write(s, values);
    }
    w.close();
  }
  tools::ImuLogReader r(path);
  ASSERT_EQ(r.extra_columns().size(), 2u);
  EXPECT_EQ(r.extra_columns()[0], "temp_c");
  EXPECT_EQ(r.extra_columns()[1], "supply_v");
  models::ImuSample s;
  int k = 0;
  while (r.next(s)) {
    ASSERT_EQ(r.extra_values().size(), 2u);
    EXPECT_EQ(r.extra_values()[0], 20.0 + k);
    EXPECT_EQ(r.extra_values()[1], 5.0);
    ++k;
  }
  EXPECT_EQ(k, 3);
}

TEST(ImuLog, AWriteOfTheWrongWidthIsAnInternalErrorNotBadInput) {
  // the caller's mistake, not the input's: std::logic_error (exit 1), not std::invalid_argument (exit 2)
  const std::string path = (test_dir() / "imu.csv").string();
  const std::vector<std::string> extra = {"temp_c"};
  tools::ImuLogWriter w(path, extra);
  const double two[] = {20.0, 5.0};
  try {
    w.write(models::ImuSample{}, two);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    ADD_FAILURE() << "std::invalid_argument: " << e.what();
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("2 extra values for 1 extra columns"), std::string::npos) << e.what();
  }
}

TEST(ImuLog, ToleratesCrLfSpacesAndTrailingBlankLines) {
  std::string s = std::string(kHeader) + "\r\n";
  s += "0, 1e-6 ,0,0,0,0,0.49,0,0\r\n0.05,+1e-6,0,0,0,0,0.49,0,0\r\n\n\n";
  const auto samples = tools::read_imu_log(write_file("ok.csv", s));
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples[0].dtheta.x(), 1e-6);
  EXPECT_EQ(samples[1].dtheta.x(), 1e-6);
  EXPECT_EQ(samples[1].dvel.z(), 0.49);
}

TEST(ImuLog, StreamsFromTheInitialEpoch) {
  const std::string path = write_file("ok.csv", valid_log(4));
  tools::ImuLogReader r(path);
  models::ImuSample s;
  ASSERT_TRUE(r.next(s));
  EXPECT_EQ(s.t, 0.0);
  EXPECT_EQ(r.csv().line(), 2u);
  int n = 1;
  while (r.next(s)) ++n;
  EXPECT_EQ(n, 4);
  EXPECT_FALSE(r.next(s));
}

TEST(ImuLog, SimulatorOutputRoundTrips) {
  config::Scenario sc = config::load_scenario("config/zhang2015.yaml");
  sc.sim.duration_s = 20.0;
  const auto dir = test_dir();
  const auto summary = tools::simulate_to_files(sc, dir);
  EXPECT_EQ(summary.samples, 400u);
  models::Simulator sim(sc.sim);
  const auto samples = tools::read_imu_log(summary.imu_path.string());
  const auto truth = tools::read_truth(summary.truth_path.string());
  ASSERT_EQ(samples.size(), 401u);
  ASSERT_EQ(truth.size(), 401u);
  expect_same(samples[0], sim.initial_sample());
  models::ImuSample s;
  models::TruthState x;
  for (std::size_t k = 1; sim.next(s, x); ++k) {
    expect_same(samples[k], s);
    EXPECT_EQ(truth[k].t, x.t);
    EXPECT_EQ(truth[k].q_s_n.coeffs(), x.q_s_n.coeffs());
    EXPECT_NEAR(truth[k].position.lat_rad, x.position.lat_rad, 1e-15);
    EXPECT_EQ(truth[k].gimbal.theta_x, x.gimbal.theta_x);
    EXPECT_EQ(truth[k].accel_bias_s, x.accel_bias_s);
  }
  EXPECT_TRUE(fs::is_regular_file(dir / "scenario.resolved.yaml"));
}

TEST(Truth, RoundTrip) {
  std::vector<models::TruthState> in(3);
  for (int k = 0; k < 3; ++k) {
    auto& x = in[k];
    x.t = 0.05 * k;
    x.q_s_n = Eigen::Quaterniond(0.5, -0.5, 0.5 + 1e-9 * k, 0.5).normalized();
    x.v_n = {1e-3 * k, -2e-4, 1.0 / 3.0};
    x.position = {0.6977, 2.0305, 50.0 + k};
    x.gimbal.theta_x = 0.1 * k;
    x.gimbal.theta_z = -0.2 * k;
    x.gyro_bias_s = {1e-7, -2e-7, 3e-7};
    x.accel_bias_s = {4.9e-4, -4.9e-4, 1e-5};
  }
  const std::string path = (test_dir() / "truth.csv").string();
  {
    tools::TruthWriter w(path);
    for (const auto& x : in) w.write(x);
    w.close();
  }
  const auto out = tools::read_truth(path);
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t k = 0; k < in.size(); ++k) {
    EXPECT_EQ(out[k].t, in[k].t);
    EXPECT_EQ(out[k].q_s_n.coeffs(), in[k].q_s_n.coeffs());
    EXPECT_EQ(out[k].v_n, in[k].v_n);
    EXPECT_NEAR(out[k].position.lat_rad, in[k].position.lat_rad, 1e-15);  // via degrees
    EXPECT_NEAR(out[k].position.lon_rad, in[k].position.lon_rad, 1e-15);
    EXPECT_EQ(out[k].position.height_m, in[k].position.height_m);
    EXPECT_EQ(out[k].gimbal.theta_x, in[k].gimbal.theta_x);
    EXPECT_EQ(out[k].gimbal.theta_z, in[k].gimbal.theta_z);
    EXPECT_EQ(out[k].gyro_bias_s, in[k].gyro_bias_s);
    EXPECT_EQ(out[k].accel_bias_s, in[k].accel_bias_s);
  }
}

TEST(Nav, PositionOffsetIsInverseOfDifference) {
  const models::Geodetic ref{0.6977, 2.0305, 50.0};
  const Eigen::Vector3d d(12.5, -7.25, 3.0);
  const Eigen::Vector3d back = models::position_difference_enu(models::offset_position(ref, d), ref);
  EXPECT_LT((back - d).norm(), 1e-9);
  // one arc second of latitude is about 30.8 m
  models::Geodetic p = ref;
  p.lat_rad += units::kArcsecToRad;
  EXPECT_NEAR(models::position_difference_enu(p, ref).y(), 30.85, 0.05);
}

TEST(Nav, WriterAddsErrorColumns) {
  models::TruthState truth;
  truth.t = 1.5;
  truth.q_s_n = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  truth.position = {0.6977, 2.0305, 50.0};
  nav::NavState state;
  state.t = 1.5;
  const Eigen::Vector3d phi(10 * units::kArcsecToRad, -20 * units::kArcsecToRad, 30 * units::kArcsecToRad);
  state.q_s_n = nav::perturb_attitude(truth.q_s_n, phi);
  state.v_n = {0.01, -0.02, 0.003};
  state.position = models::offset_position(truth.position, {1.0, -2.0, 0.5});
  const std::string path = (test_dir() / "nav.csv").string();
  {
    tools::NavWriter w(path, /*with_errors=*/true);
    w.write(state, &truth);
    w.close();
  }
  const auto columns = tools::nav_columns(true);
  tools::CsvReader r(path, columns, false);
  std::vector<double> v;
  ASSERT_TRUE(r.next(v));
  ASSERT_EQ(v.size(), 20u);
  EXPECT_NEAR(v[11], 10.0, 1e-3);
  EXPECT_NEAR(v[12], -20.0, 1e-3);
  EXPECT_NEAR(v[13], 30.0, 1e-3);
  EXPECT_NEAR(v[14], 0.01, 1e-15);
  EXPECT_NEAR(v[15], -0.02, 1e-15);
  EXPECT_NEAR(v[17], 1.0, 1e-6);
  EXPECT_NEAR(v[18], -2.0, 1e-6);
  EXPECT_NEAR(v[19], 0.5, 1e-9);
  EXPECT_FALSE(r.next(v));
}

TEST(Nav, WriterWithoutTruthHasStateColumnsOnly) {
  const std::string path = (test_dir() / "nav.csv").string();
  tools::NavWriter w(path, false);
  w.write(nav::NavState{});
  w.close();
  std::ifstream f(path);
  std::string header;
  std::getline(f, header);
  EXPECT_EQ(header, "t,q_w,q_x,q_y,q_z,v_e,v_n,v_u,lat_deg,lon_deg,h_m");
}

// ---- rejections -------------------------------------------------------------------------------

/// A log of six good rows with one row replaced, and what the reader must say about it.
struct BadRow {
  const char* name;
  int row;           ///< 0-based data row; its file line is row + 2
  const char* text;  ///< the replacement row
  std::vector<std::string> reason;
};

void PrintTo(const BadRow& bad, std::ostream* os) { *os << bad.name; }

class ImuLogRejectsRow : public ::testing::TestWithParam<BadRow> {};

TEST_P(ImuLogRejectsRow, NamingFileLineAndReason) {
  const BadRow& bad = GetParam();
  const auto path = log_with_row(bad.row, bad.text);
  const std::string message = imu_error(path);
  expect_message(message, path, bad.row + 2, {});
  for (const auto& part : bad.reason) EXPECT_NE(message.find(part), std::string::npos) << message << " lacks " << part;
}

INSTANTIATE_TEST_SUITE_P(
    ImuLog, ImuLogRejectsRow,
    ::testing::Values(
        BadRow{"TooFewColumns", 2, "0.1,1e-6,0,0,0,0,0.49,0", {"expected 9 fields", "found 8"}},
        BadRow{"TooManyColumns", 1, "0.05,1e-6,0,0,0,0,0.49,0,0,7", {"expected 9 fields", "found 10"}},
        BadRow{"NonNumber", 3, "0.15,1e-6,0,0,abc,0,0.49,0,0", {"column 'dvel_x'", "not a number", "'abc'"}},
        BadRow{"TrailingGarbage", 3, "0.15,1e-6,0,0,0,0,0.49x,0,0", {"column 'dvel_z'", "not a number", "'0.49x'"}},
        BadRow{"NaN", 2, "0.1,1e-6,nan,0,0,0,0.49,0,0", {"column 'dtheta_y'", "NaN"}},
        BadRow{"Inf", 4, "0.2,1e-6,0,0,0,0,0.49,0,-inf", {"column 'enc_z'", "infinite"}},
        BadRow{"OutOfRange", 4, "0.2,1e-6,0,0,0,0,1e999,0,0", {"column 'dvel_z'", "out of the range"}},
        BadRow{"EmptyField", 1, "0.05,1e-6,0,,0,0,0.49,0,0", {"column 'dtheta_z'", "empty field"}},
        BadRow{"TimeBackwards", 3, "0.08,1e-6,0,0,0,0,0.49,0,0", {"time goes backwards", "0.08 s after 0.1 s"}},
        BadRow{"TimeRepeated", 3, "0.1,1e-6,0,0,0,0,0.49,0,0", {"time repeated", "0.1"}}),
    [](const ::testing::TestParamInfo<BadRow>& info) { return std::string(info.param.name); });

TEST(ImuLogRejects, TimeJump) {
  std::string s = std::string(kHeader) + "\n";
  for (double t : {0.0, 0.05, 0.1, 0.15, 0.25, 0.3}) s += row(t);  // one sample lost after 0.15
  const auto path = write_file("jump.csv", s);
  expect_message(imu_error(path), path, 6, {"time jump", "nominal interval 0.05"});
  // the factor is a reader option
  CsvReaderOptions loose;
  loose.max_interval_ratio = 2.5;
  EXPECT_EQ(tools::read_imu_log(path, loose).size(), 6u);
  CsvReaderOptions off;
  off.max_interval_ratio = 0.0;
  EXPECT_EQ(tools::read_imu_log(path, off).size(), 6u);
}

TEST(ImuLogRejects, BlankLineBetweenRows) {
  std::string s = valid_log(3) + "\n" + row(0.15);
  const auto path = write_file("blank.csv", s);
  expect_message(imu_error(path), path, 5, {"blank line"});
}

TEST(ImuLogRejects, MissingColumnInHeader) {
  const auto path = write_file("hdr.csv", "t,dtheta_x,dtheta_y,dtheta_z,dvel_x,dvel_y,dvel_z,enc_x\n" + row(0.0));
  expect_message(imu_error(path), path, 1, {"missing required column 'enc_z'"});
}

TEST(ImuLogRejects, ColumnsOutOfOrder) {
  const auto path = write_file("hdr.csv", "t,dtheta_x,dtheta_y,dtheta_z,dvel_y,dvel_x,dvel_z,enc_x,enc_z\n" + row(0.0));
  expect_message(imu_error(path), path, 1, {"column 'dvel_x' is column 6, expected column 5"});
}

TEST(ImuLogRejects, UnknownColumnInPlaceOfRequired) {
  const auto path =
      write_file("hdr.csv", "time,dtheta_x,dtheta_y,dtheta_z,dvel_x,dvel_y,dvel_z,enc_x,enc_z\n" + row(0.0));
  expect_message(imu_error(path), path, 1, {"missing required column 't'"});
}

TEST(ImuLogRejects, DuplicateOrUnnamedExtraColumn) {
  auto path = write_file("hdr.csv", std::string(kHeader) + ",temp,temp\n" + row(0.0, ",1,2"));
  expect_message(imu_error(path), path, 1, {"duplicate column 'temp'"});
  path = write_file("hdr2.csv", std::string(kHeader) + ",\n" + row(0.0, ",1"));
  expect_message(imu_error(path), path, 1, {"column 10 has an empty name"});
}

TEST(ImuLogRejects, ExtraColumnNonNumber) {
  const auto path =
      write_file("extra.csv", std::string(kHeader) + ",temp_c\n" + row(0.0, ",21.5") + row(0.05, ",warm"));
  expect_message(imu_error(path), path, 3, {"column 'temp_c'", "not a number"});
}

TEST(ImuLogRejects, EmptyFile) {
  const auto path = write_file("empty.csv", "");
  expect_message(imu_error(path), path, 1, {"empty file"});
}

TEST(ImuLogRejects, MissingFile) {
  const std::string path = (test_dir() / "nope.csv").string();
  const std::string m = imu_error(path);
  EXPECT_NE(m.find(path), std::string::npos);
  EXPECT_NE(m.find("cannot open"), std::string::npos);
}

TEST(TruthRejects, BadHeaderAndRows) {
  auto path = write_file("truth.csv", "t,q_w,q_x,q_y,q_z\n0,1,0,0,0\n");
  try {
    tools::read_truth(path);
    ADD_FAILURE() << "no LogError";
  } catch (const LogError& e) {
    expect_message(e.what(), path, 1, {"missing required column 'v_e'"});
  }
}
