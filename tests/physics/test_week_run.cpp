// The 7-day run of issue 13: 7 days at 20 Hz (12.1 M samples) of the paper's scenario streamed
// from the simulator (no sample is stored) through rins::filter::Engine, with continuous
// self-calibration: the true Δβ and lever arms drift as random walks and the filter models its
// calibration states as random walks of the same densities (tests/support/week_run.hpp).
// Checked: P symmetric positive definite at every check (a Cholesky every simulated 10 min) and
// the filter's health counters zero; the drifting truth of Δβ_ax, Δβ_ay and the four lever-arm
// components inside 2σ at the end and at (nearly) every hourly check; the peak RSS after day 7
// within 10 % of that after hour 1. The time per sample is measured by BM_SevenDays
// (tests/bench/bench_week.cpp), not here.

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "support/week_run.hpp"

namespace rins::test {
namespace {

using L = filter::DefaultLayout;
constexpr int kTracked = 6;                  // Δβ_ax, Δβ_ay, lever_y (y, z), lever_z (y, z)
constexpr int kFirst = L::dbeta.idx;         // their first index in the state
constexpr std::array<const char*, kTracked> kNames{"dbeta_ax", "dbeta_ay", "lever_y_y", "lever_y_z", "lever_z_y",
                                                   "lever_z_z"};
static_assert(L::lever_y.idx == kFirst + 2 && L::lever_z.idx == kFirst + 4, "Δβ and the lever arms are contiguous");

// The fraction of hourly checks inside 2σ. For a consistent filter each check is inside with
// p = 0.9545. Over 168 hours the binomial standard error of a state's fraction is
// √(p(1−p)/168) = 0.016 and of the six states pooled (1008 checks) 0.0066, taking the hours as
// independent (the error of a random-walk state forgets in about σ²/q², minutes here, far less
// than an hour; the six states are correlated with each other, which makes the pooled bound the
// stricter one). The bounds are p − 3 standard errors: 0.906 per state, 0.934 pooled (99.9 %
// one-sided each).
constexpr double kInsideP = 0.9545;
constexpr double kMinInsidePerState = 0.906;
constexpr double kMinInsidePooled = 0.934;

TEST(SevenDays, ContinuousSelfCalibrationTracksADriftingTruth) {
  const config::Scenario s = week_scenario();
  const auto wall0 = std::chrono::steady_clock::now();
  models::Simulator sim(s.sim);
  filter::Engine engine(week_engine_config(s), sim.initial_sample());
  const auto per_check = static_cast<std::size_t>(std::lround(600.0 * s.sim.rate_hz));  // 10 min
  const auto per_hour = static_cast<std::size_t>(std::lround(kHourS * s.sim.rate_hz));
  ASSERT_EQ(sim.num_samples(), 168 * per_hour);  // 12 096 000

  const filter::CalibrationVector truth0 = true_residual(s, sim.initial_truth());
  std::size_t not_ok = 0, spd_checks = 0, spd_failures = 0, hours = 0;
  double max_asym = 0.0, min_corr_eig = 1e300, max_corr_cond = 0.0;
  std::array<std::size_t, kTracked> inside{};
  std::array<double, kTracked> max_ratio{}, max_excursion{}, end_ratio{}, end_sigma{};
  std::size_t bias_checks = 0, bias_inside = 0;  // the drift and bias states, for information
  long rss_1h_kb = 0;
  models::ImuSample x;
  models::TruthState truth;
  for (std::size_t k = 1; sim.next(x, truth); ++k) {
    if (engine.push(x) != filter::PushStatus::Ok) ++not_ok;
    if (k % per_check == 0) {
      const filter::Matrix& P = engine.covariance();
      const filter::Vector d = P.diagonal().cwiseSqrt();
      const filter::Matrix corr = d.cwiseInverse().asDiagonal() * P * d.cwiseInverse().asDiagonal();
      max_asym = std::max(max_asym, (corr - corr.transpose()).cwiseAbs().maxCoeff());
      const Eigen::LLT<filter::Matrix> llt(P);
      ++spd_checks;
      if (llt.info() != Eigen::Success) ++spd_failures;
      const Eigen::SelfAdjointEigenSolver<filter::Matrix> eig(corr, Eigen::EigenvaluesOnly);
      min_corr_eig = std::min(min_corr_eig, eig.eigenvalues().minCoeff());
      max_corr_cond = std::max(max_corr_cond, eig.eigenvalues().maxCoeff() / eig.eigenvalues().minCoeff());
    }
    if (k % per_hour == 0) {
      ++hours;
      const filter::CalibrationVector est = engine.calibration_residual();
      const filter::CalibrationVector tru = true_residual(s, truth);
      const filter::Matrix& P = engine.covariance();
      for (int i = 0; i < kTracked; ++i) {
        const int c = kFirst - L::kNav + i;
        const double sigma = std::sqrt(P(kFirst + i, kFirst + i));
        const double ratio = std::abs(est[c] - tru[c]) / sigma;
        inside[i] += ratio <= 2.0;
        max_ratio[i] = std::max(max_ratio[i], ratio);
        max_excursion[i] = std::max(max_excursion[i], std::abs(tru[c] - truth0[c]));
        end_ratio[i] = ratio;
        end_sigma[i] = sigma;
      }
      for (int c = 0; c < L::dbeta.idx - L::kNav; ++c) {
        ++bias_checks;
        bias_inside += std::abs(est[c] - tru[c]) <= 2.0 * std::sqrt(P(L::kNav + c, L::kNav + c));
      }
      if (k == per_hour) rss_1h_kb = peak_rss_kb();
    }
  }
  const long rss_end_kb = peak_rss_kb();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const filter::FilterStats& st = engine.stats();
  const filter::ModelVerdict verdict = engine.model();

  std::printf("[measured] 7 days at 20 Hz: %llu samples, %zu hours, wall %.1f s (%.0f samples/s, simulator + "
              "filter)\n",
              static_cast<unsigned long long>(st.samples), hours, wall_s, static_cast<double>(st.samples) / wall_s);
  std::printf("[measured] P: %zu Cholesky checks (every 10 min), %zu failed; max |corr - corr^T| %.1e; smallest "
              "eigenvalue of the correlation matrix %.2e, largest condition number %.2e; health failures %llu; "
              "pushes not Ok %zu\n",
              spd_checks, spd_failures, max_asym, min_corr_eig, max_corr_cond,
              static_cast<unsigned long long>(st.health_failures), not_ok);
  std::size_t pooled = 0;
  for (int i = 0; i < kTracked; ++i) {
    pooled += inside[i];
    const bool angle = i < 2;
    const double unit = angle ? units::kArcsecToRad : units::kMmToM;
    std::printf("[measured] %-9s inside 2 sigma %3zu/%zu hours (%.3f), max |error|/sigma %.2f, at the end %.2f "
                "(sigma %.3f %s), truth moved up to %.2f %s\n",
                kNames[static_cast<std::size_t>(i)], inside[i], hours, static_cast<double>(inside[i]) / hours,
                max_ratio[i], end_ratio[i], end_sigma[i] / unit, angle ? "arcsec" : "mm", max_excursion[i] / unit,
                angle ? "arcsec" : "mm");
  }
  const double pooled_fraction = static_cast<double>(pooled) / static_cast<double>(kTracked * hours);
  std::printf("[measured] pooled: %.3f of %zu hourly checks inside 2 sigma (consistent filter: %.4f; bounds %.3f "
              "per state, %.3f pooled); drift and bias states %.3f of %zu\n",
              pooled_fraction, kTracked * hours, kInsideP, kMinInsidePerState, kMinInsidePooled,
              static_cast<double>(bias_inside) / bias_checks, bias_checks);
  std::printf("[measured] model verdict over the week: %s, NIS mean %.4f (band %.4f..%.4f), %.3f %% gated, "
              "%llu ZUPTs\n",
              filter::to_string(verdict.fit), verdict.nis_mean, verdict.nis_low, verdict.nis_high,
              100.0 * verdict.rejected_fraction, static_cast<unsigned long long>(verdict.zupts));
  std::printf("[measured] peak RSS after hour 1 %ld kB, after day 7 %ld kB (ratio %.4f)\n", rss_1h_kb, rss_end_kb,
              static_cast<double>(rss_end_kb) / static_cast<double>(rss_1h_kb));

  EXPECT_EQ(st.samples, sim.num_samples());
  EXPECT_EQ(hours, 168u);
  // (a) P symmetric positive definite throughout
  EXPECT_EQ(spd_checks, 1008u);
  EXPECT_EQ(spd_failures, 0u);
  EXPECT_LT(max_asym, 1e-12);
  EXPECT_GT(min_corr_eig, 0.0);
  EXPECT_EQ(st.health_failures, 0u) << engine.filter().health_message();
  EXPECT_EQ(not_ok, 0u);
  // (b) memory flat
  ASSERT_GT(rss_1h_kb, 0);
  EXPECT_LE(static_cast<double>(rss_end_kb), 1.10 * static_cast<double>(rss_1h_kb));
  // (d) the drifting truth tracked within 2σ
  for (int i = 0; i < kTracked; ++i) {
    const auto name = kNames[static_cast<std::size_t>(i)];
    EXPECT_LE(end_ratio[i], 2.0) << name << " at the end";
    EXPECT_GE(static_cast<double>(inside[i]) / hours, kMinInsidePerState) << name;
    // not a vacuous test: the truth wandered far outside the band of a constant estimate
    EXPECT_GT(max_excursion[i], 5.0 * end_sigma[i]) << name;
  }
  EXPECT_GE(pooled_fraction, kMinInsidePooled);
}

}  // namespace
}  // namespace rins::test
