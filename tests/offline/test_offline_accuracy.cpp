// Issue 4 target 4: over 20 seeds of the shipped scenario (1 h each), the RMS calibration error
// of the iterated batch smoother is no larger than that of the online filter, which is no larger
// than that of the paper's fit; and the smoother's errors lie inside its 3σ. Seeds run on two
// threads (each run is independent and deterministic).
//
// Smoother and online filter: Δβ and the lever arms are random constants, and for a linear
// Gaussian model the forward filter's estimate of a constant at the end of the run IS its
// smoothed estimate (the RTS backward pass leaves the constants' final estimate unchanged). Only
// the linearization separates them: the online filter's closed loop linearizes about its
// estimate at each epoch, the iterated smoother about the smoothed trajectory. Measured: they
// differ by up to 0.15 σ on a seed, and their RMS over 20 seeds agree to 3e-4 — the data cannot
// order them. So "smoother ≤ online" is tested as what it can mean here: the smoother is not
// significantly worse — the paired mean of e_smoothed² − e_online² (in σ², over seeds and
// components of a group) is below twice its standard error. "online ≤ paper fit" is a plain RMS
// comparison (figures: docs/VALIDATION.md).

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <thread>
#include <vector>

#include "filter/offline/smoother.hpp"
#include "support/run_support.hpp"
#include "tools/offline.hpp"
#include "models/units.hpp"

