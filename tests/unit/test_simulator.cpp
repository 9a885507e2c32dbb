// models/: the truth simulator checked against independent physics (target 5 of issue 2):
// increments integrate back to the true inertial attitude, accelerometer outputs equal the
// specific force of each accelerometer's own point obtained by differentiating its inertial
// position twice, quadrature is converged, noise has the configured density.

#include <gtest/gtest.h>

#include <GeographicLib/Geocentric.hpp>

#include <cmath>
#include <random>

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
}

}  // namespace
}  // namespace rins::test
