// filter/analysis/allan: the Allan deviation against the NIST/Stable32 reference values, the closed-form
// noise terms, and the noise read off simulated static data (models::Simulator, no rotation).

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "filter/analysis/allan.hpp"
#include "models/earth.hpp"
#include "models/simulator.hpp"
#include "models/units.hpp"

namespace rins::test {
namespace {

using filter::AllanCurve;
using filter::NoiseModel;

constexpr std::array<const char*, 6> kSensors = {"gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z"};

// NIST SP 1065 §12.3 / Stable32 test data, fractional frequency at τ0 = 1.
const std::vector<double> kNist = {892, 809, 823, 798, 671, 644, 883, 903, 677};

TEST(Allan, ReproducesTheNistReferenceValues) {
  const AllanCurve adev = filter::allan_deviation(kNist, 1.0, {filter::AllanKind::NonOverlapping});
  const AllanCurve oadev = filter::allan_deviation(kNist, 1.0);
  ASSERT_EQ(adev.size(), 3u);  // m = 1, 2, 4
  EXPECT_NEAR(adev[0].adev, 91.22945, 5e-6);
  EXPECT_NEAR(adev[1].adev, 115.8082, 5e-5);
  EXPECT_NEAR(oadev[1].adev, 85.95287, 5e-6);
  EXPECT_EQ(adev[0].terms, 8u);
  EXPECT_EQ(adev[1].terms, 3u);
  EXPECT_EQ(oadev[1].terms, 6u);
  EXPECT_DOUBLE_EQ(oadev[0].adev, adev[0].adev);  // m = 1: both estimators are the same sum
  std::printf("[measured] NIST data: ADEV(1) = %.7g, ADEV(2) = %.7g, OADEV(2) = %.7g\n", adev[0].adev, adev[1].adev,
              oadev[1].adev);
  // the increment and phase forms are the same computation
  std::vector<double> phase{0.0};
  for (const double y : kNist) phase.push_back(phase.back() + 2.0 * y);
  const AllanCurve from_phase = filter::allan_deviation_phase(phase, 2.0);
  for (std::size_t j = 0; j < oadev.size(); ++j) EXPECT_NEAR(from_phase[j].adev, oadev[j].adev, 1e-9 * oadev[j].adev);
  EXPECT_THROW(filter::allan_deviation(std::vector<double>{1.0}, 1.0), std::invalid_argument);
  EXPECT_THROW(filter::allan_deviation(kNist, 0.0), std::invalid_argument);
}

TEST(Allan, ClusterSizes) {
  EXPECT_EQ(filter::cluster_sizes(9), (std::vector<std::size_t>{1, 2, 4}));
  EXPECT_EQ(filter::cluster_sizes(250, 4), (std::vector<std::size_t>{1, 2, 3, 6, 10, 18, 32, 56, 100}));
}

TEST(Allan, GaussMarkovClosedForm) {
  const double sigma = 2.0, T = 50.0;
  // small τ: a rate random walk of K² = 2σ²/T; large τ: white noise of N² = 2σ²T
  const double x = 1e-3;  // with the next term of the series, 2σ²(x/3 − x²/4)
  EXPECT_NEAR(filter::gauss_markov_avar(sigma, T, x * T) / (2.0 * sigma * sigma * (x / 3.0 - x * x / 4.0)), 1.0, 1e-6);
  EXPECT_NEAR(filter::gauss_markov_avar(sigma, T, 1e4 * T), 2.0 * sigma * sigma * 1e-4, 1e-3 * 8e-4);
  // the series and the direct form meet at τ/T = 0.5
  EXPECT_NEAR(filter::gauss_markov_avar(sigma, T, 0.5 * T * (1 - 1e-12)), filter::gauss_markov_avar(sigma, T, 0.5 * T),
              1e-12);
  // the peak of the deviation: 0.6174 σ at τ ≈ 1.893 T
  double peak = 0.0, tau_peak = 0.0;
  for (double tau = 0.5 * T; tau < 5.0 * T; tau *= 1.001)
    if (const double a = std::sqrt(filter::gauss_markov_avar(sigma, T, tau)); a > peak) peak = a, tau_peak = tau;
  EXPECT_NEAR(peak / sigma, 0.6174, 1e-4);
  EXPECT_NEAR(tau_peak / T, 1.893, 0.005);
}

/// Curves (deg/h, µg) of the six sensors of a static simulated IMU.
std::array<AllanCurve, 6> simulate_curves(const models::ImuNoise& noise, double duration_s, double rate_hz,
                                          std::uint64_t seed) {
  models::SimulatorConfig cfg;
  cfg.site.position.lat_rad = 40.0 * std::numbers::pi / 180.0;
  cfg.rate_hz = rate_hz;
  cfg.duration_s = duration_s;
  cfg.seed = seed;
  cfg.noise = noise;
  models::Simulator sim(cfg);
  std::array<std::vector<double>, 6> inc;
  models::ImuSample s;
  models::TruthState truth;
  while (sim.next(s, truth))
    for (int i = 0; i < 3; ++i) {
      inc[i].push_back(s.dtheta[i] / units::kDegPerHourToRadPerS);
      inc[i + 3].push_back(s.dvel[i] / units::kMicroGToMPerS2);
    }
  std::array<AllanCurve, 6> curves;
  for (int i = 0; i < 6; ++i)
    curves[i] = filter::allan_deviation_increments(inc[i], sim.dt(), {filter::AllanKind::Overlapping, 5});
  return curves;
}

/// The configured noise of sensor i in deg/h and µg.
NoiseModel configured(const models::ImuNoise& n, int i) {
  const double s = i < 3 ? units::kDegPerHourToRadPerS : units::kMicroGToMPerS2;
  return i < 3 ? NoiseModel{n.gyro_arw / s, 0.0, n.gyro_rate_random_walk / s, n.gyro_bias_instability / s,
                            n.gyro_bias_corr_time_s}
               : NoiseModel{n.accel_vrw / s, 0.0, n.accel_random_walk / s, n.accel_bias_instability / s,
                            n.accel_bias_corr_time_s};
}

TEST(Allan, RecoversWhiteNoiseFromSimulatedStaticData) {
  models::ImuNoise noise;
  noise.gyro_arw = 0.002 * units::kDegPerHourToRadPerS * 60.0;  // 0.002 deg/√h
  noise.accel_vrw = 8.0 * units::kMicroGToMPerS2;              // 8 µg/√Hz
  const auto curves = simulate_curves(noise, 2.0 * 3600.0, 100.0, 11);
  for (int i = 0; i < 6; ++i) {
    const NoiseModel truth = configured(noise, i), fit = filter::fit_ieee(curves[i]);
    const double at_1s = [&] {  // the classic reading: σ(τ = 1 s)·√1 s
      for (const auto& p : curves[i])
        if (std::abs(p.tau_s - 1.0) < 1e-9) return p.adev;
      return std::nan("");
    }();
    std::printf("[measured] %s white only: N fit / truth = %.4f, σ(1 s) / N = %.4f; B = %.3g, K = %.3g (truth 0)\n",
                kSensors[i], fit.white / truth.white, at_1s / truth.white, fit.flicker, fit.rrw);
    EXPECT_NEAR(fit.white / truth.white, 1.0, 0.10) << kSensors[i];
    EXPECT_NEAR(at_1s / truth.white, 1.0, 0.10) << kSensors[i];
    // B and K stay small: the fitted curve is the white one wherever it is well measured
    for (const auto& p : curves[i]) {
      if (p.tau_s > 0.1 * curves[i].back().tau_s) break;
      EXPECT_NEAR(std::sqrt(fit.avar(p.tau_s) * p.tau_s) / truth.white, 1.0, 0.10) << kSensors[i] << " τ " << p.tau_s;
    }
  }
}

TEST(Allan, RecoversGaussMarkovBiasInstability) {
  // well posed: the Gauss–Markov hump (τ ≈ 1.9 T) stands well out of the white noise, and the
  // run lasts ~1000 T
  models::ImuNoise noise;
  noise.gyro_arw = 0.002 * units::kDegPerHourToRadPerS * 60.0;
  noise.gyro_bias_instability = 0.3 * units::kDegPerHourToRadPerS;
  noise.gyro_bias_corr_time_s = 30.0;
  noise.accel_vrw = 8.0 * units::kMicroGToMPerS2;
  noise.accel_bias_instability = 40.0 * units::kMicroGToMPerS2;
  noise.accel_bias_corr_time_s = 20.0;
  const auto curves = simulate_curves(noise, 8.0 * 3600.0, 20.0, 5);
  for (int i = 0; i < 6; ++i) {
    const NoiseModel truth = configured(noise, i);
    const NoiseModel gm = filter::fit_gauss_markov(curves[i]);
    // the IEEE readings against the same readings of the exact curve of the simulated process
    const AllanCurve exact = filter::model_curve(truth, curves[i]);
    const filter::FloorReading floor = filter::read_floor(curves[i]), floor_exact = filter::read_floor(exact);
    const double b_fit = filter::fit_ieee(curves[i]).flicker, b_fit_exact = filter::fit_ieee(exact).flicker;
    std::printf(
        "[measured] %s Gauss–Markov fit: σ / truth = %.4f, T / truth = %.4f, N / truth = %.4f\n"
        "[measured] %s   σ_min/0.664 = %.4g at τ = %.3g s, / exact-curve reading = %.4f, / σ = %.3f; "
        "B of the IEEE fit / exact-curve fit = %.3f, / σ = %.3f\n",
        kSensors[i], gm.gm_sigma / truth.gm_sigma, gm.gm_time_s / truth.gm_time_s, gm.white / truth.white, kSensors[i],
        floor.B, floor.tau_s, floor.B / floor_exact.B, floor.B / truth.gm_sigma, b_fit / b_fit_exact,
        b_fit / truth.gm_sigma);
    EXPECT_NEAR(gm.gm_sigma / truth.gm_sigma, 1.0, 0.10) << kSensors[i];
    EXPECT_NEAR(gm.gm_time_s / truth.gm_time_s, 1.0, 0.25) << kSensors[i];
    EXPECT_NEAR(gm.white / truth.white, 1.0, 0.10) << kSensors[i];
    EXPECT_NEAR(floor.B / floor_exact.B, 1.0, 0.10) << kSensors[i];
    EXPECT_EQ(floor.tau_s, floor_exact.tau_s) << kSensors[i];
    // the documented bias: the floor reading is not the Gauss–Markov σ (here 0.4–0.5 σ)
    EXPECT_LT(floor.B, 0.6 * truth.gm_sigma) << kSensors[i];
  }
}

}  // namespace
}  // namespace rins::test
