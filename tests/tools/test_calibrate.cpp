// tools/calibrate: the work behind `rins calibrate` on short runs — the same data simulated on
// the fly and read from a log give the same filter, states.csv is decimated as asked, and
// calibration.yaml pastes back into a scenario.

#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "config/scenario.hpp"
#include "support/nav_summary_support.hpp"
#include "tools/calibrate.hpp"
#include "tools/csv.hpp"

namespace rins::test {
namespace {

namespace fs = std::filesystem;

const std::string kScenarioPath = std::string(RINS_SOURCE_DIR) + "/config/zhang2015.yaml";

fs::path out_dir(const std::string& name) {
  const fs::path dir = fs::path(RINS_BINARY_DIR) / "test_calibrate_out" / name;
  fs::remove_all(dir);
  return dir;
}

config::Scenario short_scenario(double duration_s) {
  config::Scenario s = config::load_scenario(kScenarioPath);
  s.sim.duration_s = duration_s;
  return s;
}

tools::CalibrateSummary run_simulated(const config::Scenario& s, const fs::path& dir, double states_rate_hz = 10.0,
                                      bool save_log = false) {
  tools::CalibrateInputs in;
  in.source.simulation = s.sim;
  in.out_dir = dir;
  in.states_rate_hz = states_rate_hz;
  in.save_log = save_log;
  return tools::calibrate(s, in);
}

/// Times and the header of states.csv.
std::vector<double> read_states_times(const fs::path& path, std::vector<std::string>* header = nullptr) {
  static constexpr std::string_view kT[] = {"t"};
  tools::CsvReader csv(path.string(), kT, true, tools::CsvReaderOptions{0.0});
  if (header != nullptr) *header = csv.columns();
  std::vector<double> row, t;
  while (csv.next(row)) t.push_back(row[0]);
  return t;
}

TEST(Calibrate, LogAndOnTheFlySimulationGiveTheSameFilter) {
  const config::Scenario s = short_scenario(60.0);
  const tools::CalibrateSummary sim = run_simulated(s, out_dir("on_the_fly"), 10.0, /*save_log=*/true);
  ASSERT_TRUE(fs::exists(sim.imu_path));
  tools::CalibrateInputs in;
  in.source.log_path = sim.imu_path.string();
  in.source.truth_path = sim.truth_path.string();
  in.out_dir = out_dir("from_log");
  const tools::CalibrateSummary log = tools::calibrate(s, in);

  EXPECT_TRUE(sim.have_truth && !sim.truth_from_scenario);
  EXPECT_TRUE(log.have_truth && log.truth_from_scenario);
  EXPECT_EQ(log.samples, 1200u);
  EXPECT_EQ(log.samples, sim.samples);
  EXPECT_EQ(log.stats.zupt_accepted, sim.stats.zupt_accepted);
  // the log holds the simulator's numbers exactly: the filter runs bit for bit the same
  EXPECT_EQ(log.estimate.sigma, sim.estimate.sigma);
  EXPECT_EQ(log.estimate.calibration.install.beta_ax, sim.estimate.calibration.install.beta_ax);
  EXPECT_EQ(log.estimate.calibration.lever_arm[2], sim.estimate.calibration.lever_arm[2]);
  ASSERT_EQ(log.table.size(), sim.table.size());
  for (std::size_t i = 0; i < log.table.size(); ++i) {
    EXPECT_EQ(log.table[i].estimate, sim.table[i].estimate) << log.table[i].name;
    EXPECT_NEAR(*log.table[i].truth, *sim.table[i].truth, 1e-9) << log.table[i].name;
  }
  // the navigation re-runs too (their errors against a truth read back from degrees agree to round-off)
  EXPECT_EQ(log.nav_final.final_state.v_n, sim.nav_final.final_state.v_n);
  EXPECT_EQ(log.nav_prior.final_state.v_n, sim.nav_prior.final_state.v_n);
  EXPECT_EQ(log.nav_final.rows, 1201u);
  EXPECT_NEAR(log.nav_prior.max_horizontal_velocity_error_m_s, sim.nav_prior.max_horizontal_velocity_error_m_s, 1e-9);
  EXPECT_LT(sim.nav_final.max_horizontal_speed_m_s, 1.0);
}

TEST(Calibrate, StatesCsvHasEveryStateAtTheAskedRate) {
  const config::Scenario s = short_scenario(30.0);
  const tools::CalibrateSummary r = run_simulated(s, out_dir("states"), 10.0);
  std::vector<std::string> header;
  const std::vector<double> t = read_states_times(r.states_path, &header);
  EXPECT_EQ(header, tools::states_columns(true));
  EXPECT_EQ(header.size(), 1u + 9 * 2 + 12 * 3);
  EXPECT_EQ(header[1], "phi_e");
  EXPECT_EQ(header.back(), "lever_z_z_true");
  ASSERT_EQ(t.size(), 301u);
  for (std::size_t i = 1; i < t.size(); ++i) EXPECT_NEAR(t[i] - t[i - 1], 0.1, 1e-9);
  EXPECT_EQ(t.back(), 30.0);

  // every sample; and a rate that does not divide the sampling rate, with the last sample kept
  EXPECT_EQ(read_states_times(run_simulated(s, out_dir("states_all"), 0.0).states_path).size(), 601u);
  const std::vector<double> t3 = read_states_times(run_simulated(s, out_dir("states_3hz"), 3.0).states_path);
  EXPECT_EQ(t3.size(), 91u);  // 0, 1/3 → 0.35, ..., 29.7, and the last sample 30
  EXPECT_EQ(t3.back(), 30.0);
  const std::vector<double> t7 = read_states_times(run_simulated(s, out_dir("states_7hz"), 7.0).states_path);
  EXPECT_EQ(t7.size(), 211u);  // a grid of 7 Hz on 20 Hz samples keeps the mean rate
  EXPECT_EQ(t7.back(), 30.0);

  // without a truth: no true errors, no _true columns
  EXPECT_EQ(tools::states_columns(false).size(), 1u + 9 + 12 * 2);
  EXPECT_EQ(tools::states_columns(false)[1], "phi_e_sigma");
}

/// The lines of a text file.
std::vector<std::string> read_lines(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(Calibrate, NavigationFilesAtAnAskedRateKeepTheirRowsOfTheGridAndTheFiguresOfEverySample) {
  const config::Scenario s = short_scenario(30.0);
  const tools::CalibrateSummary all = run_simulated(s, out_dir("nav_all"));
  tools::CalibrateInputs in;
  in.source.simulation = s.sim;
  in.out_dir = out_dir("nav_3hz");
  in.nav_rate_hz = 3.0;  // a grid that does not divide the 20 Hz samples: the last sample is kept on top
  const tools::CalibrateSummary some = tools::calibrate(s, in);
  for (const auto& [a, b] : {std::pair{&all.nav_prior, &some.nav_prior}, std::pair{&all.nav_final, &some.nav_final}}) {
    const std::vector<std::string> full = read_lines(a->nav_path), kept = read_lines(b->nav_path);
    EXPECT_EQ(a->rows, 601u);
    EXPECT_EQ(a->rows_written, 601u);
    EXPECT_EQ(b->rows, 601u);
    EXPECT_EQ(b->rows_written, 91u);  // as states.csv at 3 Hz: 0, then the first sample at or after k/3 s, then 30 s
    ASSERT_EQ(full.size(), 602u);
    ASSERT_EQ(kept.size(), 92u);
    EXPECT_EQ(kept[0], full[0]);  // the header
    // each kept row is the full file's row of its time, byte for byte, in order, ending with the last sample
    std::size_t j = 1;
    for (std::size_t i = 1; i < kept.size(); ++i) {
      while (j < full.size() && full[j] != kept[i]) ++j;
      EXPECT_LT(j, full.size()) << "row " << i << " of " << b->nav_path << " is not a row of " << a->nav_path;
    }
    EXPECT_EQ(kept[1], full[1]);
    EXPECT_EQ(kept.back(), full.back());
    const std::vector<double> t = read_states_times(b->nav_path);
    for (std::size_t i = 1; i + 1 < t.size(); ++i) {
      EXPECT_GE(t[i], static_cast<double>(i) / 3.0 - 1e-9);  // on the grid: the first sample at or after k/3 s
      EXPECT_LT(t[i], static_cast<double>(i) / 3.0 + 0.05);
    }
    // the summary's figures are over every sample, whatever the rows written
    expect_same_figures(*a, *b);
    EXPECT_GT(a->max_horizontal_velocity_error_m_s, 0.0);
  }
  in.nav_rate_hz = -1.0;
  in.out_dir = out_dir("nav_negative");
  EXPECT_THROW(tools::calibrate(s, in), tools::InputError);
}

TEST(Calibrate, CalibrationYamlPastesBackIntoAScenario) {
  const config::Scenario s = short_scenario(120.0);
  const tools::CalibrateSummary r = run_simulated(s, out_dir("yaml"));
  const YAML::Node calibration = YAML::LoadFile(r.calibration_path.string());
  ASSERT_TRUE(calibration["prior"]["accel"]["lever_arm_mm"]["y"]);
  ASSERT_TRUE(calibration["prior"]["accel"]["installation_arcsec"]["beta_ax"]);
  ASSERT_TRUE(calibration["prior"]["gyro"]["bias_deg_per_h"]);
  ASSERT_TRUE(calibration["prior"]["accel"]["bias_ug"]);

  YAML::Node scenario = YAML::LoadFile(kScenarioPath);
  scenario["prior"] = calibration["prior"];
  YAML::Emitter e;
  e << scenario;
  const config::Scenario back = config::parse_scenario(e.c_str(), "pasted");
  const models::ImuParameters& want = r.estimate.calibration;
  const models::ImuParameters& got = back.prior;
  EXPECT_NEAR(got.install.beta_ax, want.install.beta_ax, 1e-18);
  EXPECT_NEAR(got.install.beta_ay, want.install.beta_ay, 1e-18);
  EXPECT_NEAR(got.install.alpha_ax, want.install.alpha_ax, 1e-18);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR((got.lever_arm[i] - want.lever_arm[i]).norm(), 0.0, 1e-18);
  EXPECT_NEAR((got.gyro_bias - want.gyro_bias).norm(), 0.0, 1e-22);
  EXPECT_NEAR((got.accel_bias - want.accel_bias).norm(), 0.0, 1e-18);
  EXPECT_NE(want.install.beta_ax, s.prior.install.beta_ax);  // it did estimate something
}

TEST(Calibrate, BadRowInALogIsReportedWithFileAndLine) {
  const config::Scenario s = short_scenario(10.0);
  tools::CalibrateInputs in;
  in.source.log_path = std::string(RINS_SOURCE_DIR) + "/tests/tools/data/bad_nan.csv";
  in.out_dir = out_dir("bad_nan");
  try {
    tools::calibrate(s, in);
    FAIL() << "no error";
  } catch (const tools::LogError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_nan.csv:4: column 'dtheta_y': NaN"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rins::test
