// Alignment of a base whose attitude is not known (filter/alignment.hpp): coarse TRIAD then the
// fine ZUPT/gyrocompassing filter, on static and rotating simulated logs with tilts of ±2°, any
// heading and several latitudes; then the calibration that continues from it.
//
// The bounds come from the physics, not from the code:
// - tilt: at rest a horizontal accelerometer error δf (bias, installation residual) and a tilt are
//   one and the same to the accelerometers (φ_N g = δf_E, φ_E g = −δf_N). A static log can only
//   give the "apparent" attitude, the truth tilted by δf/g; 50 µg is 10″. When the IMU turns about
//   its z axis, δf^s turns in n and separates from the tilt: the true tilt is the target.
// - heading (gyrocompassing): φ̇_E = −Ω cos φ · φ_U + Ω sin φ · φ_N − ε_E, so an east drift ε_E and
//   an error δφ_N of the tilt give ψ = ε_E/(Ω cos φ) − δφ_N tan φ, and the noise over the fine
//   window T: angle random walk N_g, σ = N_g/(Ω cos φ √T), and the accelerometers' VRW N_a, which
//   measure φ_E through δv̇_N = g φ_E: the slope of φ_E from white noise of density N_a/g over T,
//   σ = √12 N_a/(g T^1.5 Ω cos φ). The test allows |ε_E|/(Ω cos φ) + |δφ_N| tan φ + 3σ.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "filter/alignment.hpp"
#include "filter/engine.hpp"
#include "models/imu_model.hpp"
#include "models/units.hpp"
#include "support/run_support.hpp"

