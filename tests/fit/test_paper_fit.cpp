// rins fit, the paper's batch calibration (filter/offline/paper_fit.hpp): Table 1 read back to the
// paper's Δβ, and recovery of a simulated truth — ideal sensors, the noisy shipped scenario, the
// prior bias calibrated with Z up or not.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <limits>
#include <memory>
#include <random>
#include <tuple>
#include <vector>

#include "filter/offline/paper_fit.hpp"
#include "models/geodesy.hpp"
#include "rotation/kinematics.hpp"
#include "support/run_support.hpp"
#include "models/units.hpp"
#include "tools/offline.hpp"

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
  for (int i : {2, 3, 4, 5}) EXPECT_LT(std::abs(e.error[i]), 0.03);  // mm (r_z·e_y from the vertical stages)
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

// ---- any start: Z down at t0, FRD axes, any heading ---------------------------------------

// Physics of the vertical stage (DESIGN.md §3.3): the z accelerometer at r_z = (0, r, 0) sees
// e_z·(ω̇ × r_z + ω × (ω × r_z)) = ω̇_x r during a turn about X, so the free vertical velocity
// error steps by r ∫ (C_s^n)_Uz ω̇_x dt across the turn (≈ 2 ω_x c₀ r (1 − θ_a²/10) from rest to
// rest on a level base, c₀ = (C_s^n)_Uz before the turn, ω_x the signed cruise rate, θ_a the
// angle of the acceleration ramp), while the horizontal channel
// sees r ∫ (C_s^n)_Nz ω̇_x dt, whose two edges cancel. Noise-free, against the simulator.
TEST(PaperFit, VerticalStageOfTheZAccelerometerArmAlongY) {
  for (const double roll_deg : {0.0, 180.0}) {
    config::Scenario s = load_shipped("zhang2015");
    make_ideal(s);
    s.sim.site.roll_rad = roll_deg * units::kDegToRad;
    const double r = 12.0 * units::kMmToM;
    s.sim.truth.lever_arm[2] = Eigen::Vector3d(0.0, r, 0.0);
    s.sim.duration_s = 660.0;
    models::Simulator sim(s.sim);
    nav::Navigator navigator(initial_state(s, sim), sim.initial_sample(), s.prior, s.nav.vertical);
    filter::FitFeed feed(s.sim.site.position);
    feed.start(navigator, sim.initial_sample(), sim.initial_truth().v_n);
    std::vector<double> t, up, north, east;
    std::vector<bool> moving;
    models::ImuSample sample;
    models::TruthState truth;
    double theta_prev = sim.initial_sample().enc_x;
    while (sim.next(sample, truth)) {
      navigator.push(sample);
      const filter::FitInput& in = feed.next(navigator, truth.v_n);
      t.push_back(in.t);
      up.push_back(in.dv_up_free);
      east.push_back(in.dv_n.x());
      north.push_back(in.dv_n.y());
      moving.push_back(sample.enc_x != theta_prev);
      theta_prev = sample.enc_x;
    }
    const auto first = static_cast<std::size_t>(std::find(moving.begin(), moving.end(), true) - moving.begin());
    std::size_t last = first;
    while (last + 1 < moving.size() && moving[last + 1]) ++last;
    ASSERT_LT(last + 60, t.size());
    const std::size_t a = first - 40, b = last + 40;  // 2 s of rest either side
    // expected: r ∫ (C_s^n)_Uz ω̇_x dt from the true kinematics (midpoint rule, 1e-4 s)
    double expected = 0.0, expected_n = 0.0;
    constexpr double h = 1e-4;
    for (double tt = t[a] + 0.5 * h; tt < t[b]; tt += h) {
      const models::Simulator::Kinematics k = sim.kinematics(tt);
      expected += r * k.C_s_n(2, 2) * k.gimbal.accel_x * h;
      expected_n += r * k.C_s_n(1, 2) * k.gimbal.accel_x * h;
    }
    const double w = 30.0 * units::kDegToRad, alpha = 30.0 * units::kDegToRad, theta_a = w * w / (2.0 * alpha);
    const double closed = 2.0 * w * r * (1.0 - theta_a * theta_a / 10.0) * (roll_deg == 0.0 ? 1.0 : -1.0);
    const double dv_up = up[b] - up[a], dv_h = std::hypot(north[b] - north[a], east[b] - east[a]);
    std::printf(
        "[measured] site roll %.0f deg, r_z.e_y = 12 mm, first X turn: vertical stage %+.4f mm/s, expected "
        "r*int(C_Uz dw_x) %+.4f, closed form 2 w r (1 - th_a^2/10) %+.4f; horizontal stage %.4f mm/s (expected N "
        "%+.4f)\n",
        roll_deg, dv_up * 1e3, expected * 1e3, closed * 1e3, dv_h * 1e3, expected_n * 1e3);
    EXPECT_NEAR(dv_up, expected, 2e-3 * std::abs(expected));
    EXPECT_NEAR(closed, expected, 1e-3 * std::abs(expected));
    EXPECT_LT(dv_h, 0.05 * std::abs(dv_up));  // the horizontal channel barely sees it
  }
}

