// Gaps in a log (--gaps reject|bridge, tools/csv.hpp GapPolicy): the readers' gap detection in
// every format with a time column, the bridge of the lost samples (nav::bridge_gap) against the
// kinematics of a turn, the inflation (filter::gap_variance) against a Monte Carlo of the
// interpolation it models, and a 1 h log with 1 % of its rows deleted calibrated across them.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "filter/gap_noise.hpp"
#include "nav/gap_bridge.hpp"
#include "rotation/kinematics.hpp"
#include "tools/calibrate.hpp"
#include "tools/log_io.hpp"
#include "tools/pipeline.hpp"

namespace rins::test {
namespace {

namespace fs = std::filesystem;
using tools::GapPolicy;
using tools::LogFormat;

fs::path out_dir(const std::string& name) {
  const fs::path dir = fs::path(RINS_BINARY_DIR) / "test_gaps_out" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_text(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

tools::CsvReaderOptions options(GapPolicy policy, std::uint32_t max_gap = 10) {
  tools::CsvReaderOptions o;
  o.gaps = policy;
  o.max_gap = max_gap;
  return o;
}

/// Reads the whole log; returns the gap() of each row and the error message (empty: none).
std::pair<std::vector<std::uint32_t>, std::string> read(const fs::path& p, const tools::LogFormatSpec& spec,
                                                        const tools::CsvReaderOptions& o) {
  std::vector<std::uint32_t> gaps;
  try {
    tools::ImuLogReader r(p.string(), spec, o);
    models::ImuSample s;
    while (r.next(s)) gaps.push_back(r.gap());
  } catch (const tools::LogError& e) {
    return {gaps, e.what()};
  }
  return {gaps, ""};
}

// Times 0, 0.01, 0.02, 0.03, then 0.06 (0.04 and 0.05 lost: 2 missing samples), 0.07; `t_gap`
// replaces 0.06 (an irregular step).
std::vector<double> times(double t_gap = 0.06) { return {0.0, 0.01, 0.02, 0.03, t_gap, 0.07}; }

/// One log of `format` with these times (a fixed IMU at rest: increments of 1 g up).
fs::path write_log(const fs::path& dir, LogFormat format, const std::vector<double>& t) {
  const fs::path p = dir / (std::string("log.") + std::string(tools::log_format_name(format)));
  if (format == LogFormat::CsvMap) {  // rates in deg/s and g, time in ms
    std::ostringstream os;
    os << "time_ms,wx,wy,wz,fx,fy,fz\n";
    for (double ti : t) os << ti * 1e3 << ",0,0,0.001,0,0,1\n";
    write_text(p, os.str());
    return p;
  }
  tools::AnyImuLogWriter w(p.string(), format, 100.0);
  for (std::size_t i = 0; i < t.size(); ++i) {
    models::ImuSample s;
    s.t = t[i];
    if (i > 0) s.dvel = Eigen::Vector3d(0.0, 0.0, 9.8 * 0.01);
    w.write(s);
  }
  w.close();
  return p;
}

tools::LogFormatSpec spec_of(LogFormat f) {
  tools::LogFormatSpec spec{f, {}};
  if (f == LogFormat::CsvMap) {
    spec.map.time = "time_ms";
    spec.map.time_unit = config::LogMapping::TimeUnit::Ms;
    spec.map.gyro = {"wx", "wy", "wz"};
    spec.map.accel = {"fx", "fy", "fz"};
    spec.map.kind = config::LogMapping::Kind::Rates;
    spec.map.gyro_unit = config::LogMapping::AngleUnit::Deg;
    spec.map.accel_unit = config::LogMapping::AccelUnit::G;
    spec.map.encoders = {};
  }
  return spec;
}

/// Where the row after the gap (the 5th data row) is: "<file>:<line>", or ":offset " for rins-bin.
std::string row_after_gap(const fs::path& p, LogFormat f) {
  switch (f) {
    case LogFormat::RinsCsv:
    case LogFormat::CsvMap: return p.filename().string() + ":6: ";
    case LogFormat::KfGins:
    case LogFormat::Psins: return p.filename().string() + ":5: ";
    case LogFormat::RinsBin: return p.filename().string() + ":offset ";
  }
  return "";
}

class GapReaders : public ::testing::TestWithParam<LogFormat> {};

TEST_P(GapReaders, CountTheMissingSamplesFromTheTimeStep) {
  const LogFormat f = GetParam();
  const fs::path dir = out_dir(std::string("count_") + std::string(tools::log_format_name(f)));
  const fs::path p = write_log(dir, f, times());
  const auto [gaps, error] = read(p, spec_of(f), options(GapPolicy::Bridge));
  EXPECT_EQ(error, "");
  // 0.06 − 0.03 = 3 nominal intervals of 0.01 s: 2 samples lost before the 5th row, none elsewhere
  EXPECT_EQ(gaps, (std::vector<std::uint32_t>{0, 0, 0, 0, 2, 0}));
}

TEST_P(GapReaders, RejectRefusesTheFirstGapWithFileAndLine) {
  const LogFormat f = GetParam();
  const fs::path dir = out_dir(std::string("reject_") + std::string(tools::log_format_name(f)));
  const fs::path p = write_log(dir, f, times());
  const auto [gaps, error] = read(p, spec_of(f), options(GapPolicy::Reject));
  EXPECT_NE(error.find(row_after_gap(p, f)), std::string::npos) << error;
  EXPECT_NE(error.find("time jump"), std::string::npos) << error;
  EXPECT_NE(error.find("a gap of 2 missing samples"), std::string::npos) << error;
  EXPECT_EQ(gaps.size(), 4u);  // the rows before the gap were read
}

TEST_P(GapReaders, BridgeRefusesAGapLongerThanMaxGapWithFileAndLine) {
  const LogFormat f = GetParam();
  const fs::path dir = out_dir(std::string("long_") + std::string(tools::log_format_name(f)));
  const fs::path p = write_log(dir, f, times());
  const auto [gaps, error] = read(p, spec_of(f), options(GapPolicy::Bridge, 1));
  EXPECT_NE(error.find(row_after_gap(p, f)), std::string::npos) << error;
  EXPECT_NE(error.find("a gap of 2 missing samples is longer than --max-gap 1"), std::string::npos) << error;
}

TEST_P(GapReaders, BridgeRefusesAStepThatIsNotAWholeNumberOfIntervals) {
  const LogFormat f = GetParam();
  const fs::path dir = out_dir(std::string("irregular_") + std::string(tools::log_format_name(f)));
  const fs::path p = write_log(dir, f, times(0.055));  // 2.5 intervals
  const auto [gaps, error] = read(p, spec_of(f), options(GapPolicy::Bridge));
  EXPECT_NE(error.find(row_after_gap(p, f)), std::string::npos) << error;
  EXPECT_NE(error.find("not a whole number of intervals"), std::string::npos) << error;
}

INSTANTIATE_TEST_SUITE_P(EveryFormat, GapReaders,
                         ::testing::Values(LogFormat::RinsCsv, LogFormat::RinsBin, LogFormat::KfGins,
                                           LogFormat::Psins, LogFormat::CsvMap),
                         [](const auto& info) {
                           std::string n(tools::log_format_name(info.param));
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

TEST(GapReaders, RatesAfterAGapAreIncrementsOfTheRowsOwnInterval) {
  // csv-map rates: the row after the gap holds the rate over its own 0.01 s, not over the 0.03 s span
  const fs::path dir = out_dir("rates");
  const fs::path p = write_log(dir, LogFormat::CsvMap, times());
  tools::ImuLogReader r(p.string(), spec_of(LogFormat::CsvMap), options(GapPolicy::Bridge));
  models::ImuSample s;
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(r.next(s));
  ASSERT_EQ(r.gap(), 2u);
  EXPECT_NEAR(s.dvel.z(), 9.80665 * 0.01, 1e-12);  // 1 g for 0.01 s
  EXPECT_NEAR(s.dtheta.z(), 0.001 * M_PI / 180.0 * 0.01, 1e-18);
}

TEST(GapReaders, BridgeNeedsTheIntervalCheck) {
  tools::CsvReaderOptions o = options(GapPolicy::Bridge);
  o.max_interval_ratio = 0.0;
  const fs::path dir = out_dir("needs_check");
  const fs::path p = write_log(dir, LogFormat::RinsCsv, times());
  EXPECT_THROW(tools::ImuLogReader(p.string(), o), std::invalid_argument);
}

// ---- the bridge against the kinematics of a turn ---------------------------------------------

/// A z turn whose ramp (α) starts at τ: θz(t) = ½ α (t − τ)₊², the gyro's z increment over
/// (t − h, t] is θz(t) − θz(t − h) (no earth rate: the rotation of s relative to b is all).
models::ImuSample turn_sample(double t, double h, double alpha, double tau) {
  const auto theta = [&](double x) { return x > tau ? 0.5 * alpha * (x - tau) * (x - tau) : 0.0; };
  models::ImuSample s;
  s.t = t;
  s.dtheta = Eigen::Vector3d(0.0, 0.0, theta(t) - theta(t - h));
  s.dvel = Eigen::Vector3d(0.0, 0.0, 9.8 * h);
  s.enc_z = theta(t);
  return s;
}

TEST(GapBridge, TheGyroIncrementsAddUpToTheEncoderRotationWhereverARampStarts) {
  const double h = 0.05, alpha = 30.0 * M_PI / 180.0;
  for (const std::uint32_t k : {1u, 4u, 10u}) {
    const double ta = 10.0, tb = ta + (k + 1) * h;
    for (const double tau : {ta - 1.0, ta + 0.3 * h, ta + 0.5 * (tb - ta), tb - 0.2 * h}) {
      const models::ImuSample prev = turn_sample(ta - h, h, alpha, tau), a = turn_sample(ta, h, alpha, tau),
                              b = turn_sample(tb, h, alpha, tau);
      const std::vector<models::ImuSample> bridged = nav::bridge_gap(&prev, a, b, k);
      ASSERT_EQ(bridged.size(), k);
      double sum = b.dtheta.z(), linear = b.dtheta.z();
      for (std::uint32_t i = 0; i < k; ++i) {
        EXPECT_NEAR(bridged[i].t, ta + (i + 1) * h, 1e-12);
        sum += bridged[i].dtheta.z();
        linear += h * (a.dtheta.z() / h + (b.dtheta.z() - a.dtheta.z()) / h * (i + 1.0) / (k + 1.0));
      }
      // the rotation over [t_a, t_b] is the encoders' (exact), the plain interpolation misses it
      const double truth = b.enc_z - a.enc_z;
      EXPECT_NEAR(sum, truth, 1e-12) << "k " << k << " tau " << tau;
      if (tau > ta) {
        EXPECT_GT(std::abs(linear - truth), 1e-5) << "k " << k << " tau " << tau;
      }
    }
  }
}

TEST(GapBridge, ConstantRatesAndALinearTurnAreReproducedExactly) {
  // a steady 6°/s turn about z with a constant specific force: every lost sample is recovered
  const double h = 0.05, w = 6.0 * M_PI / 180.0;
  const auto sample = [&](double t) {
    models::ImuSample s;
    s.t = t;
    s.dtheta = Eigen::Vector3d(0.0, 0.0, w * h);
    s.dvel = Eigen::Vector3d(0.01, -0.02, 9.8) * h;
    s.enc_z = w * t;
    return s;
  };
  const std::uint32_t k = 3;
  const std::vector<models::ImuSample> bridged = nav::bridge_gap(nullptr, sample(1.0), sample(1.0 + (k + 1) * h), k);
  for (std::uint32_t i = 0; i < k; ++i) {
    const models::ImuSample truth = sample(1.0 + (i + 1) * h);
    EXPECT_NEAR((bridged[i].dtheta - truth.dtheta).norm(), 0.0, 1e-15);
    EXPECT_NEAR((bridged[i].dvel - truth.dvel).norm(), 0.0, 1e-15);
    EXPECT_NEAR(bridged[i].enc_z, truth.enc_z, 1e-14);
  }
}

// ---- the inflation against a Monte Carlo of the interpolation it models ----------------------

TEST(GapVariance, VelocityNoiseTermMatchesAMonteCarloOfTheInterpolatedNoise) {
  // at rest, no motion: the lost velocity increments are estimated from the two neighbours' noisy
  // specific forces; their summed error has variance k² N² h / 2 (filter/gap_noise.hpp)
  const double h = 0.05, N = 7.85e-5;  // 8 µg/√Hz
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, N / std::sqrt(h));  // rate noise of one sample
  for (const std::uint32_t k : {1u, 4u, 10u}) {
    double sum2 = 0.0;
    const int runs = 40000;
    for (int r = 0; r < runs; ++r) {
      models::ImuSample prev, a, b;
      prev.t = 0.0, a.t = h, b.t = h + (k + 1) * h;
      a.dvel = Eigen::Vector3d(n(rng), 0.0, 0.0) * h;
      b.dvel = Eigen::Vector3d(n(rng), 0.0, 0.0) * h;
      const auto bridged = nav::bridge_gap(&prev, a, b, k);
      double e = 0.0;  // true lost increments are 0 (no motion, noise is the sensor's error)
      for (const auto& s : bridged) e += s.dvel.x();
      sum2 += e * e;
    }
    const filter::GapVariance v = filter::gap_variance(k, h, 0.0, 0.0, 0.0, N, filter::GapBounds{});
    const double mc = sum2 / runs;
    // the Monte Carlo variance has a relative σ of √(2/runs) = 0.7 %
    EXPECT_NEAR(mc / v.velocity_m2_s2, 1.0, 4.0 * std::sqrt(2.0 / runs)) << "k " << k;
  }
}

TEST(GapVariance, TheRampTermBoundsTheMissedLeverArmForce) {
  // a ramp α starting at τ uniform in the span steps the tangential force α r: the missed integral
  // of the straight line has mean square (α r)² L² / 12; check by quadrature over τ
  const double h = 0.05, alpha = 0.5, r = 0.03;
  const std::uint32_t k = 2;
  const double L = (k + 1) * h;
  double sum2 = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double tau = (i + 0.5) / n * L;
    const double missed = alpha * r * (L - tau) - 0.5 * L * alpha * r;  // ∫ step − ∫ chord over [0, L]
    sum2 += missed * missed;
  }
  filter::GapBounds b;
  b.max_gimbal_accel_rad_s2 = alpha;
  b.max_lever_arm_m = r;
  const filter::GapVariance v = filter::gap_variance(k, h, 0.0, 0.0, 0.0, 0.0, b);
  EXPECT_NEAR(sum2 / n, v.velocity_m2_s2, 1e-6 * v.velocity_m2_s2);
}

// ---- a 1 h log with 1 % of its rows deleted --------------------------------------------------

struct Result {
  std::vector<filter::CalibrationRow> table;
  tools::GapReport gaps;
};

Result calibrate(const config::Scenario& s, const fs::path& dir, GapPolicy policy, const fs::path& out) {
  tools::CalibrateInputs in;
  in.source.log_path = (dir / "imu.csv").string();
  in.source.truth_path = (dir / "truth.csv").string();
  in.source.reader.gaps = policy;
  in.out_dir = out;
  in.smooth = false;
  in.fit = false;
  const tools::CalibrateSummary sum = tools::calibrate(s, in);
  return {sum.table, sum.gaps};
}

TEST(GapLongRun, OnePercentOfRowsDeletedBridgesWithinTheNoGapErrors) {
  const config::Scenario s = config::load_scenario(std::string(RINS_SOURCE_DIR) + "/config/zhang2015.yaml");
  const fs::path dir = out_dir("long_run");
  tools::simulate_to_files(s, dir / "sim");
  // delete 1 % of the data rows at random (not t0 and the first interval, which set the nominal step)
  fs::create_directories(dir / "gap");
  std::vector<std::string> imu, truth;
  for (auto [name, lines] : {std::pair{"imu.csv", &imu}, std::pair{"truth.csv", &truth}}) {
    std::ifstream in(dir / "sim" / name);
    for (std::string l; std::getline(in, l);) lines->push_back(l);
  }
  ASSERT_EQ(imu.size(), truth.size());
  const std::size_t rows = imu.size() - 1;
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<std::size_t> pick(4, imu.size() - 2);
  std::set<std::size_t> drop;
  while (drop.size() < rows / 100) drop.insert(pick(rng));
  for (auto [name, lines] : {std::pair{"imu.csv", &imu}, std::pair{"truth.csv", &truth}}) {
    std::ofstream out(dir / "gap" / name);
    for (std::size_t i = 0; i < lines->size(); ++i)
      if (!drop.count(i)) out << (*lines)[i] << '\n';
  }
  const Result ref = calibrate(s, dir / "sim", GapPolicy::Reject, dir / "cal_nogap");
  const Result bridged = calibrate(s, dir / "gap", GapPolicy::Bridge, dir / "cal_bridge");
  EXPECT_EQ(bridged.gaps.missing(), drop.size());
  std::size_t runs = 0;  // gaps: runs of consecutive deleted lines
  for (const std::size_t i : drop)
    if (!drop.count(i - 1)) ++runs;
  EXPECT_EQ(bridged.gaps.gaps.size(), runs);
  ASSERT_EQ(ref.table.size(), bridged.table.size());
  for (std::size_t i = 0; i < ref.table.size(); ++i) {
    const filter::CalibrationRow& a = ref.table[i];
    const filter::CalibrationRow& b = bridged.table[i];
    if (a.name.rfind("dbeta", 0) != 0 && a.name.rfind("lever", 0) != 0) continue;
    const double e_ref = std::abs(*a.error()), e = std::abs(*b.error());
    std::printf("%-10s no gap %8.4f (sigma %.4f)  bridged %8.4f (sigma %.4f)  %s\n", a.name.c_str(), e_ref, a.sigma,
                e, b.sigma, a.unit.c_str());
    EXPECT_LT(e, 3.0 * b.sigma) << a.name;
    // 1.5 x the no-gap error, where that error is resolved: one realization's error below its σ
    // is noise, and the deleted rows change which noise the filter sees
    EXPECT_LT(e, 1.5 * std::max(e_ref, a.sigma)) << a.name;
  }
  // reject: refused at the first gap's line
  try {
    calibrate(s, dir / "gap", GapPolicy::Reject, dir / "cal_reject");
    ADD_FAILURE() << "a log with gaps was accepted under --gaps reject";
  } catch (const tools::LogError& e) {
    // the first row after the first gap takes the place of the first deleted one (0-based index d0
    // of the original lines, header = 0): line d0 + 1 of the gap log
    const std::size_t line = *drop.begin() + 1;
    EXPECT_NE(std::string(e.what()).find("imu.csv:" + std::to_string(line) + ": time jump"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace rins::test
