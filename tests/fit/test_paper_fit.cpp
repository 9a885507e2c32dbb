// rins fit, the paper's batch calibration (filter/offline/paper_fit.hpp): Table 1 read back to the
// paper's Δβ, and recovery of a simulated truth — ideal sensors, the noisy shipped scenario, the
// prior bias calibrated with Z up or not.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <vector>

#include "filter/offline/paper_fit.hpp"
#include "support/run_support.hpp"
#include "models/units.hpp"

namespace rins::test {
namespace {

using filter::FitResult;


// ---- paper Table 1 ---------------------------------------------------------------------------

// Table 1's reading (filter/offline/paper_fit.hpp): A_x = 2Δβ_ax g/ω_r, B_x = −2Δβ_ay g/ω_r,
// A_y = −2Δβ_ay g/ω_r, B_y = −2Δβ_ax g/ω_r// (Δβ in the sign convention of Eq 8/9), averaging the x and y fits.
TEST(PaperTable1, GivesThePapersFinalDbeta) {
  const double w = 6.0 * units::kDegToRad, g = 9.8;
  filter::Eq21Dbeta mean;
  for (const filter::Eq21Coefficients& c : filter::paper_table1()) {
    const filter::Eq21Dbeta d = filter::dbeta_from_eq21(c, w, g);
    mean.ax_from_x += d.ax_from_x / 5.0;
    mean.ax_from_y += d.ax_from_y / 5.0;
    mean.ay_from_x += d.ay_from_x / 5.0;
    mean.ay_from_y += d.ay_from_y / 5.0;
    EXPECT_LT(d.ax(), 0.0);  // every test: Δβ_ax < 0, Δβ_ay > 0
    EXPECT_GT(d.ay(), 0.0);
  }
  std::printf(
      "[measured] Table 1 -> dbeta_ax %.2f arcsec (x fit %.2f, y fit %.2f), dbeta_ay %.2f arcsec "
      "(x fit %.2f, y fit %.2f); paper: -5.5 and 12.3\n",
      mean.ax() / units::kArcsecToRad, mean.ax_from_x / units::kArcsecToRad, mean.ax_from_y / units::kArcsecToRad, mean.ay() / units::kArcsecToRad,
      mean.ay_from_x / units::kArcsecToRad, mean.ay_from_y / units::kArcsecToRad);
  EXPECT_NEAR(mean.ax() / units::kArcsecToRad, -5.5, 0.05);
  EXPECT_NEAR(mean.ay() / units::kArcsecToRad, 12.3, 0.05);
  EXPECT_NEAR(mean.ax_from_x / units::kArcsecToRad, -5.27, 0.02);  // |Δβ_ax| 5.3–5.5″
  EXPECT_NEAR(mean.ay_from_x / units::kArcsecToRad, 12.56, 0.02);  // |Δβ_ay| 12.3–12.6″
  // Eq 21's relations as printed on the labelled columns disagree between the x and y fits:
  // A_y = −2Δβ_ax g/ω_r would make Δβ_ax = +12.1″ from the y fit against −5.3″ from the x fit
  const double ax_printed_y = -(-0.01098) * w / (2.0 * g) / units::kArcsecToRad;
  EXPECT_GT(std::abs(ax_printed_y - mean.ax_from_x / units::kArcsecToRad), 10.0);
  // the reading backwards: ∇' = [2Δβ_ax g, −2Δβ_ay g] gives Table 1's signs and magnitudes
  const Eigen::Vector2d nabla(2.0 * -5.5 * units::kArcsecToRad * g, -2.0 * 12.3 * units::kArcsecToRad * g);
  const filter::Eq21Coefficients c = filter::eq21_from_bias_step(nabla, nabla, w);
  std::printf("[measured] dbeta (-5.5, 12.3) arcsec in Table 1's form: A_x %.4f B_x %.4f A_y %.4f B_y %.4f m/s\n",
              c.A_x, c.B_x, c.A_y, c.B_y);
  EXPECT_NEAR(c.A_x, -0.0050, 1e-4);
  EXPECT_NEAR(c.B_x, -0.0112, 1e-4);
  EXPECT_NEAR(c.A_y, -0.0112, 1e-4);
  EXPECT_NEAR(c.B_y, 0.0050, 1e-4);
  const filter::Eq21Dbeta back = filter::dbeta_from_eq21(c, w, g);
  EXPECT_NEAR(back.ax() / units::kArcsecToRad, -5.5, 1e-9);
  EXPECT_NEAR(back.ay() / units::kArcsecToRad, 12.3, 1e-9);
}

// ---- the fit on simulated data ---------------------------------------------------------------

/// Free-inertial navigation of the scenario with its prior, fed to one fit per option set.
std::vector<FitResult> run_fits(const config::Scenario& s, const std::vector<filter::FitOptions>& options) {
  std::vector<std::unique_ptr<filter::PaperFit>> fits;
  for (const auto& o : options) fits.push_back(std::make_unique<filter::PaperFit>(o));
  models::Simulator sim(s.sim);
  nav::Navigator navigator(initial_state(s, sim), sim.initial_sample(), s.prior, s.nav.vertical);
  filter::FitFeed feed(s.sim.site.position);
  const filter::FitInput& first = feed.start(navigator, sim.initial_sample(), sim.initial_truth().v_n);
  for (auto& f : fits) f->push(first);
  models::ImuSample sample;
  models::TruthState truth;
  while (sim.next(sample, truth)) {
    navigator.push(sample);
    const filter::FitInput& in = feed.next(navigator, truth.v_n);
    for (auto& f : fits) f->push(in);
  }
  std::vector<FitResult> out;
  for (const auto& f : fits) out.push_back(f->solve());
  return out;
}

FitResult run_fit(const config::Scenario& s) { return run_fits(s, {filter::fit_options_for(s.sim.site)}).front(); }

/// Estimate − truth (truth − prior) and the stated σ: Δβ_ax, Δβ_ay [arcsec], the lever arms [mm].
struct Errors {
  Eigen::Matrix<double, 6, 1> error, sigma;
};

Errors errors(const FitResult& r, const config::Scenario& s) {
  const models::ImuParameters &t = s.sim.truth, &p = s.prior;
  Eigen::Matrix<double, 6, 1> truth;
  truth << (t.install.beta_ax - p.install.beta_ax) / units::kArcsecToRad, (t.install.beta_ay - p.install.beta_ay) / units::kArcsecToRad,
      (t.lever_arm[1] - p.lever_arm[1]).tail<2>() / units::kMmToM, (t.lever_arm[2] - p.lever_arm[2]).tail<2>() / units::kMmToM;
  Errors e;
  e.error << r.dbeta_ax / units::kArcsecToRad, r.dbeta_ay / units::kArcsecToRad, r.lever / units::kMmToM;
  e.error -= truth;
  e.sigma << r.sigma_dbeta_ax / units::kArcsecToRad, r.sigma_dbeta_ay / units::kArcsecToRad, r.sigma_lever() / units::kMmToM;
  return e;
}

Errors report(const char* what, const FitResult& r, const config::Scenario& s) {
  const Errors e = errors(r, s);
  std::printf(
      "[measured] %s: dbeta_ax error %+.3f (sigma %.3f), dbeta_ay error %+.3f (sigma %.3f) arcsec; lever arm "
      "errors y.y %+.3f (%.3f) y.z %+.3f (%.3f) z.y %+.3f (%.3f) z.z %+.3f (%.3f) mm; b_z %.2f +- %.2f ug\n",
      what, e.error[0], e.sigma[0], e.error[1], e.sigma[1], e.error[2], e.sigma[2], e.error[3], e.sigma[3], e.error[4],
      e.sigma[4], e.error[5], e.sigma[5], r.bias_z / units::kMicroGToMPerS2, r.sigma_bias_z / units::kMicroGToMPerS2);
  EXPECT_TRUE(r.dbeta_valid);
  EXPECT_TRUE(r.lever_valid);
  return e;
}

/// The shipped scenario's residuals (Δβ −5.5″/12.3″, lever arms of 18 and 25 mm) with ideal sensors;
/// the accelerometer bias 50 µg, uncompensated.
config::Scenario ideal_with_residuals() {
  config::Scenario s = load_shipped("zhang2015");
  const models::ImuParameters truth = s.sim.truth, prior = s.prior;
  make_ideal(s);
  s.sim.truth.install = truth.install;
  s.sim.truth.lever_arm = truth.lever_arm;
  s.sim.truth.accel_bias = truth.accel_bias;
  s.prior.install = prior.install;
  return s;
}

TEST(PaperFit, IdealSensorsRecoverTheTruth) {
  config::Scenario s = ideal_with_residuals();
  const FitResult r = run_fit(s);
  const Errors e = report("ideal sensors, 1 h", r, s);
  EXPECT_LT(e.error.head<2>().cwiseAbs().maxCoeff(), 0.02);       // arcsec
  for (int i : {2, 3, 5}) EXPECT_LT(std::abs(e.error[i]), 0.03);  // mm
  EXPECT_LT(std::abs(e.error[4]), 0.15);                          // r_z·e_y: barely in the horizontal velocity
  EXPECT_NEAR(r.bias_z / units::kMicroGToMPerS2, 50.0, 0.05);
  ASSERT_EQ(r.periods.size(), 6u);
  for (const auto& p : r.periods) {
    EXPECT_TRUE(p.fitted);
    EXPECT_EQ(p.z_down, p.index % 2 == 1);
  }

  // paper Figs 12–13: compensated with the fitted values, the fluctuation and the stages are gone
  s.prior = r.corrected(s.prior);
  const FitResult again = run_fit(s);
  std::printf("[measured] refit after compensation: dbeta %.4f %.4f arcsec, lever arms %.4f %.4f %.4f %.4f mm\n",
              again.dbeta_ax / units::kArcsecToRad, again.dbeta_ay / units::kArcsecToRad, again.lever[0] / units::kMmToM, again.lever[1] / units::kMmToM,
              again.lever[2] / units::kMmToM, again.lever[3] / units::kMmToM);
  EXPECT_LT(std::max(std::abs(again.dbeta_ax), std::abs(again.dbeta_ay)), 0.02 * units::kArcsecToRad);
  EXPECT_LT(again.lever.cwiseAbs().maxCoeff(), 0.15 * units::kMmToM);
}

TEST(PaperFit, ShippedScenarioWithinItsStatedSigma) {
  const config::Scenario s = load_shipped("zhang2015");
  const FitResult r = run_fit(s);
  const Errors e = report("zhang2015 seed 1", r, s);
  for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(e.error[i]), 3.0 * e.sigma[i]) << i;
  EXPECT_LT(e.error.head<2>().cwiseAbs().maxCoeff(), 0.3);  // arcsec
  EXPECT_LT(e.sigma.head<2>().maxCoeff(), 0.3);
  for (int i : {2, 3, 5}) EXPECT_LT(std::abs(e.error[i]), 0.5);  // mm
}

TEST(PaperFit, FiveSeedsOfTheShippedScenario) {
  config::Scenario s = load_shipped("zhang2015");
  Eigen::Matrix<double, 6, 1> sq = Eigen::Matrix<double, 6, 1>::Zero(), sq_norm = sq;
  constexpr int kSeeds = 5;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    s.sim.seed = static_cast<std::uint64_t>(seed);
    const Errors e = errors(run_fit(s), s);
    sq += e.error.cwiseAbs2() / kSeeds;
    sq_norm += e.error.cwiseQuotient(e.sigma).cwiseAbs2() / kSeeds;
  }
  const Eigen::Matrix<double, 6, 1> rms = sq.cwiseSqrt(), z = sq_norm.cwiseSqrt();
  std::printf(
      "[measured] zhang2015 over %d seeds, RMS error (RMS error/sigma): dbeta_ax %.3f (%.2f), dbeta_ay %.3f "
      "(%.2f) arcsec; lever arms y.y %.3f (%.2f), y.z %.3f (%.2f), z.y %.3f (%.2f), z.z %.3f (%.2f) mm\n",
      kSeeds, rms[0], z[0], rms[1], z[1], rms[2], z[2], rms[3], z[3], rms[4], z[4], rms[5], z[5]);
  EXPECT_LT(rms.head<2>().maxCoeff(), 0.25);
  EXPECT_LT(z.maxCoeff(), 2.0);
}