/// A z-down start: the shipped scenario on a base with roll 180° (Z down at θx = 0); heading 90°
/// makes the IMU axes FRD (x north = forward, y east = right, z down).
config::Scenario z_down_start(double heading_deg) {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.site.roll_rad = 180.0 * units::kDegToRad;
  s.sim.site.heading_rad = heading_deg * units::kDegToRad;
  return s;
}

const filter::CalibrationRow& row(const std::vector<filter::CalibrationRow>& table, const std::string& name) {
  const auto it = std::find_if(table.begin(), table.end(), [&](const auto& r) { return r.name == name; });
  if (it == table.end()) throw std::runtime_error("no row " + name);
  return *it;
}

// rins fit's path (fit_source) on a z-down FRD start and a z-down start at another heading: the
// periods are classified from the data, every estimate (the z accelerometer bias +50 µg included)
// within 3σ of the truth, with the right sign.
TEST(PaperFit, ZDownFrdStartGivesTheRightSigns) {
  for (const double heading : {90.0, 37.0}) {
    const config::Scenario s = z_down_start(heading);
    tools::SampleSource src;
    src.simulation = s.sim;
    const tools::FitRun run = tools::fit_source(s, src, filter::fit_options_for(s.sim.site));
    ASSERT_FALSE(run.result.periods.empty());
    EXPECT_TRUE(run.result.periods.front().z_down);
    for (const auto& p : run.result.periods) EXPECT_EQ(p.z_down, p.index % 2 == 0);
    char what[64];
    std::snprintf(what, sizeof what, "z-down start, heading %.0f deg", heading);
    report(what, run.result, s);
    for (const auto& r : run.table) {
      if (!r.truth || r.angle || r.name.rfind("R_a", 0) == 0) continue;
      std::printf("[measured]   %-14s %+9.3f truth %+9.3f 3sigma %.3f %s\n", r.name.c_str(), r.estimate, *r.truth,
                  3.0 * r.sigma, r.unit.c_str());
      EXPECT_LT(std::abs(r.estimate - *r.truth), 3.0 * r.sigma) << what << ' ' << r.name;
    }
    const filter::CalibrationRow& bz = row(run.table, "accel_bias_z");
    EXPECT_GT(bz.estimate, 0.0);
    EXPECT_NEAR(bz.estimate, 50.0, 5.0);
  }
}