namespace rins::test {
namespace {

using units::kArcsecToRad;
using units::kDegToRad;

struct Case {
  double lat_deg, heading_deg, pitch_deg, roll_deg;
};

struct AlignRun {
  filter::AlignPhase phase = filter::AlignPhase::Coarse;
  filter::AlignFailure failure = filter::AlignFailure::None;
  filter::AlignmentResult result;
  models::TruthState truth;  ///< at the end of the window
};

config::Scenario scenario_for(const Case& c, bool rotating, double duration_s) {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.duration_s = duration_s;
  s.sim.site.position.lat_rad = c.lat_deg * kDegToRad;
  s.sim.site.heading_rad = c.heading_deg * kDegToRad;
  s.sim.site.pitch_rad = c.pitch_deg * kDegToRad;
  s.sim.site.roll_rad = c.roll_deg * kDegToRad;
  if (!rotating) s.sim.scheme.segments.clear();
  return s;
}

filter::AlignmentConfig window(double S) {
  filter::AlignmentConfig a;
  a.window_s = S;
  return a;
}

AlignRun align(const config::Scenario& s, const filter::AlignmentConfig& a) {
  models::Simulator sim(s.sim);
  filter::Aligner aligner(s.filter, s.prior, s.sim.site.position, a, sim.initial_sample());
  AlignRun run;
  models::ImuSample sample;
  models::TruthState truth;
  while (sim.next(sample, truth)) {
    EXPECT_TRUE(filter::consumed(aligner.push(sample)));
    if (aligner.phase() == filter::AlignPhase::Done || aligner.phase() == filter::AlignPhase::Failed) break;
  }
  run.phase = aligner.phase();
  run.failure = aligner.failure();
  run.result = aligner.result();
  run.truth = truth;
  return run;
}

/// The specific-force error at rest of a compensation `comp` against the truth, in n: the
/// accelerometer model of models/imu_model.hpp (truth installation, bias) compensated with comp's
/// installation and bias.
Eigen::Vector3d specific_force_error_n(const config::Scenario& s, const models::TruthState& t,
                                       const models::ImuParameters& comp) {
  const Eigen::Matrix3d C_s_n = t.q_s_n.toRotationMatrix();
  const Eigen::Vector3d f_s = -C_s_n.transpose() * models::earth::gravity_n(t.position.lat_rad, t.position.height_m);
  const Eigen::Matrix3d C_s_a_true = models::installation_matrix(t.install);
  models::ImuParameters truth = s.sim.truth;
  truth.install = t.install;
  truth.lever_arm = t.lever_arm;
  Eigen::Vector3d measured;
  for (int i = 0; i < 3; ++i)
    measured[i] = models::accelerometer_output(truth, C_s_a_true, i, f_s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()) +
                  t.accel_bias_s[i];
  const Eigen::Vector3d compensated = models::installation_matrix(comp.install).inverse() * (measured - comp.accel_bias);
  return C_s_n * (compensated - f_s);
}

struct Errors {
  double heading, pitch, roll;       // aligned − reference, rad
  Eigen::Vector3d phi;               // φ against the true attitude (ENU), rad
};

Errors errors_against(const filter::AlignmentResult& r, const Eigen::Matrix3d& C_ref) {
  const nav::BaseAngles ref = nav::base_angles(C_ref);
  Errors e;
  e.heading = std::remainder(r.angles.heading_rad - ref.heading_rad, 2 * std::numbers::pi);
  e.pitch = r.angles.pitch_rad - ref.pitch_rad;
  e.roll = std::remainder(r.angles.roll_rad - ref.roll_rad, 2 * std::numbers::pi);
  e.phi = nav::attitude_error(Eigen::Quaterniond(r.C_b_n), Eigen::Quaterniond(C_ref));
  return e;
}

/// The gyrocompassing noise term over a fine window T (see the head of the file), rad.
double heading_noise_sigma(const config::Scenario& s, double T) {
  const double w = models::earth::rate() * std::cos(s.sim.site.position.lat_rad);
  const double g = models::earth::gravity_n(s.sim.site.position.lat_rad, 0.0).norm();
  const double arw = s.sim.noise.gyro_arw / (w * std::sqrt(T));
  const double vrw = std::sqrt(12.0) * s.sim.noise.accel_vrw / (g * std::pow(T, 1.5) * w);
  return std::hypot(arw, vrw);
}

void check_case(const Case& c, bool rotating, int seed) {
  const double S = 120.0;
  config::Scenario s = scenario_for(c, rotating, S + 5.0);
  s.sim.seed = static_cast<std::uint64_t>(seed);
  const AlignRun run = align(s, window(S));
  ASSERT_EQ(run.phase, filter::AlignPhase::Done) << filter::to_string(run.failure);
  const filter::AlignmentResult& r = run.result;
  const Eigen::Matrix3d C_true = models::C_b_to_n(s.sim.site);
  const double lat = s.sim.site.position.lat_rad, w = models::earth::rate() * std::cos(lat);
  const Eigen::Matrix3d C_s_n = run.truth.q_s_n.toRotationMatrix();
  const Eigen::Vector3d eps_n = C_s_n * (run.truth.gyro_bias_s - s.prior.gyro_bias);
  // the reference of the tilt: the true attitude (rotating) or, static, the apparent one under the
  // compensation handed on with the attitude (see the head of the file)
  const Eigen::Vector3d df = specific_force_error_n(s, run.truth, r.calibration);
  const double g = models::earth::gravity_n(lat, 0.0).norm();
  const Eigen::Vector3d phi_apparent(-df.y() / g, df.x() / g, 0.0);
  const Eigen::Matrix3d C_ref =
      rotating ? C_true : nav::perturb_attitude(Eigen::Quaterniond(C_true), phi_apparent).toRotationMatrix();
  const Errors e = errors_against(r, C_ref);
  const Errors t = errors_against(r, C_true);
  const double T_fine = r.t_end - r.t_coarse;
  // static: the east drift as it is; rotating: the horizontal drift turns in n, at most its size
  const double eps_e = rotating ? eps_n.head<2>().norm() : std::abs(eps_n.x());
  const double dphi_n = rotating ? 0.0 : std::abs(phi_apparent.y());
  const double bound = eps_e / w + dphi_n * std::abs(std::tan(lat)) + 3.0 * heading_noise_sigma(s, T_fine);
  std::printf("[measured] %s lat %6.2f hdg %6.1f p %5.1f r %5.1f: heading err %8.2f arcsec (sigma %7.2f, bound %7.2f); "
              "pitch err %6.3f (sigma %5.3f) roll err %6.3f (sigma %5.3f) arcsec vs %s; vs truth p %6.3f r %6.3f; "
              "coarse sigma %.0f %.0f arcsec\n",
              rotating ? "rotating" : "static  ", c.lat_deg, c.heading_deg, c.pitch_deg, c.roll_deg, e.heading / kArcsecToRad,
              r.angles_sigma[0] / kArcsecToRad, bound / kArcsecToRad, e.pitch / kArcsecToRad,
              r.angles_sigma[1] / kArcsecToRad, e.roll / kArcsecToRad, r.angles_sigma[2] / kArcsecToRad,
              rotating ? "truth" : "apparent", t.pitch / kArcsecToRad, t.roll / kArcsecToRad,
              r.coarse_sigma[0] / kArcsecToRad, r.coarse_sigma[2] / kArcsecToRad);
  EXPECT_LE(std::abs(e.pitch), 2.0 * kArcsecToRad);
  EXPECT_LE(std::abs(e.roll), 2.0 * kArcsecToRad);
  EXPECT_LE(std::abs(e.heading), bound);
  // the covariance handed on is honest: the error against the truth within 3σ of it
  const Eigen::Vector3d sd = r.P_phi.diagonal().cwiseSqrt();
  for (int k = 0; k < 3; ++k) EXPECT_LE(std::abs(t.phi[k]), 3.0 * sd[k]) << "phi " << k;
}

const Case kCases[] = {
    {39.98, 0.4, 2.0, -2.0}, {-33.9, 89.6, -2.0, 2.0}, {60.0, 180.3, 2.0, 2.0},
    {0.5, 270.2, -2.0, -2.0}, {45.0, 359.7, 1.3, -0.7}, {-60.0, 137.0, -2.0, 1.0},
};

TEST(Alignment, StaticLogGivesTheApparentTiltAndTheGyrocompassHeading) {
  int seed = 1;
  for (const Case& c : kCases) check_case(c, /*rotating=*/false, seed++);
}

TEST(Alignment, RotatingLogGivesTheTrueTiltAndTheGyrocompassHeading) {
  int seed = 11;
  for (const Case& c : kCases) check_case(c, /*rotating=*/true, seed++);
}

TEST(Alignment, BaseAnglesInvertTheSiteConvention) {
  for (const Case& c : kCases) {
    models::Site site;
    site.heading_rad = c.heading_deg * kDegToRad;
    site.pitch_rad = c.pitch_deg * kDegToRad;
    site.roll_rad = c.roll_deg * kDegToRad;
    const nav::BaseAngles a = nav::base_angles(models::C_b_to_n(site));
    EXPECT_NEAR(std::remainder(a.heading_rad - site.heading_rad, 2 * std::numbers::pi), 0.0, 1e-12);
    EXPECT_NEAR(a.pitch_rad, site.pitch_rad, 1e-12);
    EXPECT_NEAR(a.roll_rad, site.roll_rad, 1e-12);
  }
}

TEST(Alignment, CoarseAlignmentOfIdealSensorsIsExact) {
  // noise-free, error-free sensors: TRIAD of the exact f^b and ω_ie^b gives C_b^n to round-off
  for (const bool rotating : {false, true}) {
    config::Scenario s = scenario_for({39.98, 123.0, 2.0, -2.0}, rotating, 60.0);
    make_ideal(s);
    models::Simulator sim(s.sim);
    nav::CoarseAlignment coarse(s.prior, sim.initial_sample());
    models::ImuSample sample;
    models::TruthState truth;
    while (sim.next(sample, truth)) coarse.push(sample);
    const Eigen::Vector3d phi = nav::attitude_error(Eigen::Quaterniond(coarse.C_b_n(s.sim.site.position.lat_rad, s.sim.site.position.height_m)),
                                                    Eigen::Quaterniond(models::C_b_to_n(s.sim.site)));
    std::printf("[measured] coarse, ideal sensors, %s: phi %.3g %.3g %.3g arcsec\n", rotating ? "rotating" : "static",
                phi.x() / kArcsecToRad, phi.y() / kArcsecToRad, phi.z() / kArcsecToRad);
    EXPECT_LE(phi.head<2>().norm(), 0.01 * kArcsecToRad);
    EXPECT_LE(std::abs(phi.z()), 1.0 * kArcsecToRad);
  }
}

TEST(Alignment, MovingBaseIsRefused) {
  config::Scenario s = scenario_for({39.98, 30.0, 2.0, -2.0}, true, 130.0);
  s.sim.bump.start_s = 10.0;  // during the coarse part
  s.sim.bump.duration_s = 2.0;
  s.sim.bump.speed_m_s = 0.05;
  AlignRun run = align(s, window(120.0));
  EXPECT_EQ(run.phase, filter::AlignPhase::Failed);
  EXPECT_EQ(run.failure, filter::AlignFailure::Moving);
  s.sim.bump.start_s = 80.0;  // during the fine part
  run = align(s, window(120.0));
  EXPECT_EQ(run.phase, filter::AlignPhase::Failed);
  EXPECT_EQ(run.failure, filter::AlignFailure::ZuptsRejected);
}

TEST(Alignment, ImpossibleConfigurationsAreRefused) {
  const config::Scenario s = scenario_for({39.98, 0.0, 0.0, 0.0}, false, 10.0);
  models::Simulator sim(s.sim);
  for (const double S : {0.0, -1.0, std::nan("")})
    EXPECT_THROW(filter::Aligner(s.filter, s.prior, s.sim.site.position, window(S), sim.initial_sample()),
                 std::invalid_argument);
  models::Geodetic pole = s.sim.site.position;
  pole.lat_rad = 89.0 * kDegToRad;
  EXPECT_THROW(filter::Aligner(s.filter, s.prior, pole, window(60.0), sim.initial_sample()), std::invalid_argument);
}


// The host API: an Engine continues the aligner's filter; its attitude error stays inside the
// covariance it was handed, and an engine not aligned yet is refused.
TEST(Alignment, EngineContinuesFromTheAlignment) {
  config::Scenario s = scenario_for({39.98, 211.0, -2.0, 2.0}, true, 300.0);
  filter::EngineConfig cfg;
  cfg.filter = s.filter;
  cfg.prior = s.prior;
  cfg.site.position = s.sim.site.position;  // the attitude is not known
  models::Simulator sim(s.sim);
  filter::Aligner aligner(cfg.filter, cfg.prior, cfg.site.position, window(120.0), sim.initial_sample());
  EXPECT_THROW(filter::Engine(cfg, filter::Aligner(aligner)), std::invalid_argument);  // not done yet
  models::ImuSample sample;
  models::TruthState truth;
  while (!aligner.done() && sim.next(sample, truth)) ASSERT_TRUE(filter::consumed(aligner.push(sample)));
  ASSERT_TRUE(aligner.done());
  filter::EngineConfig other = cfg;
  other.filter.zupt_sigma_m_s *= 2.0;
  EXPECT_THROW(filter::Engine(other, filter::Aligner(aligner)), std::invalid_argument);
  filter::Engine engine(cfg, std::move(aligner));
  while (sim.next(sample, truth)) ASSERT_EQ(engine.push(sample), filter::PushStatus::Ok);
  const Eigen::Vector3d phi = nav::attitude_error(engine.nav_state().q_s_n, truth.q_s_n);
  for (int k = 0; k < 3; ++k) EXPECT_LE(std::abs(phi[k]), 3.0 * std::sqrt(engine.covariance()(k, k))) << k;
}

// The calibration without a known attitude: the fine alignment's filter continues from t0 + 120 s
// over the paper's 1 h experiment; today's targets (test_calibration_accuracy.cpp, target 2): Δβ
// error ≤ 0.1″ with 3σ ≤ 0.3″, lever-arm errors ≤ 0.3 mm with 3σ ≤ 1 mm, every calibration, drift
// and bias error within 3σ.
void aligned_calibration(const Case& c, std::uint64_t seed) {
  using L = filter::DefaultLayout;
  config::Scenario s = scenario_for(c, /*rotating=*/true, load_shipped("zhang2015").sim.duration_s);
  s.sim.seed = seed;
  models::Simulator sim(s.sim);
  filter::Aligner aligner(s.filter, s.prior, s.sim.site.position, window(120.0), sim.initial_sample());
  models::ImuSample sample;
  models::TruthState truth;
  while (!aligner.done() && sim.next(sample, truth)) ASSERT_TRUE(filter::consumed(aligner.push(sample)));
  ASSERT_TRUE(aligner.done()) << filter::to_string(aligner.failure());
  const filter::AlignmentResult r = aligner.result();
  filter::CalibrationFilter f = std::move(aligner).release();
  while (sim.next(sample, truth)) filter::push_or_throw(f, sample);
  const filter::Estimate e = f.estimate();
  const filter::Vector err = calibration_errors(e, s.sim.truth, truth);
  const filter::Vector& sd = e.sigma;
  const Eigen::Vector3d phi = nav::attitude_error(f.nav_state().q_s_n, truth.q_s_n);
  std::printf("[measured] aligned calibration lat %.2f hdg %.1f p %.1f r %.1f (heading err at t0+120 s %.1f arcsec): "
              "dbeta err %.3f %.3f arcsec (3sigma %.3f %.3f); lever err %.3f %.3f %.3f %.3f mm (3sigma %.3f %.3f %.3f "
              "%.3f); final phi %.2f %.2f %.2f arcsec\n",
              c.lat_deg, c.heading_deg, c.pitch_deg, c.roll_deg,
              std::remainder(r.angles.heading_rad - s.sim.site.heading_rad, 2 * std::numbers::pi) / kArcsecToRad,
              err[L::dbeta.idx] / kArcsecToRad, err[L::dbeta.idx + 1] / kArcsecToRad, 3 * sd[L::dbeta.idx] / kArcsecToRad,
              3 * sd[L::dbeta.idx + 1] / kArcsecToRad, err[L::lever_y.idx] / units::kMmToM,
              err[L::lever_y.idx + 1] / units::kMmToM, err[L::lever_z.idx] / units::kMmToM,
              err[L::lever_z.idx + 1] / units::kMmToM, 3 * sd[L::lever_y.idx] / units::kMmToM,
              3 * sd[L::lever_y.idx + 1] / units::kMmToM, 3 * sd[L::lever_z.idx] / units::kMmToM,
              3 * sd[L::lever_z.idx + 1] / units::kMmToM, phi.x() / kArcsecToRad, phi.y() / kArcsecToRad,
              phi.z() / kArcsecToRad);
  std::printf("[measured]   gyro drift err %.4f %.4f %.4f deg/h (3sigma %.4f %.4f %.4f); accel bias err %.2f %.2f %.2f ug "
              "(3sigma %.2f %.2f %.2f)\n",
              err[9] / units::kDegPerHourToRadPerS, err[10] / units::kDegPerHourToRadPerS,
              err[11] / units::kDegPerHourToRadPerS, 3 * sd[9] / units::kDegPerHourToRadPerS,
              3 * sd[10] / units::kDegPerHourToRadPerS, 3 * sd[11] / units::kDegPerHourToRadPerS,
              err[12] / units::kMicroGToMPerS2, err[13] / units::kMicroGToMPerS2, err[14] / units::kMicroGToMPerS2,
              3 * sd[12] / units::kMicroGToMPerS2, 3 * sd[13] / units::kMicroGToMPerS2, 3 * sd[14] / units::kMicroGToMPerS2);
  EXPECT_EQ(f.stats().health_failures, 0u) << f.health_message();
  for (int i = L::kNav; i < L::kSize; ++i)
    EXPECT_LE(std::abs(err[i]), 3.0 * sd[i]) << "state " << L::state_names[static_cast<std::size_t>(i)];
  for (int i = 0; i < 3; ++i) EXPECT_LE(std::abs(phi[i]), 3.0 * sd[i]) << "phi " << i;
  for (int i = L::dbeta.idx; i < L::dbeta.end(); ++i) {
    EXPECT_LE(std::abs(err[i]), 0.1 * kArcsecToRad) << L::state_names[static_cast<std::size_t>(i)];
    EXPECT_LE(3 * sd[i], 0.3 * kArcsecToRad) << L::state_names[static_cast<std::size_t>(i)];
  }
  for (int i = L::lever_y.idx; i < L::lever_z.end(); ++i) {
    EXPECT_LE(std::abs(err[i]), 0.3 * units::kMmToM) << L::state_names[static_cast<std::size_t>(i)];
    EXPECT_LE(3 * sd[i], 1.0 * units::kMmToM) << L::state_names[static_cast<std::size_t>(i)];
  }
}

TEST(AlignedCalibration, PaperExperimentWithoutAKnownAttitudeMeetsTheTargets) {
  aligned_calibration({39.98, 123.4, 2.0, -2.0}, 1);
  aligned_calibration({-33.9, 269.8, -2.0, 2.0}, 2);
}

}  // namespace
}  // namespace rins::test
