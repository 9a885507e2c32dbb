#pragma once
// The 7-day run of issue 13, shared by its test (tests/physics/test_week_run.cpp) and its
// benchmark (tests/bench/bench_week.cpp): the paper's scenario (config/zhang2015.yaml) streamed
// for 7 days at 20 Hz through the online filter, with continuous self-calibration: the true
// beta_ax, beta_ay and the four lever-arm components the filter estimates drift as random walks
// (SimulatorConfig::drift), and the filter's dbeta_rw / lever_arm_rw are the drift's densities.

#include <sys/resource.h>

#include <string>

#include "config/scenario.hpp"
#include "filter/engine.hpp"
#include "models/simulator.hpp"
#include "models/units.hpp"

namespace rins::test {

inline constexpr double kHourS = 3600.0;
inline constexpr double kDayS = 24.0 * kHourS;
inline constexpr double kPerSqrtHour = 1.0 / 60.0;  ///< 1/√h in 1/√s

/// Densities of the drift: over a week (√168 h ≈ 13) Δβ moves by about 13″ (1σ), the size of
/// the shipped residuals, and each lever-arm component by about 4 mm, a fifth of the arms.
inline constexpr double kDbetaDriftArcsecPerSqrtH = 1.0;
inline constexpr double kLeverArmDriftMmPerSqrtH = 0.3;
inline constexpr std::uint64_t kDriftSeed = 13;

/// config/zhang2015.yaml for `duration_s`, drift on, the filter's calibration random walks on.
inline config::Scenario week_scenario(double duration_s = 7.0 * kDayS) {
  config::Scenario s = config::load_scenario(std::string(RINS_SOURCE_DIR) + "/config/zhang2015.yaml");
  s.sim.duration_s = duration_s;
  const double dbeta_rw = kDbetaDriftArcsecPerSqrtH * units::kArcsecToRad * kPerSqrtHour;  // rad/√s
  const double lever_rw = kLeverArmDriftMmPerSqrtH * units::kMmToM * kPerSqrtHour;          // m/√s
  s.sim.drift.beta_ax_rw = dbeta_rw;
  s.sim.drift.beta_ay_rw = dbeta_rw;
  s.sim.drift.lever_y_rw.setConstant(lever_rw);
  s.sim.drift.lever_z_rw.setConstant(lever_rw);
  s.sim.drift.seed = kDriftSeed;
  s.filter.noise.dbeta_rw = dbeta_rw;
  s.filter.noise.lever_arm_rw = lever_rw;
  return s;
}

/// The engine's plain configuration of a scenario (what tests/physics/test_engine.cpp builds).
inline filter::EngineConfig week_engine_config(const config::Scenario& s) {
  filter::EngineConfig c;
  c.filter = s.filter;
  c.prior = s.prior;
  c.site = s.sim.site;
  c.initial_errors = s.nav.initial;
  return c;
}

/// The true residuals (truth − prior) of the calibration states during a sample's interval,
/// layout order from Layout::kNav: the total gyro drift and accelerometer bias, the drifting
/// installation angles and lever arms.
inline filter::CalibrationVector true_residual(const config::Scenario& s, const models::TruthState& t) {
  models::ImuParameters now = s.sim.truth;
  now.install = t.install;
  now.lever_arm = t.lever_arm;
  now.gyro_bias = t.gyro_bias_s;
  now.accel_bias = t.accel_bias_s;
  return filter::calibration_residual(now, s.prior);
}

/// Peak resident set size of the process so far (getrusage ru_maxrss), kB.
inline long peak_rss_kb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

}  // namespace rins::test
