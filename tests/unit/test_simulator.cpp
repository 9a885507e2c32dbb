// models/: the truth simulator checked against independent physics (target 5 of issue 2):
// increments integrate back to the true inertial attitude, accelerometer outputs equal the
// specific force of each accelerometer's own point obtained by differentiating its inertial
// position twice, quadrature is converged, noise has the configured density; the optional drift
// of the true calibration parameters (issue 13) enters the increments as a constant truth does
// and is a random walk of the stated density.

#include <gtest/gtest.h>

#include <GeographicLib/Geocentric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "models/earth.hpp"
#include "models/simulator.hpp"
#include "rotation/kinematics.hpp"
#include "support/run_support.hpp"
#include "models/units.hpp"

namespace rins::test {
namespace {

using rotation::rot_z;

models::SimulatorConfig paper_config(double duration_s) {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.duration_s = duration_s;
  s.sim.noise = models::ImuNoise{};
  return s.sim;
}

// C_n^e for ENU at (lat, lon)
Eigen::Matrix3d C_n_to_e(double lat, double lon) {
  const double sl = std::sin(lat), cl = std::cos(lat), so = std::sin(lon), co = std::cos(lon);
  Eigen::Matrix3d C;
  C << -so, -sl * co, cl * co,
        co, -sl * so, cl * so,
        0.0, cl, sl;
  return C;
}

TEST(Simulator, GyroIncrementsIntegrateBackToTheTrueInertialAttitude) {
  models::SimulatorConfig cfg = paper_config(1300.0);  // two X flips and 20 Z turns
  cfg.truth = models::ImuParameters{};
  models::Simulator sim(cfg);
  const double W = models::earth::rate();
  const Eigen::Matrix3d C_n_e = C_n_to_e(cfg.site.position.lat_rad, cfg.site.position.lon_rad);
  auto C_s_i = [&](const Eigen::Quaterniond& q_s_n, double t) { return rot_z(W * t) * C_n_e * q_s_n.toRotationMatrix(); };
  Eigen::Quaterniond q(C_s_i(sim.initial_truth().q_s_n, 0.0));
  models::ImuSample s;
  models::TruthState tr;
  Eigen::Vector3d prev = Eigen::Vector3d::Zero();
  double max_err = 0.0;
  while (sim.next(s, tr)) {
    // two-sample coning: exact to far below a microradian for this motion
    const Eigen::Vector3d phi = s.dtheta + prev.cross(s.dtheta) / 12.0;
    prev = s.dtheta;
    q = (q * rotation::rotvec_to_quat(phi)).normalized();
    const Eigen::Quaterniond qt(C_s_i(tr.q_s_n, tr.t));
    max_err = std::max(max_err, rotation::quat_to_rotvec(q * qt.conjugate()).norm());
  }
  std::printf("[measured] integrated gyro increments vs true inertial attitude, 1300 s: max %.2e rad\n", max_err);
  EXPECT_LT(max_err, 5e-9);
}

// Specific force of accelerometer i from second differences of its inertial position.
double accelerometer_by_differentiation(const models::Simulator& sim, int i, double t) {
  const auto& cfg = sim.config();
  const double W = models::earth::rate();
  const auto& p0 = cfg.site.position;
  const Eigen::Matrix3d C_n_e = C_n_to_e(p0.lat_rad, p0.lon_rad);
  double X, Y, Z;
  GeographicLib::Geocentric::WGS84().Forward(p0.lat_rad / units::kDegToRad, p0.lon_rad / units::kDegToRad, p0.height_m, X, Y, Z);
  const Eigen::Vector3d R_e(X, Y, Z);
  const Eigen::Vector3d& r = cfg.truth.lever_arm[static_cast<std::size_t>(i)];
  // inertial position = R_z(Wt) R_e (differentiated analytically) + the small part relative to
  // the Earth's centre point, differentiated numerically (no round-off from 6e6 m)
  auto relative_i = [&](double tt) {
    const models::Simulator::Kinematics k = sim.kinematics(tt);
    return Eigen::Vector3d(rot_z(W * tt) * (C_n_e * (sim.displacement_n(tt) + k.C_s_n * r)));
  };
  const double h = 2e-4;  // truncation h²/12·x'''' < 1e-8 m/s² even in the bump's ramps
  const Eigen::Vector3d w_e(0.0, 0.0, W);
  const Eigen::Vector3d a_i = rot_z(W * t) * w_e.cross(w_e.cross(R_e)) +
                              (relative_i(t + h) - 2.0 * relative_i(t) + relative_i(t - h)) / (h * h);
  // gravitation at O: gravity (GeographicLib normal gravity, with centrifugal) + ω×(ω×R)
  const Eigen::Vector3d w_n = models::earth::w_ie_n(p0.lat_rad);
  const Eigen::Vector3d R_n = C_n_e.transpose() * R_e;
  const Eigen::Vector3d G_n = models::earth::gravity_n(p0.lat_rad, p0.height_m) + w_n.cross(w_n.cross(R_n));
  const Eigen::Matrix3d C_n_i = rot_z(W * t) * C_n_e;
  const models::Simulator::Kinematics k = sim.kinematics(t);
  const Eigen::Vector3d f_s = k.C_s_n.transpose() * (C_n_i.transpose() * a_i - G_n);
  return models::installation_matrix(cfg.truth.install).row(i).dot(f_s);
}

TEST(Simulator, AccelerometerOutputIsTheSpecificForceAtItsOwnPosition) {
  models::SimulatorConfig cfg = paper_config(1300.0);
  cfg.truth.lever_arm = {Eigen::Vector3d(0.008, 0.005, -0.006), Eigen::Vector3d(-0.007, 0.015, -0.010),
                         Eigen::Vector3d(0.006, -0.012, 0.022)};
  cfg.bump = models::BaseMotion{900.0, 3.0, 0.5, 0.02, Eigen::Vector3d(1.0, 2.0, 0.0)};
  models::Simulator sim(cfg);
  const Eigen::Matrix3d C_s_a = models::installation_matrix(cfg.truth.install);
  std::mt19937 rng(11);
  // sample inside the flips, the Z turns and the bump, away from kinks of the profile
  std::uniform_real_distribution<double> pick(0.0, 1.0);
  const std::vector<std::pair<double, double>> windows = {{620.0, 640.0}, {20.0, 600.0}, {899.0, 904.0}, {1250.0, 1270.0}};
  double max_err = 0.0;
  int n = 0;
  for (const auto& w : windows) {
    for (int k = 0; k < 40; ++k) {
      const double t = w.first + (w.second - w.first) * pick(rng);
      if (sim.profile().next_breakpoint(t - 0.01) < t + 0.01) continue;
      if (std::abs(t - 900.0) < 0.01 || std::abs(t - 900.5) < 0.01 || std::abs(t - 902.5) < 0.01 || std::abs(t - 903.0) < 0.01) continue;
      const models::Simulator::Kinematics kin = sim.kinematics(t);
      for (int i = 0; i < 3; ++i) {
        const double model = models::accelerometer_output(cfg.truth, C_s_a, i, kin.f_O_s, kin.w_is_s, kin.dw_is_s);
        const double err = std::abs(model - accelerometer_by_differentiation(sim, i, t));
        max_err = std::max(max_err, err);
        ++n;
      }
    }
  }
  std::printf("[measured] accelerometer model vs differentiated inertial position: max %.2e m/s^2 over %d outputs\n", max_err, n);
  ASSERT_GT(n, 200);
  EXPECT_LT(max_err, 5e-8);  // 0.005 µg: what second differences resolve
}

TEST(Simulator, QuadratureIsConverged) {
  models::SimulatorConfig a = paper_config(640.0);
  a.truth.lever_arm[2] = Eigen::Vector3d(0.0, -0.012, 0.022);
  models::SimulatorConfig b = a;
  b.quadrature_pieces = 8;
  models::Simulator sa(a), sb(b);
  models::ImuSample xa, xb;
  models::TruthState ta, tb;
  double max_th = 0.0, max_v = 0.0;
  while (sa.next(xa, ta) && sb.next(xb, tb)) {
    max_th = std::max(max_th, (xa.dtheta - xb.dtheta).cwiseAbs().maxCoeff());
    max_v = std::max(max_v, (xa.dvel - xb.dvel).cwiseAbs().maxCoeff());
  }
  std::printf("[measured] quadrature 1 vs 8 pieces: dtheta %.1e rad, dvel %.1e m/s\n", max_th, max_v);
  EXPECT_LT(max_th, 1e-14);
  EXPECT_LT(max_v, 1e-13);
}

TEST(Simulator, NoiseHasTheConfiguredDensity) {
  models::SimulatorConfig cfg = paper_config(2000.0);
  cfg.scheme.segments.clear();  // IMU at rest
  cfg.noise.gyro_arw = 0.002 * units::kDegToRad / 60.0;
  cfg.noise.accel_vrw = 8.0 * units::kMicroGToMPerS2;
  models::Simulator sim(cfg);
  models::ImuSample s;
  models::TruthState tr;
  Eigen::Vector3d sum_th = Eigen::Vector3d::Zero(), sum_v = Eigen::Vector3d::Zero();
  Eigen::Vector3d sq_th = Eigen::Vector3d::Zero(), sq_v = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  models::Simulator clean([&] { auto c = cfg; c.noise = {}; return c; }());
  models::ImuSample c;
  models::TruthState ct;
  while (sim.next(s, tr) && clean.next(c, ct)) {
    const Eigen::Vector3d dth = s.dtheta - c.dtheta, dv = s.dvel - c.dvel;
    sum_th += dth; sq_th += dth.cwiseAbs2();
    sum_v += dv; sq_v += dv.cwiseAbs2();
    ++n;
  }
  const double dt = sim.dt();
  for (int i = 0; i < 3; ++i) {
    const double sd_th = std::sqrt(sq_th[i] / n - std::pow(sum_th[i] / n, 2));
    const double sd_v = std::sqrt(sq_v[i] / n - std::pow(sum_v[i] / n, 2));
    EXPECT_NEAR(sd_th, cfg.noise.gyro_arw * std::sqrt(dt), 0.02 * cfg.noise.gyro_arw * std::sqrt(dt));
    EXPECT_NEAR(sd_v, cfg.noise.accel_vrw * std::sqrt(dt), 0.02 * cfg.noise.accel_vrw * std::sqrt(dt));
  }
}

// Drift of the true calibration parameters (SimulatorConfig::drift), in the filter's units.
models::TruthDrift strong_drift() {
  constexpr double per_sqrt_h = 1.0 / 60.0;  // 1/√h in 1/√s
  models::TruthDrift d;
  d.beta_ax_rw = 100.0 * units::kArcsecToRad * per_sqrt_h;
  d.beta_ay_rw = 60.0 * units::kArcsecToRad * per_sqrt_h;
  d.lever_y_rw = Eigen::Vector2d(10.0, 6.0) * units::kMmToM * per_sqrt_h;
  d.lever_z_rw = Eigen::Vector2d(8.0, 12.0) * units::kMmToM * per_sqrt_h;
  d.seed = 5;
  return d;
}

// A drifted parameter enters the increments exactly as a constant one does: the sample of a
// drifting simulator equals, bit for bit, that of a constant-truth simulator whose truth is the
// drifted value of that sample's interval (installation matrix and lever-arm terms alike), in a
// Z turn, in the middle and on the ramps of an X flip, and at the end.
TEST(Simulator, DriftedTruthEntersTheIncrementsAsAConstantTruthDoes) {
  models::SimulatorConfig cfg = paper_config(1300.0);
  models::SimulatorConfig drifting = cfg;
  drifting.drift = strong_drift();
  models::Simulator sim(drifting);
  ASSERT_EQ(sim.initial_truth().install.beta_ax, cfg.truth.install.beta_ax);
  ASSERT_EQ(sim.initial_truth().lever_arm[2], cfg.truth.lever_arm[2]);
  std::vector<std::size_t> picks{6000};  // t = 300 s, Z up, turning at 6°/s
  for (const auto& m : sim.profile().moves()) {
    if (m.axis != rotation::Axis::X || m.t_end() >= cfg.duration_s) continue;
    for (double t : {m.t_start + 0.5, 0.5 * (m.t_start + m.t_end()), m.t_end() - 0.5})
      picks.push_back(static_cast<std::size_t>(std::lround(t * cfg.rate_hz)));
  }
  picks.push_back(sim.num_samples());
  ASSERT_EQ(picks.size(), 8u);  // two flips
  struct Picked { models::ImuSample sample; models::TruthState truth; };
  std::vector<Picked> got;
  models::ImuSample s;
  models::TruthState tr;
  for (std::size_t k = 1; sim.next(s, tr); ++k)
    if (std::find(picks.begin(), picks.end(), k) != picks.end()) got.push_back({s, tr});
  ASSERT_EQ(got.size(), picks.size());
  double min_change = 1e300;
  for (std::size_t j = 0; j < picks.size(); ++j) {
    const Picked& p = got[j];
    models::SimulatorConfig constant = cfg;
    constant.truth.install = p.truth.install;
    constant.truth.lever_arm = p.truth.lever_arm;
    models::Simulator a(constant), undrifted(cfg);
    models::ImuSample x, u;
    models::TruthState xt, ut;
    for (std::size_t k = 0; k < picks[j]; ++k) {
      ASSERT_TRUE(a.next(x, xt));
      ASSERT_TRUE(undrifted.next(u, ut));
    }
    EXPECT_EQ(x.t, p.sample.t);
    EXPECT_EQ(x.dtheta, p.sample.dtheta) << "sample " << picks[j];
    EXPECT_EQ(x.dvel, p.sample.dvel) << "sample " << picks[j];
    EXPECT_EQ(xt.install.beta_ay, p.truth.install.beta_ay);
    // the drift is there: the output differs from the undrifted one's
    min_change = std::min(min_change, (p.sample.dvel - u.dvel).cwiseAbs().maxCoeff());
    EXPECT_NE(p.truth.install.beta_ax, cfg.truth.install.beta_ax);
    EXPECT_NE(p.truth.lever_arm[2].y(), cfg.truth.lever_arm[2].y());
  }
  std::printf("[measured] drifted vs constant-truth simulator at %zu samples: bit-identical; smallest change "
              "of dvel against the undrifted run %.2e m/s\n", picks.size(), min_change);
  EXPECT_GT(min_change, 1e-9);
}

// The drift is a random walk of the stated density per parameter: increments with variance
// q² dt, mean zero and mutually uncorrelated; it leaves every other parameter and the sensor
// noise (its own generator) alone; each interval's value is held, the first one's the configured.
TEST(Simulator, DriftIsARandomWalkOfTheStatedDensity) {
  models::SimulatorConfig cfg = paper_config(2500.0);
  cfg.noise.gyro_arw = 0.002 * units::kDegToRad / 60.0;
  cfg.noise.accel_vrw = 8.0 * units::kMicroGToMPerS2;
  models::SimulatorConfig drifting = cfg;
  drifting.drift = strong_drift();
  const models::TruthDrift& d = drifting.drift;
  const Eigen::Matrix<double, 6, 1> q(d.beta_ax_rw, d.beta_ay_rw, d.lever_y_rw[0], d.lever_y_rw[1], d.lever_z_rw[0],
                                      d.lever_z_rw[1]);
  auto params = [](const models::TruthState& t) {
    return Eigen::Matrix<double, 6, 1>(t.install.beta_ax, t.install.beta_ay, t.lever_arm[1].y(), t.lever_arm[1].z(),
                                       t.lever_arm[2].y(), t.lever_arm[2].z());
  };
  models::Simulator sim(drifting), plain(cfg);
  models::ImuSample s, p;
  models::TruthState tr, pt;
  Eigen::Matrix<double, 6, 1> prev = params(sim.initial_truth()), sum = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> sq = Eigen::Matrix<double, 6, 6>::Zero();
  std::size_t n = 0;
  bool others_constant = true, gyro_same = true;
  while (sim.next(s, tr) && plain.next(p, pt)) {
    const Eigen::Matrix<double, 6, 1> x = params(tr);
    if (n == 0) {
      EXPECT_EQ(x, prev) << "the first interval has the configured truth";
    }
    const Eigen::Matrix<double, 6, 1> inc = (x - prev).cwiseQuotient(q);  // ~ N(0, dt)
    sum += inc;
    sq += inc * inc.transpose();
    prev = x;
    ++n;
    others_constant &= tr.install.alpha_ax == cfg.truth.install.alpha_ax && tr.install.delta_azy == cfg.truth.install.delta_azy &&
                       tr.lever_arm[0] == cfg.truth.lever_arm[0] && tr.lever_arm[1].x() == cfg.truth.lever_arm[1].x() &&
                       tr.lever_arm[2].x() == cfg.truth.lever_arm[2].x();
    gyro_same &= s.dtheta == p.dtheta;  // the gyros do not see the accelerometers' parameters
  }
  const double dt = sim.dt();
  const double steps = static_cast<double>(n - 1);  // the first sample does not step
  double worst_var = 0.0, worst_corr = 0.0, worst_mean = 0.0;
  for (int i = 0; i < 6; ++i) {
    const double var = sq(i, i) / steps / dt;  // 1 when the density is right
    worst_var = std::max(worst_var, std::abs(var - 1.0));
    worst_mean = std::max(worst_mean, std::abs(sum[i]) / std::sqrt(steps * dt));  // in σ of the mean
    for (int j = 0; j < i; ++j) worst_corr = std::max(worst_corr, std::abs(sq(i, j)) / std::sqrt(sq(i, i) * sq(j, j)));
  }
  std::printf("[measured] drift increments over %zu samples: variance within %.2f %% of q^2 dt, |mean| <= %.2f "
              "standard errors, |correlation| <= %.4f\n", n, 100.0 * worst_var, worst_mean, worst_corr);
  // 50 000 steps: the standard error of a variance is √(2/N) = 0.63 %, of a correlation 1/√N = 0.0045
  EXPECT_LT(worst_var, 0.03);
  EXPECT_LT(worst_mean, 4.0);
  EXPECT_LT(worst_corr, 0.02);
  EXPECT_TRUE(others_constant);
  EXPECT_TRUE(gyro_same) << "the drift must not use the sensor noise's generator";
}

// No drift is the constant truth bit for bit, whatever the drift's seed.
TEST(Simulator, ZeroDriftIsTheConstantTruthBitForBit) {
  config::Scenario sc = load_shipped("zhang2015");
  sc.sim.duration_s = 700.0;
  models::SimulatorConfig other = sc.sim;
  other.drift.seed = 77;
  ASSERT_FALSE(other.drift.active());
  models::Simulator a(sc.sim), b(other);
  models::ImuSample x, y;
  models::TruthState xt, yt;
  std::size_t n = 0;
  while (a.next(x, xt) && b.next(y, yt)) {
    ASSERT_EQ(x.dtheta, y.dtheta);
    ASSERT_EQ(x.dvel, y.dvel);
    ASSERT_EQ(xt.accel_bias_s, yt.accel_bias_s);
    ASSERT_EQ(xt.install.beta_ax, sc.sim.truth.install.beta_ax);
    ASSERT_EQ(xt.lever_arm[1], sc.sim.truth.lever_arm[1]);
    ++n;
  }
  EXPECT_EQ(n, a.num_samples());
}

TEST(Simulator, RejectsImpossibleConfigurations) {
  models::SimulatorConfig cfg = paper_config(10.0);
  cfg.rate_hz = 0.0;
  EXPECT_THROW(models::Simulator{cfg}, std::invalid_argument);
  cfg = paper_config(10.0);
  cfg.noise.gyro_arw = -1.0;
  EXPECT_THROW(models::Simulator{cfg}, std::invalid_argument);
  cfg = paper_config(10.0);
  cfg.site.position.lat_rad = std::nan("");
  EXPECT_THROW(models::Simulator{cfg}, std::invalid_argument);
  cfg = paper_config(10.0);
  cfg.drift.lever_z_rw[1] = -1e-6;
  EXPECT_THROW(models::Simulator{cfg}, std::invalid_argument);
  cfg = paper_config(10.0);
  cfg.drift.beta_ax_rw = std::numeric_limits<double>::infinity();
  EXPECT_THROW(models::Simulator{cfg}, std::invalid_argument);
}

}  // namespace
}  // namespace rins::test
