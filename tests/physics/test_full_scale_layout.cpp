// The full_scale layout (full_gyro_scale + the accelerometer scale factors k_i, docs/DESIGN.md
// §3.2) on the shipped full-size-effect scenario with gyro scale/misalignment K_g and accelerometer
// scale factors added to its truth (issue 9): the scale factors the scheme makes observable
// within 3σ of the truth, the model verdict, the targets on every state the data still
// determine to its target, and over five seeds the errors inside 2σ at the Gaussian rate.
//
// Which k_i are observable is physics (tests/consistency/test_observability.cpp): k_z and k_y
// are (the z axis is vertical at every rest and flips; the y axis sweeps through the vertical in
// each flip about X), k_x is not (the x axis stays horizontal). Only the observable ones are held
// to an accuracy; every state is held to its 3σ.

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

using L = filter::FullScaleLayout;

/// The full size effect, plus K_g (20–80 ppm, every entry) and k = (30, −50, 80) ppm in the truth.
config::Scenario scale_scenario() {
  config::Scenario s = load_shipped("zhang2015-full-size-effect");
  s.filter.layout = filter::LayoutKind::FullScale;
  s.sim.truth.accel_scale = Eigen::Vector3d(30e-6, -50e-6, 80e-6);
  s.sim.truth.gyro_scale_misalignment << 40e-6, -25e-6, 30e-6, 20e-6, -60e-6, -35e-6, 45e-6, 25e-6, 80e-6;
  return s;
}

int k_index(int i) { return L::kNav + filter::cal_index<L>(filter::Quantity::AccelScale, i); }

TEST(FullScaleLayout, FindsTheObservableAccelerometerScaleFactors) {
  const config::Scenario s = scale_scenario();
  const LayoutRun<L> r = run_layout<L>(s);
  const auto err = layout_errors(r, s.sim.truth);
  const filter::ModelVerdict v = filter::model_verdict(r.stats, s.filter.gate_chi2);
  std::printf("[measured] full_scale on the full size effect + K_g + k, 1 h: model %s (NIS mean %.4f, band "
              "%.4f..%.4f, %.3f %% gated); state, error, sigma, sigma_T/sigma_0, target\n",
              filter::to_string(v.fit), v.nis_mean, v.nis_low, v.nis_high, 100.0 * v.rejected_fraction);
  EXPECT_EQ(v.fit, filter::ModelVerdict::Fit::Fits) << v.reason;
  EXPECT_EQ(r.stats.health_failures, 0u);
  std::vector<std::string> short_of_target;
  for (int k = 0; k < L::kCal; ++k) {
    const filter::CalState& c = L::cal_states[static_cast<std::size_t>(k)];
    const int i = L::kNav + k;
    const std::string name(L::state_names[static_cast<std::size_t>(i)]);
    const double ratio = r.final.sigma[i] / r.first.sigma[i];
    const double target = full_size_target(c);
    const bool observable = ratio < filter::kObservableRatio;
    const bool reachable = r.final.sigma[i] <= target;
    if (target > 0.0 && !(observable && reachable)) short_of_target.push_back(name);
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
  std::printf("[measured] states short of their target:");
  for (const std::string& n : short_of_target) std::printf(" %s", n.c_str());
  std::printf("\n");
  // those of the full layout (test_full_layout.cpp: accel_bias_x, delta_azx, lever_x_x) and the
  // installation angles K_g blurs (docs/VALIDATION.md, observability of full_gyro_scale: a rotation
  // of the gyro triad against the accelerometers looks like the installation angles under this scheme)
  EXPECT_EQ(short_of_target, (std::vector<std::string>{"accel_bias_x", "dbeta_ax", "dbeta_ay", "alpha_ax", "alpha_ay",
                                                        "delta_azx", "delta_azy", "lever_x_x"}));
  // the scale factors: k_y and k_z determined (σ_T/σ₀ < 0.1) and within 3σ, k_x not determined
  for (int a = 0; a < 3; ++a) {
    const int i = k_index(a);
    const double ratio = r.final.sigma[i] / r.first.sigma[i];
    std::printf("[measured] k_%c: truth %+.1f ppm, error %+.3f ppm, sigma %.3f ppm (sigma_T/sigma_0 %.4f)\n", "xyz"[a],
                s.sim.truth.accel_scale[a] * 1e6, err[i - L::kNav] * 1e6, r.final.sigma[i] * 1e6, ratio);
    if (a == 0) {
      EXPECT_GT(ratio, filter::kUnobservableRatio);
    } else {
      EXPECT_LT(ratio, filter::kObservableRatio);
      EXPECT_LE(std::abs(err[i - L::kNav]), 3.0 * r.final.sigma[i]);
    }
  }
}

TEST(FullScaleLayout, FiveSeedsStayInsideTwoSigma) {
  config::Scenario s = scale_scenario();
  int inside = 0, total = 0, k_inside = 0, k_total = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    s.sim.seed = seed;
    const LayoutRun<L> r = run_layout<L>(s);
    const auto err = layout_errors(r, s.sim.truth);
    EXPECT_EQ(r.stats.health_failures, 0u) << "seed " << seed;
    for (int k = 0; k < L::kCal; ++k, ++total) inside += std::abs(err[k]) <= 2.0 * r.final.sigma[L::kNav + k];
    for (int a = 0; a < 3; ++a, ++k_total) {
      const int i = k_index(a);
      k_inside += std::abs(err[i - L::kNav]) <= 2.0 * r.final.sigma[i];
      std::printf("[measured] seed %llu: k_%c error %+.3f ppm, sigma %.3f ppm\n", static_cast<unsigned long long>(seed),
                  "xyz"[a], err[i - L::kNav] * 1e6, r.final.sigma[i] * 1e6);
    }
  }
  std::printf("[measured] full_scale, 5 seeds: %d of %d calibration-state errors inside 2 sigma (%.1f %%); "
              "scale factors %d of %d\n", inside, total, 100.0 * inside / total, k_inside, k_total);
  // 95.4 % expected; 90 % is about 3 binomial standard deviations below it for 155 errors
  EXPECT_GE(inside, static_cast<int>(std::ceil(0.9 * total)));
}

}  // namespace
}  // namespace rins::test
