// Monte Carlo covariance consistency of the calibration filter (issue: `rins consistency`).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "filter/analysis/consistency.hpp"
#include "support/run_support.hpp"

namespace rins::test {
namespace {

using filter::NeesAt;
using L = filter::DefaultLayout;
constexpr filter::LayoutKind kPaper = filter::LayoutKind::Paper;

filter::SimulationSetup setup_of(const config::Scenario& s) { return {s.sim, s.prior, s.filter}; }

/// zhang2015 with the filter tuned to the simulator: its noise densities already are; the ZUPT σ
/// must be ≪ the velocity noise between two ZUPTs (VRW·√0.1 s = 0.025 mm/s) because the simulated
/// base is perfectly still: the pseudo-measurement v = 0 has no noise at all.
filter::SimulationSetup tuned(double duration_s = 3600.0) {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.duration_s = duration_s;
  filter::SimulationSetup setup = setup_of(s);
  setup.filter.zupt_sigma_m_s = 1e-6;
  return setup;
}

TEST(Consistency, DrawsFollowTheFilterPrior) {
  const filter::SimulationSetup setup = tuned();
  const filter::InitialSigma& s0 = setup.filter.initial;
  constexpr int n = 4000;
  double att = 0, vel = 0, pos = 0, dbeta = 0, lever = 0, gyro = 0;
  for (int j = 0; j < n; ++j) {
    const filter::DrawnRun d = filter::draw_run(setup, 1000 + j);
    ASSERT_EQ(d.sim.seed, 1000u + j);
    att += d.attitude_error.cwiseQuotient(s0.attitude).squaredNorm() / (3 * n);
    vel += d.velocity_error.cwiseQuotient(s0.velocity).squaredNorm() / (3 * n);
    pos += d.position_error.cwiseQuotient(s0.position).squaredNorm() / (3 * n);
    dbeta += std::pow((d.sim.truth.install.beta_ax - setup.prior.install.beta_ax) / s0.dbeta, 2) / n;
    lever += std::pow((d.sim.truth.lever_arm[2].z() - setup.prior.lever_arm[2].z()) / s0.lever_arm, 2) / n;
    gyro += (d.sim.truth.gyro_bias - setup.prior.gyro_bias).cwiseQuotient(s0.gyro_bias).squaredNorm() / (3 * n);
  }
  for (double v : {att, vel, pos, dbeta, lever}) EXPECT_NEAR(v, 1.0, 0.06);
  // the constant drift leaves room for the stationary Gauss–Markov part: σ_c² = σ₀² − σ_GM²
  const double gm = setup.sim.noise.gyro_bias_instability / s0.gyro_bias.x();
  EXPECT_NEAR(gyro, 1.0 - gm * gm, 0.06);
  // reproducible per seed; the unestimated parameters are the scenario's
  const filter::DrawnRun a = filter::draw_run(setup, 7), b = filter::draw_run(setup, 7), c = filter::draw_run(setup, 8);
  EXPECT_EQ(a.sim.truth.accel_bias, b.sim.truth.accel_bias);
  EXPECT_NE(a.sim.truth.accel_bias, c.sim.truth.accel_bias);
  EXPECT_EQ(a.sim.truth.install.alpha_ax, setup.sim.truth.install.alpha_ax);
}

// Which test each check gets follows the filter's process noise, not the block's name.
TEST(Consistency, RandomConstantChecksAreThoseWithZeroProcessNoise) {
  filter::SimulationSetup setup = tuned();
  using T = filter::NeesTest;
  auto test = [&](int c) { return filter::nees_check_test(c, setup.filter); };
  // shipped: dbeta_rw = lever_arm_rw = 0; the whole state contains them
  for (int c : {0, 6, 7, 8}) EXPECT_EQ(test(c), T::RandomConstant) << filter::nees_check_name(kPaper, c);
  for (int c : {1, 2, 3, 4, 5}) EXPECT_EQ(test(c), T::PerEpoch) << filter::nees_check_name(kPaper, c);
  setup.filter.noise.dbeta_rw = 1e-9;
  EXPECT_EQ(test(6), T::PerEpoch);
  EXPECT_EQ(test(0), T::RandomConstant);  // the lever arms still are constants
  setup.filter.noise.lever_arm_rw = 1e-9;
  EXPECT_EQ(test(0), T::PerEpoch);
  setup.filter.noise.accel_bias_rw = 0.0;
  EXPECT_EQ(test(5), T::RandomConstant);

  // the verdicts: PerEpoch on the fraction inside; RandomConstant on the last epoch and the time-mean
  filter::ConsistencyResult r;
  r.runs = 50;
  r.test = {};
  r.test[6] = T::RandomConstant;
  for (int c : {1, 6}) {
    r.nees_bounds[c] = filter::average_chi2_bounds(50, filter::nees_check_dof(kPaper, c), 0.95);
    r.last_bounds[c] = filter::average_chi2_bounds(50, filter::nees_check_dof(kPaper, c), 0.99);
  }
  r.confidence = 0.95;
  filter::NeesSeries& ns = r.nees[0];
  ns.inside[1] = 0.91;
  ns.keff[1] = 1000.0;  // decorrelates within the run
  ns.mean[1] = 100.0;   // not looked at for PerEpoch
  ns.inside[6] = 0.0;   // not looked at for RandomConstant
  ns.mean[6] = 2.0;
  ns.mean_band[6] = {1.6, 2.4};
  ns.last[6] = 2.0;
  EXPECT_EQ(filter::nees_test_applied(r, NeesAt::Prior, 1, 0.9), T::PerEpoch);
  EXPECT_TRUE(filter::nees_check_passes(r, NeesAt::Prior, 1, 0.9));
  EXPECT_FALSE(filter::nees_check_passes(r, NeesAt::Prior, 1, 0.95));
  EXPECT_TRUE(filter::nees_check_passes(r, NeesAt::Prior, 6, 0.9));
  ns.last[6] = r.last_bounds[6].upper * 1.01;
  EXPECT_FALSE(filter::nees_check_passes(r, NeesAt::Prior, 6, 0.9));
  ns.last[6] = 2.0;
  ns.mean[6] = 1.59;  // outside the band from the runs' spread
  EXPECT_FALSE(filter::nees_check_passes(r, NeesAt::Prior, 6, 0.9));

  // a process-noise check with few independent epochs per run is judged as slow: K_min = 9 p(1 − p)/(p − f)²
  EXPECT_NEAR(filter::min_effective_epochs(0.95, 0.9), 9 * 0.95 * 0.05 / (0.05 * 0.05), 1e-9);
  EXPECT_TRUE(std::isinf(filter::min_effective_epochs(0.95, 0.95)));
  ns.keff[1] = 170.0;
  ns.inside[1] = 0.5;  // not looked at for Slow
  ns.mean[1] = 3.2;
  ns.mean_band[1] = {2.6, 3.4};
  r.last_bounds[1] = filter::average_chi2_bounds(50, 3, 0.99);
  ns.last[1] = 3.0;
  EXPECT_EQ(filter::nees_test_applied(r, NeesAt::Prior, 1, 0.9), T::Slow);
  EXPECT_TRUE(filter::nees_check_passes(r, NeesAt::Prior, 1, 0.9));
  ns.mean[1] = 3.5;
  EXPECT_FALSE(filter::nees_check_passes(r, NeesAt::Prior, 1, 0.9));
  ns.keff[1] = 172.0;
  EXPECT_EQ(filter::nees_test_applied(r, NeesAt::Prior, 1, 0.9), T::PerEpoch);
}

/// Two results of the same runs are the same, bit for bit.
void expect_same(const filter::ConsistencyResult& a, const filter::ConsistencyResult& b) {
  ASSERT_EQ(a.t, b.t);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(a.nees[k].anees, b.nees[k].anees);
    EXPECT_EQ(a.nees[k].mean, b.nees[k].mean);
    EXPECT_EQ(a.nees[k].inside, b.nees[k].inside);
    EXPECT_EQ(a.nees[k].keff, b.nees[k].keff);
  }
  EXPECT_EQ(a.anis, b.anis);
  EXPECT_EQ(a.whiteness_inside, b.whiteness_inside);
  EXPECT_EQ(a.mean_rho1, b.mean_rho1);
  EXPECT_EQ(a.max_nis_mismatch, b.max_nis_mismatch);
  EXPECT_EQ(a.final_rms_error, b.final_rms_error);
  EXPECT_EQ(a.final_rms_sigma, b.final_rms_sigma);
}

/// Short-run options: `runs` runs on `threads` threads, counted from 10 s.
filter::ConsistencyOptions short_runs(int runs, int threads) {
  filter::ConsistencyOptions o;
  o.runs = runs;
  o.skip_s = 10.0;
  o.threads = threads;
  return o;
}

TEST(Consistency, ResultDoesNotDependOnTheNumberOfThreads) {
  const filter::SimulationSetup setup = tuned(120.0);
  filter::ConsistencyOptions o = short_runs(4, 1);
  const filter::ConsistencyResult one = filter::run_consistency(setup, o);
  o.threads = 3;
  const filter::ConsistencyResult three = filter::run_consistency(setup, o);
  ASSERT_EQ(one.t.size(), 120u);
  expect_same(one, three);
}

// What `mpirun rins consistency` does, without MPI: the runs split over "ranks" (j mod 3), each
// rank's traces packed to bytes and unpacked, reduced in run order: the same result, bit for bit.
TEST(Consistency, RunsSplitOverProcessesReduceToTheSameResult) {
  const filter::SimulationSetup setup = tuned(120.0);
  const filter::ConsistencyOptions o = short_runs(5, 2);
  const filter::ConsistencyResult whole = filter::run_consistency(setup, o);
  std::vector<filter::RunTrace> traces(5);
  for (int rank = 2; rank >= 0; --rank) {  // any order of arrival
    std::vector<int> mine;
    for (int j = rank; j < o.runs; j += 3) mine.push_back(j);
    const std::vector<filter::RunTrace> part = filter::trace_runs(setup, o, mine);
    ASSERT_EQ(part.size(), mine.size());
    for (std::size_t i = 0; i < mine.size(); ++i) {
      const std::vector<char> bytes = filter::pack_trace(part[i]);
      traces[static_cast<std::size_t>(mine[i])] = filter::unpack_trace(bytes.data(), bytes.size());
      EXPECT_THROW(filter::unpack_trace(bytes.data(), bytes.size() - 1), std::invalid_argument);
    }
  }
  const filter::ConsistencyResult split = filter::reduce_consistency(setup, o, traces);
  ASSERT_EQ(split.final_rms_error.size(), static_cast<std::size_t>(L::kSize));
  expect_same(split, whole);
  traces.pop_back();
  EXPECT_THROW(filter::reduce_consistency(setup, o, traces), std::invalid_argument);
}

// The test 1: 50 runs of 1 h, the filter tuned to the simulator's noise.
TEST(Consistency, TunedFilterIsConsistentOverFiftyRuns) {
  filter::ConsistencyOptions o;  // 50 runs, seeds 1..50, 1 s grid, from 60 s
  const filter::ConsistencyResult r = filter::run_consistency(tuned(), o);
  const filter::NeesSeries& prior = r.at(NeesAt::Prior);
  const filter::NeesSeries& post = r.at(NeesAt::Posterior);
  std::printf(
      "[measured] 50 x 1 h Monte Carlo in %.1f s wall time; fraction of epochs inside the 95 %% bounds "
      "(time-mean ANEES / dof; after-ZUPT mean):\n",
      r.wall_s);
  for (int c = 0; c < filter::nees_check_count(kPaper); ++c) {
    const std::size_t ci = static_cast<std::size_t>(c);
    std::printf("[measured]   %-12s %.3f  (mean %.3f / %d; after the ZUPT %.3f)\n", filter::nees_check_name(kPaper, c).data(),
                prior.inside[ci], prior.mean[ci], filter::nees_check_dof(kPaper, c), post.mean[ci]);
  }
  std::printf(
      "[measured]   NIS %.3f inside (mean %.3f, %zu grid epochs left out for a gated ZUPT); whiteness %.3f inside "
      "+-%.4f, mean rho(1) %.4f; S rebuilt to %.1e\n",
      r.nis_inside, r.nis_mean, r.nis_excluded, r.whiteness_inside, r.whiteness_bound, r.mean_rho1, r.max_nis_mismatch);
  EXPECT_EQ(r.health_failures, 0u);
  EXPECT_LT(r.max_nis_mismatch, 1e-6);  // the innovation covariance rebuilt from P⁺ reproduces the filter's NIS
  // The criterion (≥ 90 % of the epochs inside) for the checks whose NEES decorrelates
  // within the run (states driven by process noise) and for the NIS.
  for (int c : {1, 2, 4, 5})  // attitude, velocity, gyro_bias, accel_bias
    EXPECT_GE(prior.inside[static_cast<std::size_t>(c)], 0.9) << filter::nees_check_name(kPaper, c);
  EXPECT_GE(r.nis_inside, 0.9);
  EXPECT_GE(r.whiteness_inside, 0.9);
  // Random constants (Δβ, lever arms: informed only around the X flips) and the unobservable
  // position keep one error draw per run for many minutes, so their ANEES moves in steps a
  // flip interval (~10 min) apart and is inside or outside the bounds in chunks of that length.
  // The fraction of epochs inside is then a handful of correlated trials, whatever the number
  // of runs: in six sets of 50 seeds (1..300) it fell below 0.9 in every set for one of Δβ,
  // the lever arms or (once, 0.871) the accelerometer bias, while the time-mean ANEES of every
  // block stayed within 10 % of its dof. For them and for the whole state the check is the
  // time-mean ANEES inside the per-epoch bounds (valid and conservative: the time-mean varies
  // less than one epoch's ANEES).
  for (int c = 0; c < filter::nees_check_count(kPaper); ++c) {
    const std::size_t ci = static_cast<std::size_t>(c);
    EXPECT_TRUE(r.nees_bounds[ci].contains(prior.mean[ci])) << filter::nees_check_name(kPaper, c) << " " << prior.mean[ci];
  }
  // ... and every check passes the test `rins consistency` gives it (filter::NeesTest): the
  // random constants and the whole state on the last epoch's ANEES and the time-mean
  for (int c = 0; c < filter::nees_check_count(kPaper); ++c)
    EXPECT_TRUE(filter::nees_check_passes(r, NeesAt::Prior, c, 0.9))
        << filter::nees_check_name(kPaper, c) << " last " << prior.last[static_cast<std::size_t>(c)];
  // after the update the velocity is far better than P⁺ ≈ R says: the noise-free ZUPT
  EXPECT_LT(post.mean[2], 0.1 * prior.mean[2]);
}

// ZUPTs at every sample (20 Hz) see the sample after each ramp kink of a turn, where the
// encoder-derived gimbal rate — and the lever-arm compensation and model — is off (see
// CalibrationFilter): without skipping those ZUPTs the lever-arm ANEES ends above its bounds after
// the first flip (two orders of magnitude with the three-point rates of the first compensation,
// 2–3 times the bound since the cubic end rates and the interval mean of K); with the shipped rule
// it is consistent. (At 10 Hz the shipped scheme's kinks fall on samples between ZUPTs, which hid
// this.)
TEST(Consistency, ZuptsAtEverySampleStayConsistentThroughTheFlips) {
  filter::SimulationSetup setup = tuned(1300.0);  // two flips
  setup.filter.zupt_rate_hz = 0.0;
  filter::ConsistencyOptions o;
  const filter::ConsistencyResult r = filter::run_consistency(setup, o);
  setup.filter.zupt_skip_accel_jump_rad_s2 = 0.0;
  const filter::ConsistencyResult no_skip = filter::run_consistency(setup, o);
  const auto& p = r.at(NeesAt::Prior).mean;
  const auto& q = no_skip.at(NeesAt::Prior).mean;
  std::printf("[measured] ZUPT every sample, 50 x 1300 s: time-mean ANEES state %.2f, lever y %.2f, lever z %.2f, "
              "dbeta %.2f; whiteness %.3f inside; without the skip rule: state %.1f, lever y %.1f, lever z %.1f, "
              "whiteness %.3f\n",
              p[0], p[7], p[8], p[6], r.whiteness_inside, q[0], q[7], q[8], no_skip.whiteness_inside);
  for (int c = 0; c < filter::nees_check_count(kPaper); ++c) {
    const std::size_t ci = static_cast<std::size_t>(c);
    EXPECT_TRUE(r.nees_bounds[ci].contains(p[ci])) << filter::nees_check_name(kPaper, c) << " " << p[ci];
  }
  EXPECT_GE(r.nis_inside, 0.9);
  EXPECT_GT(std::max(q[7], q[8]), r.nees_bounds[7].upper);  // the failure the rule removes
}

// The test 2: the same filter with its noise ×0.1 is flagged.
TEST(Consistency, MistunedFilterIsFlagged) {
  filter::SimulationSetup setup = tuned(600.0);
  setup.filter = filter::scale_noise(setup.filter, 0.1);
  filter::ConsistencyOptions o;
  o.runs = 10;
  const filter::ConsistencyResult r = filter::run_consistency(setup, o);
  const filter::NeesSeries& prior = r.at(NeesAt::Prior);
  std::printf(
      "[measured] noise x0.1: fraction inside attitude %.3f velocity %.3f state %.3f NIS %.3f (mean ANEES "
      "attitude %.1f velocity %.1f)\n",
      prior.inside[1], prior.inside[2], prior.inside[0], r.nis_inside, prior.mean[1], prior.mean[2]);
  EXPECT_LT(prior.inside[0], 0.9);
  EXPECT_LT(prior.inside[1], 0.9);
  EXPECT_LT(prior.inside[2], 0.9);
  EXPECT_LT(r.nis_inside, 0.9);
}

}  // namespace
}  // namespace rins::test
