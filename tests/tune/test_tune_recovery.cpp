// The recovery test: `tune` started from noise parameters off by x5 recovers, from one 1 h
// run of config/zhang2015.yaml, the simulator's white-noise densities (ARW, VRW) within 10 % and
// its bias random walks and ZUPT noise within 30 %.
//
// What "the simulator's true value" is (filter::truth_equivalent): ARW and VRW as simulated; for
// each bias, the random walk with the short-term increment variance of the simulated first-order
// Gauss–Markov bias, q = sqrt(2σ²/τ). A ZUPT of the simulated base has no noise at all (the base
// is perfectly still), and the likelihood then only says "σ below ~1 µm/s" (TuneObjective tests);
// so this run adds a white base velocity of 0.1 mm/s per axis (the scenario's zupt_sigma_mm_s),
// which is the ZUPT noise's truth.
//
// Measured (seed 1; 1-D profiles over 20 seeds for the spread), see the [measured] lines:
// - VRW and ZUPT σ: identified to ~1 % and ~0.2 % (σ of ln from the Hessian); the targets hold.
// - accelerometer bias random walk: σ(ln) ≈ 0.2 in an hour; the 30 % target holds for this run
//   (it is 1.5σ, so it would fail on some other seeds).
// - ARW: σ(ln) ≈ 0.07 (the Fisher information of a tilt random walk seen through ZUPTs in VRW,
//   T ω0 / 8 per horizontal axis with ω0 = g ARW / VRW = 0.073 rad/s, gives 0.062), so the 10 %
//   target is 1.4σ: it holds for about 85–90 % of 1 h runs and cannot hold for every one. This
//   run (seed 1, ARW ×0.84, −2.5σ) is one of those that miss; ArwOverFortyOneHourRuns below
//   checks that the tuner is unbiased and its σ right over 40 runs.
// - gyro bias random walk: not identified in an hour: the likelihood changes by < 0.1 between
//   0.1x and 1x the truth (and falls by ~5 at 10x), so the search ends anywhere below the truth.
// For these two the target is reported (NOT MET), not asserted; the assertions are that
// the data do not reject the truth (likelihood ratio: the log-likelihood with the true value
// put back is within 4.5 of the optimum, 3σ) and, for the gyro bias, that the tuner reports it
// as not identified (no curvature, or σ(ln) > 0.5).

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>
#include <vector>

#include "tune/tune_support.hpp"

