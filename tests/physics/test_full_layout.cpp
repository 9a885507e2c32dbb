// The full error-state layout (filter.layout: full, docs/DESIGN.md §3.2) on the shipped
// full-size-effect scenario (all nine lever-arm components 5–22 mm, six installation residuals
// 2–12″, biases, navigation-grade noise): issue 9's accuracy targets, the share of ZUPTs gated,
// and the spread of the errors against the filter's σ over 20 seeds.
//
// What the paper's scheme cannot separate is measured, not assumed: a state whose σ at the end is
// more than a tenth of its prior σ (filter/analysis/observability.hpp: weak or unobservable) is
// not held to the accuracy targets, only to its σ. α_ay and δ_azY need a specific force along x
// at the y and z accelerometers, which a level base turning about X and Z never gives. Nor is a
// state whose own σ after the hour exceeds its target: no estimator reaches that target
// from these data. Under the paper's scheme these are accel_bias_x and lever_x_x: the x
// accelerometer's r_x·e_x shows only as −ω_z² r_x·e_x during the Z turns, which follow each
// other without a rest and so look like a bias of the x accelerometer; and delta_azx, which needs
// a specific force along y at the z accelerometer, i.e. gravity during the few seconds of each X
// flip. The test names them, so that any other state falling short of its target fails it.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "filter/analysis/observability.hpp"
#include "filter/calibration_filter.hpp"
#include "filter/engine.hpp"
#include "filter/layout_ops.hpp"
#include "support/run_support.hpp"