// Paper §3.1: the prior bias is the equivalent bias seen with Z up, so Z up is clean and Z down
// shows twice the error: Δβ from Z down alone and from the Z-up/Z-down difference agree. With the
// bias not calibrated (the shipped scenario's reading) only the difference is right.
TEST(PaperFit, BiasCalibratedWithZUpOrNot) {
  config::Scenario s = ideal_with_residuals();
  const double g = filter::fit_options_for(s.sim.site).g;
  filter::FitOptions difference = filter::fit_options_for(s.sim.site), z_down = difference;
  z_down.bias_calibrated_z_up = true;
  const models::InstallationAngles d{s.sim.truth.install.beta_ax - s.prior.install.beta_ax,
                                     s.sim.truth.install.beta_ay - s.prior.install.beta_ay};
  s.prior.accel_bias = s.sim.truth.accel_bias + Eigen::Vector3d(d.beta_ax * g, -d.beta_ay * g, 0.0);  // Eq 14
  const std::vector<FitResult> calibrated = run_fits(s, {difference, z_down});
  s.prior.accel_bias.setZero();
  const std::vector<FitResult> not_calibrated = run_fits(s, {difference, z_down});
  const auto error = [&](const FitResult& r) -> Eigen::Vector2d {
    return Eigen::Vector2d(r.dbeta_ax - d.beta_ax, r.dbeta_ay - d.beta_ay) / units::kArcsecToRad;
  };
  const Eigen::Vector2d c_diff = error(calibrated[0]), c_down = error(calibrated[1]);
  const Eigen::Vector2d n_diff = error(not_calibrated[0]), n_down = error(not_calibrated[1]);
  std::printf(
      "[measured] dbeta errors (arcsec), bias calibrated with Z up: difference %+.4f %+.4f, Z down alone %+.4f "
      "%+.4f; bias not calibrated: difference %+.4f %+.4f, Z down alone %+.3f %+.3f\n",
      c_diff.x(), c_diff.y(), c_down.x(), c_down.y(), n_diff.x(), n_diff.y(), n_down.x(), n_down.y());
  for (const Eigen::Vector2d* e : {&c_diff, &c_down, &n_diff}) EXPECT_LT(e->cwiseAbs().maxCoeff(), 0.02);
  EXPECT_GT(n_down.cwiseAbs().maxCoeff(), 1.0);  // that reading halves Δβ and adds Δ∇/2g (50 µg ≈ 2.6″)
  const filter::PeriodFit& up = calibrated[1].periods.front();
  EXPECT_LT(up.bias.norm(), 0.05 * units::kMicroGToMPerS2);  // Z up is clean when the bias was calibrated with Z up
}

TEST(PaperFit, RejectsBadInput) {
  const config::Scenario s = load_shipped("zhang2015");
  filter::PaperFit fit(filter::fit_options_for(s.sim.site));
  filter::FitInput in;
  in.t = 1.0;
  fit.push(in);
  EXPECT_THROW(fit.push(in), std::invalid_argument);  // time not increasing
  in.t = 2.0;
  in.dv_n.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(fit.push(in), std::invalid_argument);
  const FitResult r = fit.solve();
  EXPECT_FALSE(r.dbeta_valid);
  EXPECT_FALSE(r.lever_valid);
  filter::FitOptions bad = filter::fit_options_for(s.sim.site);
  bad.trend_order = -1;
  EXPECT_THROW(filter::PaperFit{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace rins::test