// An FRD log converted to FLU axes (s' = R_x(180°) s: y and z of the increments negated, the
// inner encoder angle negated, the base then heading −90°, roll 0): the same fit, every lever-arm
// component and b_z with the opposite sign (installation residuals left out: their convention
// follows the axes too).
TEST(PaperFit, FrdLogConvertedToFluAxesGivesTheSameFit) {
  config::Scenario frd = z_down_start(90.0);
  frd.sim.duration_s = 2500.0;
  frd.prior.install = frd.sim.truth.install = models::InstallationAngles{};
  config::Scenario flu = frd;
  flu.sim.site.roll_rad = 0.0;
  flu.sim.site.heading_rad = -90.0 * units::kDegToRad;
  const auto convert = [](models::ImuSample x) {
    x.dtheta.tail<2>() *= -1.0;
    x.dvel.tail<2>() *= -1.0;
    x.enc_z = -x.enc_z;
    return x;
  };
  models::Simulator sim(frd.sim);
  const models::ImuSample first = convert(sim.initial_sample());
  nav::Navigator nav_frd(tools::initial_nav_state(frd, sim.initial_sample()), sim.initial_sample(), frd.prior,
                         frd.nav.vertical);
  nav::Navigator nav_flu(tools::initial_nav_state(flu, first), first, flu.prior, flu.nav.vertical);
  filter::PaperFit fit_frd(filter::fit_options_for(frd.sim.site)), fit_flu(filter::fit_options_for(flu.sim.site));
  filter::FitFeed feed_frd(frd.sim.site.position), feed_flu(flu.sim.site.position);
  fit_frd.push(feed_frd.start(nav_frd, sim.initial_sample(), sim.initial_truth().v_n));
  fit_flu.push(feed_flu.start(nav_flu, first, sim.initial_truth().v_n));
  models::ImuSample sample;
  models::TruthState truth;
  while (sim.next(sample, truth)) {
    nav_frd.push(sample);
    nav_flu.push(convert(sample));
    fit_frd.push(feed_frd.next(nav_frd, truth.v_n));
    fit_flu.push(feed_flu.next(nav_flu, truth.v_n));
  }
  const FitResult a = fit_frd.solve(), b = fit_flu.solve();
  ASSERT_TRUE(a.lever_valid && b.lever_valid);
  EXPECT_TRUE(a.periods.front().z_down);
  EXPECT_FALSE(b.periods.front().z_down);
  std::printf("[measured] FRD log: b_z %+.2f ug, lever arms %+.3f %+.3f %+.3f %+.3f mm; as FLU: b_z %+.2f ug, %+.3f "
              "%+.3f %+.3f %+.3f mm\n",
              a.bias_z / units::kMicroGToMPerS2, a.lever[0] / units::kMmToM, a.lever[1] / units::kMmToM,
              a.lever[2] / units::kMmToM, a.lever[3] / units::kMmToM, b.bias_z / units::kMicroGToMPerS2,
              b.lever[0] / units::kMmToM, b.lever[1] / units::kMmToM, b.lever[2] / units::kMmToM,
              b.lever[3] / units::kMmToM);
  EXPECT_NEAR(a.bias_z, -b.bias_z, 0.5 * units::kMicroGToMPerS2);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(a.lever[i], -b.lever[i], 0.05 * units::kMmToM) << i;
}

// fit_source checks the IMU axes against the site attitude: an FRD (z-down) log read with a
// level site is bad input, named as such, before any fitting.
TEST(PaperFit, FitSourceRefusesAxesThatDisagreeWithTheSite) {
  const config::Scenario frd = z_down_start(90.0);
  config::Scenario level = frd;
  level.sim.site.roll_rad = 0.0;
  tools::SampleSource src;
  src.simulation = frd.sim;
  try {
    (void)tools::fit_source(level, src, filter::fit_options_for(level.sim.site));
    ADD_FAILURE() << "no error";
  } catch (const tools::InputError& e) {
    std::printf("[measured] %s\n", e.what());
    EXPECT_NE(std::string(e.what()).find("points down"), std::string::npos);
  }
  EXPECT_NO_THROW((void)tools::fit_source(frd, [&] {
    tools::SampleSource short_src = src;
    short_src.simulation.duration_s = 30.0;
    return short_src;
  }(), filter::fit_options_for(frd.sim.site)));
}

// r_z·e_y from the vertical stages over 20 seeds of the shipped scenario: within 1 mm, and the
// stated σ honest (|error| < 3σ in at least 19 of 20).
TEST(PaperFit, LeverZYOverTwentySeeds) {
  config::Scenario s = load_shipped("zhang2015");
  constexpr int kSeeds = 20;
  int inside = 0;
  double sq = 0.0, sigma_sum = 0.0, worst = 0.0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    s.sim.seed = static_cast<std::uint64_t>(seed);
    const Errors e = errors(run_fit(s), s);
    sq += e.error[4] * e.error[4] / kSeeds;
    sigma_sum += e.sigma[4] / kSeeds;
    worst = std::max(worst, std::abs(e.error[4]));
    inside += std::abs(e.error[4]) < 3.0 * e.sigma[4] ? 1 : 0;
    EXPECT_LT(std::abs(e.error[4]), 1.0) << "seed " << seed;
  }
  std::printf("[measured] zhang2015 lever_z_y over %d seeds: RMS error %.3f mm, worst %.3f mm, mean sigma %.3f mm, "
              "|error| < 3 sigma in %d/%d\n",
              kSeeds, std::sqrt(sq), worst, sigma_sum, inside, kSeeds);
  EXPECT_GE(inside, 19);
}

// ---- a period's fit against the direct least squares -------------------------------------------