namespace rins::test {
namespace {

using L = filter::FullLayout;

config::Scenario full_size_effect() {
  config::Scenario s = load_shipped("zhang2015-full-size-effect");
  EXPECT_EQ(s.filter.layout, filter::LayoutKind::Full);
  return s;
}

TEST(FullLayout, MeetsTheTargetsOnTheFullSizeEffect) {
  const config::Scenario s = full_size_effect();
  const LayoutRun<L> r = run_layout<L>(s);
  const auto err = layout_errors(r, s.sim.truth);
  const double gated = static_cast<double>(r.stats.zupt_rejected) /
                       static_cast<double>(r.stats.zupt_rejected + r.stats.zupt_accepted);
  std::printf("[measured] full layout on the full size effect, 1 h: %.3f %% of ZUPTs gated; state, error, sigma, "
              "sigma_T/sigma_0, target\n", 100.0 * gated);
  EXPECT_LE(gated, 0.005);
  EXPECT_EQ(r.stats.health_failures, 0u);
  std::vector<std::string> unreachable;
  for (int k = 0; k < L::kCal; ++k) {
    const filter::CalState& c = L::cal_states[static_cast<std::size_t>(k)];
    const int i = L::kNav + k;
    const std::string name(L::state_names[static_cast<std::size_t>(i)]);
    const double ratio = r.final.sigma[i] / r.first.sigma[i];
    const double target = full_size_target(c);
    const bool observable = ratio < filter::kObservableRatio;
    const bool reachable = r.final.sigma[i] <= target;
    if (target > 0.0 && observable && !reachable) unreachable.push_back(name);
    std::printf("  %-14s %+10.4g %10.4g  %.3f  %s\n", name.c_str(), err[k], r.final.sigma[i], ratio,
                target == 0.0   ? "-"
                : !observable ? "not observable: within 3 sigma"
                : !reachable  ? "sigma above the target: within 3 sigma"
                              : "target");
    EXPECT_LE(std::abs(err[k]), 3.0 * r.final.sigma[i]) << name;
    if (target > 0.0 && observable && reachable) {
      EXPECT_LE(std::abs(err[k]), target) << name << " sigma " << r.final.sigma[i];
    }
  }
  const auto corr = [&](int a, int b) { return r.P(a, b) / std::sqrt(r.P(a, a) * r.P(b, b)); };
  std::printf("[measured] correlation of accel_bias_x and lever_x_x at the end: %+.3f\n",
              corr(L::accel_bias.idx, L::lever_x.idx));
  EXPECT_EQ(unreachable, (std::vector<std::string>{"accel_bias_x", "delta_azx", "lever_x_x"}));
}

TEST(FullLayout, TwentySeedsStayInsideTwoSigma) {
  config::Scenario s = full_size_effect();
  int inside = 0, total = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    s.sim.seed = seed;
    const LayoutRun<L> r = run_layout<L>(s);
    const auto err = layout_errors(r, s.sim.truth);
    for (int k = 0; k < L::kCal; ++k, ++total) inside += std::abs(err[k]) <= 2.0 * r.final.sigma[L::kNav + k];
  }
  std::printf("[measured] full layout, 20 seeds: %d of %d calibration-state errors inside 2 sigma (%.1f %%)\n", inside,
              total, 100.0 * inside / total);
  EXPECT_GE(inside, static_cast<int>(std::ceil(0.9 * total)));
}

// Issue 9, test 4: the paper-like scenario (its truth inside the 21 states) under the full
// layout: the paper's targets on Δβ and the four lever-arm components about X (seed 1, as in
// test_calibration_accuracy.cpp), every extra state within 3σ, and on each of 20 seeds the model
// verdict says the model fits (no false alarm from the seven states the data do not need) and
// ≥ 90 % of the calibration errors are inside 2σ.
TEST(FullLayout, PaperScenarioMeetsTodaysTargetsAndFitsOnEverySeed) {
  config::Scenario s = load_shipped("zhang2015");
  s.filter.layout = filter::LayoutKind::Full;
  int inside = 0, total = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    s.sim.seed = seed;
    const LayoutRun<L> r = run_layout<L>(s);
    const auto err = layout_errors(r, s.sim.truth);
    const filter::ModelVerdict v = filter::model_verdict(r.stats, s.filter.gate_chi2);
    std::printf("[measured] zhang2015 under layout full, seed %llu: model %s, NIS mean %.4f (band %.4f..%.4f), "
                "%.3f %% gated\n",
                static_cast<unsigned long long>(seed), filter::to_string(v.fit), v.nis_mean, v.nis_low, v.nis_high,
                100.0 * v.rejected_fraction);
    EXPECT_EQ(v.fit, filter::ModelVerdict::Fit::Fits) << "seed " << seed << ": " << v.reason;
    EXPECT_EQ(r.stats.health_failures, 0u) << "seed " << seed;
    for (int k = 0; k < L::kCal; ++k, ++total) inside += std::abs(err[k]) <= 2.0 * r.final.sigma[L::kNav + k];
    if (seed != 1) continue;
    for (int k = 0; k < L::kCal; ++k) {
      const filter::CalState& c = L::cal_states[static_cast<std::size_t>(k)];
      const int i = L::kNav + k;
      const std::string name(L::state_names[static_cast<std::size_t>(i)]);
      EXPECT_LE(std::abs(err[k]), 3.0 * r.final.sigma[i]) << name;
      const bool paper_dbeta = c.q == filter::Quantity::InstallAngle && c.i < 2;
      const bool paper_lever = c.q == filter::Quantity::LeverArm && c.i > 0 && c.j > 0;
      std::printf("  %-14s %+10.4g %10.4g%s\n", name.c_str(), err[k], r.final.sigma[i],
                  paper_dbeta || paper_lever ? "  (paper target)" : "");
      if (paper_dbeta) {
        EXPECT_LE(std::abs(err[k]), 0.1 * units::kArcsecToRad) << name;
        EXPECT_LE(3.0 * r.final.sigma[i], 0.3 * units::kArcsecToRad) << name;
      }
      if (paper_lever) {
        EXPECT_LE(std::abs(err[k]), 0.3 * units::kMmToM) << name;
        EXPECT_LE(3.0 * r.final.sigma[i], 1.0 * units::kMmToM) << name;
      }
    }
  }
  std::printf("[measured] zhang2015 under layout full, 20 seeds: %d of %d calibration-state errors inside 2 sigma "
              "(%.1f %%)\n", inside, total, 100.0 * inside / total);
  EXPECT_GE(inside, static_cast<int>(std::ceil(0.9 * total)));
}

}  // namespace
}  // namespace rins::test
