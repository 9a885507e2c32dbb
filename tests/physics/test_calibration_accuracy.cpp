// The online calibration filter on the paper's experiment in simulation (issue 3, targets 2–8).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "support/run_support.hpp"
#include "models/units.hpp"

namespace rins::test {
namespace {

using L = filter::DefaultLayout;

/// Prints the final calibration against the truth and checks every calibration, drift and bias
/// error against k·σ. Returns the error vector.
filter::Vector report_and_check(const char* label, const config::Scenario& s, const CalibrationRun& r, double k) {
  const filter::Vector err = calibration_errors(r.final, s.sim.truth, r.truth);
  const filter::Vector& sd = r.final.sigma;
  std::printf("[measured] %s: dbeta err %.3f %.3f arcsec (3sigma %.3f %.3f); lever y err %.3f %.3f mm, z err %.3f %.3f mm "
              "(3sigma %.3f %.3f %.3f %.3f); zupt %llu accepted, %llu rejected\n",
              label, err[L::dbeta.idx] / units::kArcsecToRad, err[L::dbeta.idx + 1] / units::kArcsecToRad, 3 * sd[L::dbeta.idx] / units::kArcsecToRad,
              3 * sd[L::dbeta.idx + 1] / units::kArcsecToRad, err[L::lever_y.idx] / units::kMmToM, err[L::lever_y.idx + 1] / units::kMmToM,
              err[L::lever_z.idx] / units::kMmToM, err[L::lever_z.idx + 1] / units::kMmToM, 3 * sd[L::lever_y.idx] / units::kMmToM,
              3 * sd[L::lever_y.idx + 1] / units::kMmToM, 3 * sd[L::lever_z.idx] / units::kMmToM, 3 * sd[L::lever_z.idx + 1] / units::kMmToM,
              static_cast<unsigned long long>(r.stats.zupt_accepted), static_cast<unsigned long long>(r.stats.zupt_rejected));
  std::printf("[measured] %s: gyro drift err %.4f %.4f %.4f deg/h (3sigma %.4f %.4f %.4f); accel bias err %.2f %.2f %.2f ug "
              "(3sigma %.2f %.2f %.2f)\n",
              label, err[9] / units::kDegPerHourToRadPerS, err[10] / units::kDegPerHourToRadPerS, err[11] / units::kDegPerHourToRadPerS, 3 * sd[9] / units::kDegPerHourToRadPerS,
              3 * sd[10] / units::kDegPerHourToRadPerS, 3 * sd[11] / units::kDegPerHourToRadPerS, err[12] / units::kMicroGToMPerS2, err[13] / units::kMicroGToMPerS2, err[14] / units::kMicroGToMPerS2,
              3 * sd[12] / units::kMicroGToMPerS2, 3 * sd[13] / units::kMicroGToMPerS2, 3 * sd[14] / units::kMicroGToMPerS2);
  EXPECT_EQ(r.stats.health_failures, 0u) << r.health;
  for (int i = L::kNav; i < L::kSize; ++i)
    EXPECT_LE(std::abs(err[i]), k * sd[i]) << "state " << L::state_names[static_cast<std::size_t>(i)];
  return err;
}

void expect_target_2(const filter::Vector& err, const filter::Vector& sd) {
  for (int i = L::dbeta.idx; i < L::dbeta.end(); ++i) {
    EXPECT_LE(std::abs(err[i]), 0.1 * units::kArcsecToRad) << L::state_names[static_cast<std::size_t>(i)];
    EXPECT_LE(3 * sd[i], 0.3 * units::kArcsecToRad) << L::state_names[static_cast<std::size_t>(i)];
  }
  for (int i = L::lever_y.idx; i < L::lever_z.end(); ++i) {
    EXPECT_LE(std::abs(err[i]), 0.3 * units::kMmToM) << L::state_names[static_cast<std::size_t>(i)];
    EXPECT_LE(3 * sd[i], 1.0 * units::kMmToM) << L::state_names[static_cast<std::size_t>(i)];
  }
}

// Target 2: the shipped scenario, 1 h at 20 Hz, navigation-grade noise.
TEST(Calibration, PaperScenarioMeetsTheAccuracyTargets) {
  const config::Scenario s = load_shipped("zhang2015");
  const CalibrationRun r = run_calibration(s);
  const filter::Vector err = report_and_check("zhang2015", s, r, 3.0);
  expect_target_2(err, r.final.sigma);
}

// Target 2, second part: the truth has all nine size-effect components and all six installation
// residuals; the default layout models only Δβ and the four lever-arm components about X.
TEST(Calibration, FullSizeEffectTruthShowsTheCostOfTheDefaultLayout) {
  config::Scenario s = load_shipped("zhang2015-full-size-effect");
  s.filter.layout = filter::LayoutKind::Paper;  // the paper layout on hardware outside it
  const CalibrationRun r = run_calibration(s);
  const filter::Vector err = calibration_errors(r.final, s.sim.truth, r.truth);
  const filter::Vector& sd = r.final.sigma;
  std::printf("[measured] full size effect (model error): dbeta err %.3f %.3f arcsec (3sigma %.3f %.3f); lever err "
              "%.3f %.3f %.3f %.3f mm\n",
              err[L::dbeta.idx] / units::kArcsecToRad, err[L::dbeta.idx + 1] / units::kArcsecToRad, 3 * sd[L::dbeta.idx] / units::kArcsecToRad,
              3 * sd[L::dbeta.idx + 1] / units::kArcsecToRad, err[L::lever_y.idx] / units::kMmToM, err[L::lever_y.idx + 1] / units::kMmToM,
              err[L::lever_z.idx] / units::kMmToM, err[L::lever_z.idx + 1] / units::kMmToM);
  EXPECT_EQ(r.stats.health_failures, 0u) << r.health;
  // the unmodelled x-accelerometer arm and installation angles act at rest like biases that the
  // bias states absorb; what is left costs a fraction of a millimetre of lever arm and no Δβ accuracy
  for (int i = L::dbeta.idx; i < L::dbeta.end(); ++i) EXPECT_LE(std::abs(err[i]), 0.1 * units::kArcsecToRad);
  for (int i = L::lever_y.idx; i < L::lever_z.end(); ++i) EXPECT_LE(std::abs(err[i]), 0.5 * units::kMmToM);
}

// Target 3: a first consistency check over 20 seeds.
TEST(Calibration, TwentySeedsStayInsideTwoSigma) {
  config::Scenario s = load_shipped("zhang2015");
  int inside = 0, total = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    s.sim.seed = seed;
    const CalibrationRun r = run_calibration(s);
    const filter::Vector err = calibration_errors(r.final, s.sim.truth, r.truth);
    for (int i = L::kNav; i < L::kSize; ++i, ++total) inside += std::abs(err[i]) <= 2.0 * r.final.sigma[i];
  }
  std::printf("[measured] 20 seeds: %d of %d final calibration-state errors inside 2 sigma (%.1f %%)\n", inside, total,
              100.0 * inside / total);
  EXPECT_GE(inside, static_cast<int>(std::ceil(0.9 * total)));
}

// Target 4: with X locked, Δβ is not observable (it looks like an accelerometer bias with Z
// always up): σ stays at the prior's scale and the estimate does not move by more than its σ.
TEST(Calibration, XLockedSchemeLeavesDbetaUnobservable) {
  const config::Scenario s = load_shipped("zhang2015-x-locked");
  const CalibrationRun r = run_calibration(s);
  for (int i = L::dbeta.idx; i < L::dbeta.end(); ++i) {
    const double s0 = r.first.sigma[i], s1 = r.final.sigma[i];
    const double moved = i == L::dbeta.idx ? r.final.calibration.install.beta_ax - s.prior.install.beta_ax
                                           : r.final.calibration.install.beta_ay - s.prior.install.beta_ay;
    std::printf("[measured] x-locked %s: sigma %.2f -> %.2f arcsec (ratio %.3f), estimate moved %.2f arcsec\n",
                L::state_names[static_cast<std::size_t>(i)].data(), s0 / units::kArcsecToRad, s1 / units::kArcsecToRad, s1 / s0, moved / units::kArcsecToRad);
    EXPECT_GT(s1 / s0, 0.3);
    EXPECT_LE(std::abs(moved), s1);
  }
}

// Target 5: convergence while the system runs.
TEST(Calibration, ConvergesWhileRunning) {
  const config::Scenario s = load_shipped("zhang2015");
  const rotation::Profile profile(s.sim.scheme, s.sim.duration_s);
  std::vector<double> flip_ends;
  for (const auto& m : profile.moves())
    if (m.axis == rotation::Axis::X) flip_ends.push_back(m.t_end());
  ASSERT_GE(flip_ends.size(), 2u);
  std::vector<std::pair<double, filter::Vector>> sigma_history;
  filter::Vector err_after_second = filter::Vector::Constant(std::numeric_limits<double>::quiet_NaN());
  const double t_check = flip_ends[1] + 1.0;
  const CalibrationRun r = run_calibration(s, [&](const FilterEpoch& e) {
    if (std::fmod(e.sample.t, 1.0) < 0.5 / s.sim.rate_hz) sigma_history.emplace_back(e.sample.t, e.filter.estimate().sigma);
    if (std::isnan(err_after_second[L::dbeta.idx]) && e.sample.t >= t_check)
      err_after_second = calibration_errors(e.filter.estimate(), s.sim.truth, e.truth);
  });
  std::printf("[measured] convergence (first time sigma < 3x final):");
  for (int i = L::kNav; i < L::kSize; ++i) {
    double t_conv = s.sim.duration_s;
    for (const auto& [t, sd] : sigma_history)
      if (sd[i] < 3.0 * r.final.sigma[i]) { t_conv = t; break; }
    std::printf(" %s %.0f s;", L::state_names[static_cast<std::size_t>(i)].data(), t_conv);
  }
  std::printf("\n[measured] dbeta error at %.0f s (after the second flip): %.3f %.3f arcsec\n", t_check,
              err_after_second[L::dbeta.idx] / units::kArcsecToRad, err_after_second[L::dbeta.idx + 1] / units::kArcsecToRad);
  EXPECT_LT(flip_ends[1], 25 * 60.0);
  for (int i = L::dbeta.idx; i < L::dbeta.end(); ++i) EXPECT_LE(std::abs(err_after_second[i]), 0.5 * units::kArcsecToRad);
}

// Target 6: paper Figs 12–13 — navigation re-run with the final calibration.
TEST(Calibration, FeedbackRemovesTheFluctuationAndTheStages) {
  const config::Scenario s = load_shipped("zhang2015");
  const CalibrationRun r = run_calibration(s);
  config::Scenario before = s, after = s;
  before.nav.initial = after.nav.initial = config::InitialConditions{};  // isolate the calibration
  after.prior = r.final.calibration;
  const VelocitySignatures vb = velocity_signatures(before), va = velocity_signatures(after);
  auto worst = [](const VelocitySignatures& v, double& fluct, double& stage) {
    fluct = stage = 0.0;
    for (const CruisePass& p : v.passes)
      if (p.z_down) fluct = std::max(fluct, p.amplitude());
    for (const Eigen::Vector3d& d : v.flip_steps) stage = std::max(stage, d.head<2>().norm());
  };
  double fb, sb, fa, sa;
  worst(vb, fb, sb);
  worst(va, fa, sa);
  std::printf("[measured] Z-down fluctuation amplitude %.2f -> %.3f mm/s (x%.0f); flip stage %.2f -> %.3f mm/s (x%.0f)\n",
              fb * 1e3, fa * 1e3, fb / fa, sb * 1e3, sa * 1e3, sb / sa);
  EXPECT_GE(fb / fa, 10.0);
  EXPECT_GE(sb / sa, 10.0);
}

// Target 7: the base moves at 2 cm/s for 3 s in the middle of the run.
TEST(Calibration, GateRejectsTheBumpAndTheTargetsStillHold) {
  config::Scenario s = load_shipped("zhang2015");
  const std::uint64_t baseline = run_calibration(s).stats.zupt_rejected;  // the gate's own false alarms
  s.sim.bump = models::BaseMotion{1800.0, 3.0, 0.5, 0.02, Eigen::Vector3d(1.0, 1.0, 0.0)};
  const CalibrationRun r = run_calibration(s);
  const filter::Vector err = report_and_check("bump", s, r, 3.0);
  const std::uint64_t by_bump = r.stats.zupt_rejected - baseline;
  std::printf("[measured] bump: %llu ZUPTs rejected by the gate (%llu without the bump)\n",
              static_cast<unsigned long long>(r.stats.zupt_rejected), static_cast<unsigned long long>(baseline));
  EXPECT_GT(by_bump, 20u);  // at 10 Hz, most of the 3 s
  EXPECT_LT(by_bump, 60u);
  expect_target_2(err, r.final.sigma);
}

// Target 8: bad input to the streaming API is refused and leaves the filter unchanged.
TEST(Calibration, BadSamplesAreRefusedWithoutSideEffects) {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.duration_s = 30.0;
  models::Simulator sim(s.sim);
  filter::CalibrationFilter f(s.filter, initial_state(s, sim), sim.initial_sample(), s.prior, s.sim.site.position);
  models::ImuSample sample;
  models::TruthState truth;
  for (int k = 0; k < 100 && sim.next(sample, truth); ++k) ASSERT_EQ(f.push(sample), filter::PushStatus::Ok);
  const filter::Matrix P = f.covariance();
  const nav::NavState x = f.nav_state();
  const filter::FilterStats st = f.stats();
  const std::vector<std::uint8_t> snapshot = f.save();
  auto unchanged = [&] {
    EXPECT_TRUE(f.covariance() == P);
    EXPECT_TRUE(f.nav_state().q_s_n.coeffs() == x.q_s_n.coeffs());
    EXPECT_TRUE(f.nav_state().v_n == x.v_n);
    EXPECT_EQ(f.nav_state().t, x.t);
    EXPECT_EQ(f.stats().samples, st.samples);
    EXPECT_TRUE(f.save() == snapshot);  // every member, bit for bit
  };
  models::ImuSample bad = sample;
  bad.t += 0.05;
  bad.dvel.y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(f.push(bad), filter::PushStatus::NonFiniteSample);
  EXPECT_EQ(f.refusal_message(filter::PushStatus::NonFiniteSample, bad),
            "calibration filter: sample at t = " + std::to_string(bad.t) + " has a non-finite value");
  unchanged();
  bad = sample;
  bad.t += 0.05;
  bad.enc_z = std::numeric_limits<double>::infinity();
  EXPECT_EQ(f.push(bad), filter::PushStatus::NonFiniteSample);
  unchanged();
  bad = sample;  // same time again
  EXPECT_EQ(f.push(bad), filter::PushStatus::TimeNotIncreasing);
  EXPECT_EQ(f.refusal_message(filter::PushStatus::TimeNotIncreasing, bad),
            "calibration filter: time does not increase (" + std::to_string(bad.t) + " after " +
                std::to_string(sample.t) + ")");
  unchanged();
  bad.t -= 0.05;  // backwards
  EXPECT_EQ(f.push(bad), filter::PushStatus::TimeNotIncreasing);
  unchanged();
  // the exception-raising wrapper for offline callers carries the same message
  EXPECT_THROW(filter::push_or_throw(f, bad), std::invalid_argument);
  unchanged();
  EXPECT_STREQ(filter::to_string(filter::PushStatus::TimeNotIncreasing), "time not increasing");
  // and it goes on normally afterwards
  ASSERT_TRUE(sim.next(sample, truth));
  EXPECT_EQ(f.push(sample), filter::PushStatus::Ok);
  EXPECT_EQ(f.stats().samples, st.samples + 1);
}

}  // namespace
}  // namespace rins::test