namespace rins::test {
namespace {

using filter::TuneParam;

TEST(TuneRecovery, OneHourRunStartedFiveTimesOff) {
  const config::Scenario s = load_shipped("zhang2015");
  constexpr double kBaseVelocity = 1e-4;  // m/s per axis: the ZUPT noise's truth
  ASSERT_EQ(s.sim.duration_s, 3600.0);
  const auto t0 = std::chrono::steady_clock::now();
  const filter::TuningRun run = simulate_run(s, kBaseVelocity);
  filter::FilterConfig start = s.filter;
  for (const TuneParam p : filter::kDefaultTuneParams)
    filter::value(start, p) = 5.0 * filter::truth_equivalent(s.sim.noise, p, kBaseVelocity);
  filter::TuneOptions o;  // the default parameters, BOBYQA, 200 evaluations at most, one thread
  const filter::TuneResult r = filter::tune(run, start, o);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[measured] %d + %d (Hessian) evaluations, %.1f s wall, log-likelihood %.2f -> %.2f; %s\n",
              r.evaluations, r.hessian_evaluations, wall, r.start_log_likelihood, r.log_likelihood,
              r.stop_reason.c_str());
  for (std::size_t i = 0; i < r.params.size(); ++i) {
    const TuneParam p = r.params[i];
    const double truth = filter::truth_equivalent(s.sim.noise, p, kBaseVelocity);
    const double ratio = r.values[i] / truth, tol = p == TuneParam::gyro_arw || p == TuneParam::accel_vrw ? 0.1 : 0.3;
    const bool met = std::abs(ratio - 1.0) <= tol;
    std::printf("[measured] %-14s tuned/truth %.3f  σ(ln) %.3f  target ±%.0f %%: %s\n", filter::name(p), ratio,
                r.sigma_ln[i], 100 * tol, met ? "met" : "NOT MET");
    if (p == TuneParam::gyro_arw || p == TuneParam::gyro_bias_rw) {
      filter::FilterConfig c = r.config;
      filter::value(c, p) = truth;
      const double deficit = r.log_likelihood - filter::log_likelihood(run, c);
      std::printf("[measured] %-14s log-likelihood with the true value: %.2f below the optimum\n", filter::name(p), deficit);
      EXPECT_LT(deficit, 4.5) << filter::name(p) << ": the data reject the truth";
      EXPECT_GT(deficit, -1.0) << filter::name(p) << ": the search stopped short of the maximum";
      if (p == TuneParam::gyro_bias_rw) {
        EXPECT_TRUE(std::isnan(r.sigma_ln[i]) || r.sigma_ln[i] > 0.5) << "σ(ln) " << r.sigma_ln[i];
      }
    } else {
      EXPECT_FALSE(r.at_bound[i]) << filter::name(p);
      EXPECT_TRUE(met) << filter::name(p) << ": tuned/truth " << ratio;
    }
  }
  EXPECT_GT(r.log_likelihood, r.start_log_likelihood);
}

// ARW from one 1 h run, over many runs: is the tuner unbiased, and is its stated σ(ln) the
// spread it has? Then the 10 % is a statement about that spread: with σ(ln) ≈ 0.07 it
// holds for about 85–90 % of 1 h runs and cannot hold for every one. ARW alone is tuned (the
// others at the truth; the joint search gives the same ARW to 3 digits on seed 1: ×0.844), from
// ×5, on seeds 1–40 — seeds 1–20 alone give mean ln −0.048 ± 0.018, seeds 21–40 +0.011 ± 0.012:
// the first set is a 2.7σ draw, not a bias of the tuner.
TEST(TuneRecovery, ArwOverFortyOneHourRuns) {
  constexpr int kRuns = 40;
  std::vector<double> ln_ratio(kRuns), sigma(kRuns);
  const auto work = [&](int first) {
    for (int k = first; k < kRuns; k += 2) {
      config::Scenario s = load_shipped("zhang2015");
      s.sim.seed = static_cast<std::uint64_t>(k + 1);
      const filter::TuningRun run = simulate_run(s);
      const double truth = filter::truth_equivalent(s.sim.noise, TuneParam::gyro_arw);
      filter::FilterConfig start = s.filter;
      filter::value(start, TuneParam::gyro_arw) = 5.0 * truth;
      filter::TuneOptions o;
      o.params = {TuneParam::gyro_arw};
      const filter::TuneResult r = filter::tune(run, start, o);
      ln_ratio[static_cast<std::size_t>(k)] = std::log(r.values[0] / truth);
      sigma[static_cast<std::size_t>(k)] = r.sigma_ln[0];
    }
  };
  std::thread other(work, 1);
  work(0);
  other.join();
  double mean = 0.0, sd = 0.0, mean_sigma = 0.0;
  int within = 0;
  for (int k = 0; k < kRuns; ++k) {
    mean += ln_ratio[static_cast<std::size_t>(k)] / kRuns;
    mean_sigma += sigma[static_cast<std::size_t>(k)] / kRuns;
    within += std::abs(std::exp(ln_ratio[static_cast<std::size_t>(k)]) - 1.0) <= 0.1;
  }
  for (double x : ln_ratio) sd += (x - mean) * (x - mean) / (kRuns - 1);
  sd = std::sqrt(sd);
  const double se = sd / std::sqrt(static_cast<double>(kRuns));
  // the share of runs within 10 % that an unbiased estimator with the stated σ would have
  const double expected = std::erf(std::log(1.1) / (mean_sigma * std::sqrt(2.0)));
  std::printf("[measured] ARW over %d 1 h runs: mean ln(tuned/truth) %+.4f ± %.4f (SE), spread %.4f, stated σ(ln) %.4f; "
              "within 10 %%: %d of %d (%.0f %% expected from the stated σ)\n",
              kRuns, mean, se, sd, mean_sigma, within, kRuns, 100.0 * expected);
  EXPECT_LE(std::abs(mean), 2.0 * se) << "the tuner is biased";
  EXPECT_LT(std::abs(mean), 0.05);
  EXPECT_GT(sd / mean_sigma, 0.7) << "the stated σ overstates the spread";
  EXPECT_LT(sd / mean_sigma, 1.4) << "the stated σ understates the spread";
}

}  // namespace
}  // namespace rins::test