namespace rins::test {
namespace {

using L = filter::DefaultLayout;
constexpr int kSeeds = 20;
constexpr int kConstants = L::kSize - L::dbeta.idx;  // Δβ (2), lever arms (4)

struct SeedResult {
  // errors of the constants (rad, m) by method, and the smoother's calibration errors/σ at the end
  std::array<double, kConstants> online{}, smoothed{}, fit{};
  std::array<double, L::kCal> smoothed_z{};
  std::array<double, kConstants> sigma{};  ///< the smoother's σ of the constants
  double max_online_diff_sigma = 0.0;  ///< max over the constants of |smoothed − online| / σ
  bool fit_valid = false;
};

SeedResult run_seed(int seed) {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.seed = static_cast<std::uint64_t>(seed);
  SeedResult r;
  const CalibrationRun online = run_calibration(s);
  const filter::Vector e_on = calibration_errors(online.final, s.sim.truth, online.truth);

  tools::SampleSource src;
  src.simulation = s.sim;
  const tools::SmoothRun sm = tools::smooth_source(s, src, {});
  filter::Estimate est;
  est.calibration = sm.result.calibration_end;
  const filter::Vector e_sm = calibration_errors(est, s.sim.truth, online.truth);  // truth at the end

  const tools::FitRun fit = tools::fit_source(s, src, filter::fit_options_for(s.sim.site));
  const models::ImuParameters fitted = fit.result.corrected(s.prior);
  est.calibration = fitted;
  const filter::Vector e_fit = calibration_errors(est, s.sim.truth, online.truth);
  r.fit_valid = fit.result.dbeta_valid && fit.result.lever_valid;
  for (int i = 0; i < kConstants; ++i) {
    r.online[i] = e_on[L::dbeta.idx + i];
    r.smoothed[i] = e_sm[L::dbeta.idx + i];
    r.fit[i] = e_fit[L::dbeta.idx + i];
  }
  for (int i = 0; i < L::kCal; ++i) r.smoothed_z[i] = e_sm[L::kNav + i] / sm.result.sigma_end[L::kNav + i];
  for (int i = 0; i < kConstants; ++i) r.sigma[i] = sm.result.sigma_end[L::dbeta.idx + i];
  for (int i = 0; i < kConstants; ++i)
    r.max_online_diff_sigma = std::max(r.max_online_diff_sigma, std::abs(r.smoothed[i] - r.online[i]) /
                                                                    sm.result.sigma_end[L::dbeta.idx + i]);
  return r;
}

TEST(OfflineAccuracy, SmootherNoWorseThanOnlineNoWorseThanPaperFitOver20Seeds) {
  std::vector<SeedResult> results(kSeeds);
  {
    std::vector<std::thread> workers;
    for (int w = 0; w < 2; ++w)
      workers.emplace_back([&, w] {
        for (int k = w; k < kSeeds; k += 2) results[static_cast<std::size_t>(k)] = run_seed(k + 1);
      });
    for (auto& t : workers) t.join();
  }
  // RMS over seeds, pooled per group: Δβ [arcsec], lever arms [mm]
  struct Group {
    const char* name;
    int first, count;
    double unit;
  };
  const Group groups[] = {{"dbeta", 0, 2, units::kArcsecToRad}, {"lever arms", 2, 4, 1e-3}};
  for (const Group& g : groups) {
    double on = 0.0, sm = 0.0, fi = 0.0;
    for (const SeedResult& r : results)
      for (int i = g.first; i < g.first + g.count; ++i) {
        on += r.online[i] * r.online[i];
        sm += r.smoothed[i] * r.smoothed[i];
        fi += r.fit[i] * r.fit[i];
      }
    const double n = kSeeds * g.count;
    on = std::sqrt(on / n) / g.unit;
    sm = std::sqrt(sm / n) / g.unit;
    fi = std::sqrt(fi / n) / g.unit;
    // paired: d = (e_s² − e_o²)/σ² per seed and component
    std::vector<double> d;
    for (const SeedResult& r : results)
      for (int i = g.first; i < g.first + g.count; ++i)
        d.push_back((r.smoothed[i] * r.smoothed[i] - r.online[i] * r.online[i]) / (r.sigma[i] * r.sigma[i]));
    double mean = 0.0, var = 0.0;
    for (double x : d) mean += x / static_cast<double>(d.size());
    for (double x : d) var += (x - mean) * (x - mean) / static_cast<double>(d.size() - 1);
    const double se = std::sqrt(var / static_cast<double>(d.size()));
    std::printf("[measured] %d seeds, RMS error of %s: smoothed %.5f, online %.5f (ratio %.5f), paper fit %.4f %s; "
                "paired mean (e_s^2 - e_o^2)/sigma^2 %+.4f +- %.4f\n",
                kSeeds, g.name, sm, on, sm / on, fi, g.unit == units::kArcsecToRad ? "arcsec" : "mm", mean, se);
    EXPECT_LE(mean, 2.0 * se) << g.name << ": the smoother is significantly worse than the online filter";
    EXPECT_LE(on, fi) << g.name;
  }
  for (int i = 0; i < kConstants; ++i) {
    double on = 0.0, sm = 0.0, fi = 0.0;
    for (const SeedResult& r : results) {
      on += r.online[i] * r.online[i];
      sm += r.smoothed[i] * r.smoothed[i];
      fi += r.fit[i] * r.fit[i];
    }
    const double u = i < 2 ? units::kArcsecToRad : 1e-3;
    std::printf("[measured]   %-10s RMS smoothed %.4f online %.4f fit %.4f\n",
                L::state_names[static_cast<std::size_t>(L::dbeta.idx + i)].data(), std::sqrt(sm / kSeeds) / u,
                std::sqrt(on / kSeeds) / u, std::sqrt(fi / kSeeds) / u);
  }
  double max_diff = 0.0;
  for (const SeedResult& r : results) max_diff = std::max(max_diff, r.max_online_diff_sigma);
  std::printf("[measured] largest |smoothed - online| of a constant over the seeds: %.3f sigma\n", max_diff);
  int outside = 0, worst_seed = 0, worst_state = 0;
  double worst = 0.0;
  for (int k = 0; k < kSeeds; ++k) {
    EXPECT_TRUE(results[static_cast<std::size_t>(k)].fit_valid) << "seed " << k + 1;
    for (int i = 0; i < L::kCal; ++i) {
      const double z = std::abs(results[static_cast<std::size_t>(k)].smoothed_z[i]);
      if (z > worst) {
        worst = z;
        worst_seed = k + 1;
        worst_state = i;
      }
      if (z > 3.0) ++outside;
      // nothing beyond 4σ: P(|z| > 4) = 6.3e-5 per draw, 1.5 % over the 240
      EXPECT_LE(z, 4.0) << "seed " << k + 1 << ": smoothed " << L::state_names[static_cast<std::size_t>(L::kNav + i)];
    }
  }
  // Beyond 3σ a consistent smoother has P = 0.27 % per draw, so 0.65 of the 240 errors on average:
  // "none" would fail half the time. At most 3 (binomial tail P(k ≥ 4) = 0.3 %).
  EXPECT_LE(outside, 3);
  std::printf("[measured] smoother: %d of %d calibration errors outside 3 sigma, largest |error|/sigma %.3f (%s, seed "
              "%d)\n",
              outside, kSeeds * L::kCal, worst, L::state_names[static_cast<std::size_t>(L::kNav + worst_state)].data(),
              worst_seed);
}

}  // namespace
}  // namespace rins::test
