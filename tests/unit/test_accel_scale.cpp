// Accelerometer scale factors (issue 9): the simulator's output of accelerometer i is
// (1 + k_i)·(u_i · f at accelerometer i) + ∇_i (docs/DESIGN.md §2.1), checked against the
// specific force of a static IMU in known attitudes (gravity only), and the compensation
// (nav/compensation.hpp) removes it again with the estimate.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "models/earth.hpp"
#include "models/simulator.hpp"
#include "nav/compensation.hpp"
#include "support/run_support.hpp"

namespace rins::test {
namespace {

const Eigen::Vector3d kScale(30e-6, -50e-6, 80e-6);

/// The 16-position scheme without noise: long dwells with z up and z down, x along ±X.
models::SimulatorConfig static_positions(double duration_s) {
  config::Scenario s = load_shipped("sixteen-position");
  s.sim.duration_s = duration_s;
  s.sim.noise = models::ImuNoise{};
  s.sim.bump = models::BaseMotion{};
  return s.sim;
}

bool at_rest(const models::TruthState& a, const models::TruthState& b) {
  return a.gimbal.rate_x == 0.0 && a.gimbal.rate_z == 0.0 && b.gimbal.rate_x == 0.0 && b.gimbal.rate_z == 0.0 &&
         a.gimbal.accel_x == 0.0 && a.gimbal.accel_z == 0.0 && b.gimbal.accel_x == 0.0 && b.gimbal.accel_z == 0.0;
}

// At rest the specific force at every point of the IMU is −g^n (normal gravity, centrifugal
// included), seen in s through the true attitude; each accelerometer outputs
// (1 + k_i) u_i·(−C_n^s g^n) + ∇_i, constant over the interval.
TEST(AccelScale, StaticImuOutputsTheScaledSpecificForceAlongEachAxis) {
  models::SimulatorConfig cfg = static_positions(900.0);
  cfg.truth.accel_scale = kScale;
  cfg.truth.accel_bias = Eigen::Vector3d(4e-4, -3e-4, 5e-4);
  cfg.truth.lever_arm = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  models::Simulator sim(cfg);
  const Eigen::Matrix3d U = models::installation_matrix(cfg.truth.install);
  const Eigen::Vector3d g_n = models::earth::gravity_n(cfg.site.position.lat_rad, cfg.site.position.height_m);
  const double dt = 1.0 / cfg.rate_hz;
  models::ImuSample s;
  models::TruthState prev = sim.initial_truth(), tr;
  double max_err = 0.0;
  int up = 0, down = 0;
  while (sim.next(s, tr)) {
    if (at_rest(prev, tr)) {
      const Eigen::Matrix3d C_s_n = tr.q_s_n.toRotationMatrix();
      const Eigen::Vector3d f_s = -C_s_n.transpose() * g_n;
      ASSERT_GT(std::abs(C_s_n(2, 2)), 1.0 - 1e-9) << "a dwell of this scheme has z vertical, t = " << tr.t;
      (C_s_n(2, 2) > 0.0 ? up : down)++;
      for (int i = 0; i < 3; ++i) {
        const double expected = ((1.0 + kScale[i]) * U.row(i).dot(f_s) + cfg.truth.accel_bias[i]) * dt;
        max_err = std::max(max_err, std::abs(s.dvel[i] - expected) / dt);
      }
    }
    prev = tr;
  }
  std::printf("[measured] static outputs vs (1 + k)·u·f + bias: max %.2e m/s^2 over %d z-up and %d z-down samples\n",
              max_err, up, down);
  ASSERT_GT(up, 1000);
  ASSERT_GT(down, 1000);
  // quadrature of a constant is exact; what is left is the rounding of the interval's length
  // t1 − t0 at t ≤ 900 s (a few ulp of t, relative to dt), times |f| ≈ g
  const double tol = 16.0 * 9.81 * cfg.duration_s * std::numeric_limits<double>::epsilon() / dt;
  std::printf("[measured] (bound from the time grid's rounding: %.2e m/s^2; the scale factors' effect is >= %.1e)\n", tol,
              kScale.cwiseAbs().minCoeff() * 9.8);
  EXPECT_LT(max_err, tol);
}

// Whatever the motion (turns, flips, lever arms), the scale factor multiplies each
// accelerometer's bias-free increment: ṽ_i(k) − ∇_i dt = (1 + k_i)(ṽ_i(0) − ∇_i dt).
TEST(AccelScale, ScaleFactorMultipliesEachBiasFreeIncrementInMotion) {
  models::SimulatorConfig a = static_positions(700.0);
  a.truth.accel_bias = Eigen::Vector3d(4e-4, -3e-4, 5e-4);
  a.truth.lever_arm = {Eigen::Vector3d(0.008, 0.005, -0.006), Eigen::Vector3d(-0.007, 0.015, -0.010),
                       Eigen::Vector3d(0.006, -0.012, 0.022)};
  models::SimulatorConfig b = a;
  b.truth.accel_scale = kScale;
  models::Simulator sa(a), sb(b);
  const double dt = 1.0 / a.rate_hz;
  models::ImuSample x, y;
  models::TruthState xt, yt;
  double max_err = 0.0;
  while (sa.next(x, xt) && sb.next(y, yt)) {
    ASSERT_EQ(x.dtheta, y.dtheta);  // the gyros do not see it
    for (int i = 0; i < 3; ++i) {
      const double expected = (1.0 + kScale[i]) * (x.dvel[i] - a.truth.accel_bias[i] * dt);
      max_err = std::max(max_err, std::abs((y.dvel[i] - b.truth.accel_bias[i] * dt) - expected) / dt);
    }
  }
  std::printf("[measured] scaled vs unscaled increments in motion: max %.2e m/s^2\n", max_err);
  EXPECT_LT(max_err, 1e-12);
}

// Compensation with the true k (and the true bias, installation and lever arms) gives the same
// specific force at O as a sensor without scale factor compensated without one; with k̂ = 0 the
// residual of accelerometer i is k_i u_i·f_i per unit time, mapped through the installation.
TEST(AccelScale, CompensationWithTheEstimateRemovesIt) {
  models::SimulatorConfig a = static_positions(700.0);
  a.truth.accel_bias = Eigen::Vector3d(4e-4, -3e-4, 5e-4);
  a.truth.install.beta_ax = 2e-4;
  a.truth.install.delta_azy = -1e-4;
  a.truth.lever_arm = {Eigen::Vector3d(0.008, 0.005, -0.006), Eigen::Vector3d(-0.007, 0.015, -0.010),
                       Eigen::Vector3d(0.006, -0.012, 0.022)};
  models::SimulatorConfig b = a;
  b.truth.accel_scale = kScale;
  models::Simulator sa(a), sb(b);
  const nav::SensorCompensator plain(a.truth), with_k(b.truth), without_k(a.truth);
  const Eigen::Matrix3d C_a_s = models::installation_matrix(a.truth.install).inverse();
  const double dt = 1.0 / a.rate_hz;
  nav::IntervalMotion motion;  // the same lever-arm term in every compensation below
  motion.w_end = Eigen::Vector3d(0.1, 0.0, 0.2);
  motion.ww_mean = motion.w_end * motion.w_end.transpose();
  models::ImuSample x, y;
  models::TruthState xt, yt;
  nav::CompensatedIncrement cx, cy, cr;
  double round_trip = 0.0, residual = 0.0;
  while (sa.next(x, xt) && sb.next(y, yt)) {
    plain.apply(x.t, dt, x.dtheta, x.dvel, motion, cx);
    with_k.apply(y.t, dt, y.dtheta, y.dvel, motion, cy);
    without_k.apply(y.t, dt, y.dtheta, y.dvel, motion, cr);
    round_trip = std::max(round_trip, (cy.dvel - cx.dvel).cwiseAbs().maxCoeff() / dt);
    const Eigen::Vector3d scaled = kScale.cwiseProduct(x.dvel - a.truth.accel_bias * dt);
    residual = std::max(residual, ((cr.dvel - cx.dvel) - C_a_s * scaled).cwiseAbs().maxCoeff() / dt);
  }
  std::printf("[measured] compensation with k: max %.2e m/s^2 from the unscaled sensor; with k = 0 the residual "
              "misses k·u·f by %.2e m/s^2\n", round_trip, residual);
  EXPECT_LT(round_trip, 1e-12);
  EXPECT_LT(residual, 1e-12);
}

}  // namespace
}  // namespace rins::test
