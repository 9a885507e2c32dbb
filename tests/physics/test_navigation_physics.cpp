// Physics of free-inertial navigation of the paper's RINS in simulation (issue 2, targets 1–4):
// algorithm exactness with ideal sensors, paper Fig 6 / Eq 7 (azimuth), paper Fig 10 / Eq 19
// (velocity fluctuation from Δβ with Z down), paper Eq 20–23 (velocity stages at the flips).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "rotation/kinematics.hpp"
#include "support/run_support.hpp"
#include "models/units.hpp"

namespace rins::test {
namespace {

// Target 1: ideal sensors, exact prior, the paper's scheme, 1 h at 20 Hz.
TEST(FreeInertial, IdealSensorsStayExactForAnHour) {
  config::Scenario s = load_shipped("zhang2015");
  make_ideal(s);
  double max_att = 0.0, max_vh = 0.0, max_ph = 0.0;
  run_free_ins(s, [&](const Epoch& e) {
    const Eigen::Vector3d phi = nav::attitude_error(e.nav.q_s_n, e.truth.q_s_n);
    max_att = std::max(max_att, phi.cwiseAbs().maxCoeff());
    max_vh = std::max(max_vh, (e.nav.v_n - e.truth.v_n).head<2>().norm());
    max_ph = std::max(max_ph, horizontal_position_error(e.nav.position, e.truth.position).norm());
  });
  std::printf("[measured] ideal 1 h: max attitude error %.5f arcsec, max horizontal velocity error %.4f mm/s, "
              "max horizontal position error %.4f m\n", max_att / units::kArcsecToRad, max_vh * 1e3, max_ph);
  EXPECT_LT(max_att, 0.1 * units::kArcsecToRad);
  EXPECT_LT(max_vh, 1e-3);
  EXPECT_LT(max_ph, 1.0);
}

// Target 2: paper Fig 6 / Eq 7 — 0.03°/h drift on every gyro, otherwise ideal.
double max_azimuth_error_deg(const std::string& scenario) {
  config::Scenario s = load_shipped(scenario);
  make_ideal(s);
  s.sim.truth.gyro_bias.setConstant(0.03 * units::kDegPerHourToRadPerS);
  double max_u = 0.0;
  run_free_ins(s, [&](const Epoch& e) {
    max_u = std::max(max_u, std::abs(nav::attitude_error(e.nav.q_s_n, e.truth.q_s_n).z()));
  });
  return max_u / units::kDegToRad;
}

TEST(FreeInertial, XFlipsCancelTheVerticalGyroDrift) {
  const double locked = max_azimuth_error_deg("zhang2015-x-locked");
  const double flips = max_azimuth_error_deg("zhang2015");
  std::printf("[measured] max azimuth error over 1 h with 0.03 deg/h drift: X locked %.4f deg, X flips %.4f deg\n",
              locked, flips);
  EXPECT_GE(locked, 0.02);
  EXPECT_LE(locked, 0.05);
  EXPECT_LT(flips, 0.01);
}

// Target 3: paper Fig 10 / Eq 14–19. Residual Δβ_ax = 25″, Δβ_ay = 10″; the prior bias is the
// equivalent bias seen with Z up, so the Z-up periods are clean and Z down sees twice the
// error, modulated by the Z turns into a fluctuation of amplitude 2Δβg/ω_r.
TEST(FreeInertial, InstallationResidualsMakeTheZDownFluctuation) {
  config::Scenario s = load_shipped("zhang2015");
  make_ideal(s);
  const double dbx = 25.0 * units::kArcsecToRad, dby = 10.0 * units::kArcsecToRad;
  s.sim.truth.install.beta_ax = dbx;
  s.sim.truth.install.beta_ay = dby;
  s.sim.duration_s = 2600.0;  // two Z-down phases
  const double g = std::abs(models::earth::gravity_n(s.sim.site.position.lat_rad, s.sim.site.position.height_m).z());
  s.prior.accel_bias = Eigen::Vector3d(dbx * g, -dby * g, 0.0);  // paper Eq 14
  const double w_r = 6.0 * units::kDegToRad;

  // fit v = A sin θz + B cos θz + C t + D per one-way pass (Eq 21 with θz = ±ω_r t + θ0)
  double sum_down[4] = {0, 0, 0, 0}, max_up = 0.0;
  int n_down = 0;
  for (const CruisePass& p : velocity_signatures(s).passes) {
    const Eigen::Vector4d h = p.harmonic();  // {A_E, B_E, A_N, B_N}
    if (p.z_down) {
      // Z down: v_E = ±(δx sin θ + δy cos θ)/ω, v_N = ±(δx cos θ − δy sin θ)/ω with δx = −2Δβ_ax g, δy = 2Δβ_ay g
      sum_down[0] += std::abs(h[0]);
      sum_down[1] += std::abs(h[1]);
      sum_down[2] += std::abs(h[3]);
      sum_down[3] += std::abs(h[2]);
      ++n_down;
    } else {
      max_up = std::max(max_up, p.amplitude());
    }
  }
  ASSERT_GE(n_down, 10);
  const double ax = 2.0 * dbx * g / w_r, ay = 2.0 * dby * g / w_r;
  const double ex_e = sum_down[0] / n_down, ey_e = sum_down[1] / n_down;
  const double ex_n = sum_down[2] / n_down, ey_n = sum_down[3] / n_down;
  std::printf("[measured] Z-down fluctuation over %d passes: dbeta_ax part %.5f (E) %.5f (N) m/s, "
              "dbeta_ay part %.5f (E) %.5f (N) m/s; Eq 19: %.5f and %.5f m/s; Z-up max amplitude %.6f m/s\n",
              n_down, ex_e, ex_n, ey_e, ey_n, ax, ay, max_up);
  for (double v : {ex_e, ex_n}) EXPECT_NEAR(v, ax, 0.15 * ax);
  for (double v : {ey_e, ey_n}) EXPECT_NEAR(v, ay, 0.15 * ay);
  EXPECT_LT(max_up, 0.1 * ay);  // the bias calibrated with Z up cancels the error there
}

// Target 4: paper Eq 20–23. The analytic velocity change across the first X flip from the lever
// arms in the paper's form: Δa = ω² R sin θ − α R cos θ for the y and z accelerometers.
struct FlipResult { Eigen::Vector2d nav_dv, analytic_dv; };

FlipResult flip_velocity_change(bool compensate) {
  config::Scenario s = load_shipped("zhang2015");
  const auto arms = s.sim.truth.lever_arm;
  make_ideal(s);
  s.sim.truth.lever_arm = arms;
  if (compensate) s.prior.lever_arm = arms;
  s.nav.vertical.mode = nav::VerticalChannel::Mode::Free;
  const rotation::Profile profile(s.sim.scheme, 3600.0);
  const rotation::Profile::Move* flip = nullptr;
  for (const auto& m : profile.moves())
    if (m.axis == rotation::Axis::X) { flip = &m; break; }
  EXPECT_NE(flip, nullptr);
  const double t0 = std::floor(flip->t_start * s.sim.rate_hz) / s.sim.rate_hz - 0.5;
  const double t1 = std::ceil(flip->t_end() * s.sim.rate_hz) / s.sim.rate_hz + 0.5;
  s.sim.duration_s = t1 + 1.0;

  // paper Eq 20 in its own variables: R sin θ and R cos θ of each accelerometer
  const double Ry_sin = -arms[1].y(), Ry_cos = arms[1].z();   // y accelerometer: −α r_z − ω² r_y
  const double Rz_sin = -arms[2].z(), Rz_cos = -arms[2].y();  // z accelerometer: α r_y − ω² r_z
  Eigen::Vector2d analytic = Eigen::Vector2d::Zero();  // (N, U)
  const double h = 1e-4;
  for (double t = t0 + 0.5 * h; t < t1; t += h) {
    const rotation::GimbalState g = profile.at(t);
    const double w2 = g.rate_x * g.rate_x, al = g.accel_x;
    const double day = w2 * Ry_sin - al * Ry_cos, daz = w2 * Rz_sin - al * Rz_cos;
    const double c = std::cos(g.theta_x), sn = std::sin(g.theta_x);  // C_s^n = R_x(θx): body x is east
    analytic += h * Eigen::Vector2d(c * day - sn * daz, sn * day + c * daz);
  }
  Eigen::Vector2d v0 = Eigen::Vector2d::Zero(), v1 = Eigen::Vector2d::Zero();
  run_free_ins(s, [&](const Epoch& e) {
    const Eigen::Vector2d v(e.nav.v_n.y(), e.nav.v_n.z());
    if (std::abs(e.sample.t - t0) < 1e-9) v0 = v;
    if (std::abs(e.sample.t - t1) < 1e-9) v1 = v;
  });
  return {v1 - v0, analytic};
}

TEST(FreeInertial, LeverArmsMakeTheFlipStagesOfEq20) {
  const FlipResult raw = flip_velocity_change(false);
  const FlipResult comp = flip_velocity_change(true);
  std::printf("[measured] velocity change across the first flip (N, U): nav %.6f %.6f m/s, Eq 20 %.6f %.6f m/s; "
              "with the true lever arms compensated %.2e %.2e m/s\n",
              raw.nav_dv.x(), raw.nav_dv.y(), raw.analytic_dv.x(), raw.analytic_dv.y(), comp.nav_dv.x(), comp.nav_dv.y());
  ASSERT_GT(raw.analytic_dv.norm(), 1e-3);  // a stage of millimetres per second
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(raw.nav_dv[i], raw.analytic_dv[i], 0.10 * std::abs(raw.analytic_dv[i]));
  EXPECT_LT(comp.nav_dv.norm(), 0.01 * raw.analytic_dv.norm());
}

}  // namespace
}  // namespace rins::test