// What the fit keeps of a period (its Gram matrices packed, the per-turn score sums reduced to
// fixed-size sums when it closes, the vertical fit reduced to its slope) against the direct
// computation from the samples: the regression v_k = b_x J_kx + b_y J_ky + cubic trend with
// J = C_b^n R_x(θx) ∫ R_z(ω t) dt e_{x,y} in closed form (constant Z rate: sin and cos over ω),
// solved by QR on the design matrix, and the sandwich covariance A⁻¹(Σ_b s_b s_bᵀ)A⁻¹ nb/(nb − 1)
// with the scores s_b = Σ x_i r_i over each full Z turn. Two Z-up periods split by a small X step
// (the first closes at the step, the second is open at solve()); the X step's stage has no Z-down
// period beside it, so no lever arms are fitted and the period fits hold them at zero, as here.
TEST(PaperFit, PeriodFitMatchesDirectLeastSquares) {
  models::Site site;
  site.position.lat_rad = 0.6;
  site.heading_rad = 0.5;
  const filter::FitOptions o = filter::fit_options_for(site);
  ASSERT_EQ(o.trend_order, 3);
  const Eigen::Matrix3d C_b_n = models::C_b_to_n(site);
  constexpr double dt = 0.05, kTwoPi = 2.0 * 3.14159265358979323846;
  const double omega = kTwoPi / (1200.5 * dt);  // turn boundaries halfway between samples
  constexpr int kSamples = 8000;                // per period: 400 s, 6.7 turns (7 blocks)
  constexpr double kStepX = 1e-3;               // the X step between the periods, rad
  struct Truth {
    Eigen::Vector2d bias;
    Eigen::Vector4d trend_e, trend_n;  // m/s, m/s², ... in (t − t_start)
    double slope_up;
  };
  const std::array<Truth, 2> truth{{{{5e-4, -3e-4}, {0.01, 2e-4, -1e-6, 2e-9}, {-0.02, -1e-4, 2e-6, -1e-9}, 3e-4},
                                    {{4e-4, -2e-4}, {0.03, -1e-4, 1e-6, 1e-9}, {0.01, 3e-4, -1e-6, 3e-9}, -2e-4}}};
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 2e-3);
  // the samples of each period (first and last included), as pushed
  struct Sample {
    double t;
    Eigen::Vector3d v;  // E, N, free vertical
  };
  std::array<std::vector<Sample>, 2> samples;
  std::array<double, 2> theta_x{0.0, kStepX}, t_start{0.0, (kSamples + 1) * dt};
  const auto J = [&](int p, double t) {  // columns J_x, J_y (ENU rows) from the period's start
    const double a = omega * t_start[p], b = omega * t;
    const Eigen::Vector3d ix((std::sin(b) - std::sin(a)) / omega, (std::cos(a) - std::cos(b)) / omega, 0.0);
    const Eigen::Vector3d iy((std::cos(b) - std::cos(a)) / omega, (std::sin(b) - std::sin(a)) / omega, 0.0);
    Eigen::Matrix<double, 3, 2> m;
    m << ix, iy;  // ∫ R_z(ω t) e_x dt, ∫ R_z(ω t) e_y dt
    return Eigen::Matrix<double, 3, 2>(C_b_n * rotation::rot_x(theta_x[p]) * m);
  };
  filter::PaperFit fit(o);
  const auto push = [&](double t, double tx, const Eigen::Vector3d& v) {
    filter::FitInput in;
    in.t = t;
    in.dv_n << v.head<2>(), 0.0;
    in.dv_up_free = v.z();
    in.gimbal.theta_x = tx;
    in.gimbal.theta_z = omega * t;
    in.gimbal.rate_z = omega;
    fit.push(in);
  };
  for (int p = 0; p < 2; ++p) {
    const Truth& tr = truth[static_cast<std::size_t>(p)];
    for (int i = 0; i <= kSamples; ++i) {
      const double t = t_start[p] + i * dt, s = t - t_start[p];
      const Eigen::Vector2d poly(tr.trend_e.dot(Eigen::Vector4d(1, s, s * s, s * s * s)),
                                 tr.trend_n.dot(Eigen::Vector4d(1, s, s * s, s * s * s)));
      const Eigen::Vector2d v = (J(p, t) * tr.bias).head<2>() + poly + Eigen::Vector2d(noise(rng), noise(rng));
      const Sample smp{t, Eigen::Vector3d(v.x(), v.y(), tr.slope_up * s + noise(rng))};
      samples[static_cast<std::size_t>(p)].push_back(smp);
      push(t, theta_x[p], smp.v);
    }
  }
  const FitResult r = fit.solve();
  ASSERT_EQ(r.periods.size(), 2u);
  ASSERT_EQ(r.stages.size(), 1u);
  EXPECT_FALSE(r.stages[0].used);
  EXPECT_FALSE(r.lever_valid);
  const auto rel = [](double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); };
  constexpr double kTol = 1e-6;  // rounding: normal equations vs QR, Simpson vs the closed-form integrals
  double worst = 0.0;
  for (int p = 0; p < 2; ++p) {
    const std::vector<Sample>& ss = samples[static_cast<std::size_t>(p)];
    const filter::PeriodFit& pf = r.periods[static_cast<std::size_t>(p)];
    ASSERT_TRUE(pf.fitted);
    ASSERT_EQ(pf.samples, ss.size());
    EXPECT_DOUBLE_EQ(pf.t_start, ss.front().t);
    const auto n = static_cast<Eigen::Index>(ss.size());
    Eigen::VectorXi block(n);
    for (Eigen::Index i = 0; i < n; ++i)
      block[i] = static_cast<int>(std::floor((ss[static_cast<std::size_t>(i)].t - t_start[p]) * omega / kTwoPi));
    const int nb = block.maxCoeff() + 1;
    ASSERT_EQ(nb, 7);
    // the local least squares of y on X and its sandwich covariance
    const auto direct = [&](const Eigen::MatrixXd& X, const Eigen::VectorXd& y) {
      const Eigen::VectorXd c = X.colPivHouseholderQr().solve(y);
      const Eigen::VectorXd res = y - X * c;
      const Eigen::MatrixXd Ainv = (X.transpose() * X).inverse();
      Eigen::MatrixXd S = Eigen::MatrixXd::Zero(X.cols(), nb);
      for (Eigen::Index i = 0; i < n; ++i) S.col(block[i]) += X.row(i).transpose() * res[i];
      const Eigen::MatrixXd cov = nb / (nb - 1.0) * Ainv * (S * S.transpose()) * Ainv;
      return std::tuple(c, cov, std::sqrt(res.squaredNorm() / static_cast<double>(n)));
    };
    const double inflation2 = r.period_inflation * r.period_inflation;
    for (int k = 0; k < 2; ++k) {
      Eigen::MatrixXd X(n, 6);
      Eigen::VectorXd y(n);
      for (Eigen::Index i = 0; i < n; ++i) {
        const Sample& s = ss[static_cast<std::size_t>(i)];
        const double tau = (s.t - t_start[p]) / 100.0;
        X.row(i) << 1.0, tau, tau * tau, tau * tau * tau, J(p, s.t).row(k);
        y[i] = s.v[k] - ss.front().v[k];
      }
      const auto [c, cov, rms] = direct(X, y);
      const filter::AxisFit& a = k == 0 ? pf.east : pf.north;
      const double got[] = {a.bias.x(), a.bias.y(), a.bias_cov(0, 0) / inflation2, a.bias_cov(0, 1) / inflation2,
                            a.bias_cov(1, 1) / inflation2, a.trend[0], a.trend[1], a.rms};
      const double want[] = {c[4], c[5], cov(4, 4), cov(4, 5), cov(5, 5), c[0] + ss.front().v[k], c[1] / 100.0, rms};
      for (std::size_t j = 0; j < std::size(got); ++j) {
        EXPECT_LT(rel(got[j], want[j]), kTol) << "period " << p << " axis " << k << " value " << j << ": " << got[j]
                                              << " vs " << want[j];
        worst = std::max(worst, rel(got[j], want[j]));
      }
      // and the fit finds the truth within its σ
      for (int j = 0; j < 2; ++j)
        EXPECT_LT(std::abs(c[4 + j] - truth[static_cast<std::size_t>(p)].bias[j]), 4.0 * std::sqrt(cov(4 + j, 4 + j)));
    }
    Eigen::MatrixXd X(n, 2);
    Eigen::VectorXd y(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      X.row(i) << 1.0, (ss[static_cast<std::size_t>(i)].t - t_start[p]) / 100.0;
      y[i] = ss[static_cast<std::size_t>(i)].v.z() - ss.front().v.z();
    }
    const auto [c, cov, rms] = direct(X, y);
    ASSERT_TRUE(pf.has_vertical);
    EXPECT_LT(rel(pf.slope_up, c[1] / 100.0), kTol);
    EXPECT_LT(rel(pf.var_slope_up, cov(1, 1) / 1e4), kTol);
    worst = std::max({worst, rel(pf.slope_up, c[1] / 100.0), rel(pf.var_slope_up, cov(1, 1) / 1e4)});
  }
  std::printf("[measured] period fit against the direct least squares: worst relative difference %.2e\n", worst);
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
