// rotation/: trapezoidal profiles, gimbal kinematics and encoder differentiation, checked
// against closed forms and finite differences.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "rotation/encoder.hpp"
#include "rotation/kinematics.hpp"
#include "rotation/scheme.hpp"
#include "models/units.hpp"

namespace rins::rotation {
namespace {


Scheme two_axis_scheme() {
  Scheme s;
  s.name = "test";
  s.start_dwell_s = 2.0;
  s.segments = {{Axis::Z, 360 * units::kDegToRad, 6 * units::kDegToRad, 6 * units::kDegToRad, 1.0},
                {Axis::Z, -360 * units::kDegToRad, 6 * units::kDegToRad, 6 * units::kDegToRad, 1.0},
                {Axis::X, 180 * units::kDegToRad, 30 * units::kDegToRad, 30 * units::kDegToRad, 3.0},
                {Axis::Z, 10 * units::kDegToRad, 30 * units::kDegToRad, 10 * units::kDegToRad, 0.5}};  // triangular: never reaches 30°/s
  return s;
}

TEST(Trapezoid, ReachesItsAngleWithContinuousRate) {
  const Trapezoid tr = Trapezoid::make(std::numbers::pi, 30 * units::kDegToRad, 30 * units::kDegToRad);
  EXPECT_NEAR(tr.duration(), 7.0, 1e-12);  // 180° at 30°/s with 1 s ramps
  double a, w, al;
  tr.at(tr.duration(), a, w, al);
  EXPECT_NEAR(a, std::numbers::pi, 1e-15);
  // rate is the derivative of the angle, acceleration the derivative of the rate
  for (double tau = 0.05; tau < 7.0; tau += 0.1) {
    double ap, wp, alp, am, wm, alm;
    tr.at(tau + 1e-6, ap, wp, alp);
    tr.at(tau - 1e-6, am, wm, alm);
    tr.at(tau, a, w, al);
    EXPECT_NEAR((ap - am) / 2e-6, w, 1e-8);
    EXPECT_NEAR((wp - wm) / 2e-6, al, 1e-6);
  }
  const Trapezoid tri = Trapezoid::make(10 * units::kDegToRad, 30 * units::kDegToRad, 10 * units::kDegToRad);
  EXPECT_EQ(tri.t_cruise, 0.0);
  EXPECT_NEAR(tri.peak_rate, std::sqrt(10 * units::kDegToRad * 10 * units::kDegToRad), 1e-15);
}

TEST(Profile, AnglesAccumulateAndRepeat) {
  Scheme s = two_axis_scheme();
  s.repeat = 2;
  const Profile p(s, 1e4);
  EXPECT_EQ(p.moves().size(), 8u);
  const GimbalState end = p.at(1e4 - 1.0);
  EXPECT_NEAR(end.theta_x, 2 * std::numbers::pi, 1e-12);
  EXPECT_NEAR(end.theta_z, 20 * units::kDegToRad, 1e-12);
  EXPECT_EQ(end.rate_x, 0.0);
  EXPECT_FALSE(p.moving(1.0, Axis::Z));
  EXPECT_TRUE(p.moving(2.5, Axis::Z));
  EXPECT_FALSE(p.moving(2.5, Axis::X));
  EXPECT_NEAR(p.next_breakpoint(0.0), 2.0, 1e-15);
  EXPECT_NEAR(p.next_breakpoint(2.0), 3.0, 1e-12);  // end of the first ramp
}

TEST(Profile, RejectsImpossibleSegments) {
  Scheme s = two_axis_scheme();
  s.segments[1].rate_rad_s = 0.0;
  EXPECT_THROW(Profile(s, 100.0), std::invalid_argument);
  s = two_axis_scheme();
  s.segments[0].accel_rad_s2 = -1.0;
  EXPECT_THROW(Profile(s, 100.0), std::invalid_argument);
  s = two_axis_scheme();
  s.segments[2].dwell_s = std::nan("");
  EXPECT_THROW(Profile(s, 100.0), std::invalid_argument);
}

TEST(Kinematics, GimbalRateMatchesDifferentiatedAttitude) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int k = 0; k < 50; ++k) {
    GimbalState g{u(rng), u(rng), u(rng), u(rng), u(rng), u(rng)};
    const double h = 1e-6;
    auto C = [&](double dt) {
      return C_s_to_b(g.theta_x + g.rate_x * dt + 0.5 * g.accel_x * dt * dt,
                      g.theta_z + g.rate_z * dt + 0.5 * g.accel_z * dt * dt);
    };
    // [w_bs^s]x = C_b^s dC_s^b/dt
    const Eigen::Matrix3d W = C(0).transpose() * (C(h) - C(-h)) / (2 * h);
    const Eigen::Vector3d w(W(2, 1), W(0, 2), W(1, 0));
    EXPECT_LT((w - w_bs_s(g)).norm(), 1e-8);
    // derivative of w_bs_s along the motion
    auto wat = [&](double dt) {
      GimbalState q = g;
      q.theta_x += g.rate_x * dt + 0.5 * g.accel_x * dt * dt;
      q.theta_z += g.rate_z * dt + 0.5 * g.accel_z * dt * dt;
      q.rate_x += g.accel_x * dt;
      q.rate_z += g.accel_z * dt;
      return w_bs_s(q);
    };
    EXPECT_LT(((wat(h) - wat(-h)) / (2 * h) - dw_bs_s(g)).norm(), 1e-7);
  }
}

TEST(Kinematics, ZeroAnglesMakeSAndBCoincide) {
  EXPECT_TRUE(C_s_to_b(0.0, 0.0).isIdentity(1e-15));
  // a turn about X by 180° points the IMU's z axis down
  EXPECT_NEAR((C_s_to_b(std::numbers::pi, 0.3) * Eigen::Vector3d::UnitZ()).z(), -1.0, 1e-15);
}

TEST(Kinematics, RotationVectorRoundTrip) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int k = 0; k < 100; ++k) {
    const Eigen::Vector3d phi(u(rng), u(rng), u(rng));
    EXPECT_LT((quat_to_rotvec(rotvec_to_quat(phi)) - phi).norm(), 1e-13);
    const Eigen::Matrix3d R = rotvec_to_matrix(phi);
    EXPECT_LT((R * phi - phi).norm(), 1e-13);  // the axis is fixed
  }
  const Eigen::Vector3d tiny(1e-10, -2e-10, 3e-10);
  EXPECT_LT((quat_to_rotvec(rotvec_to_quat(tiny)) - tiny).norm(), 1e-24);
}

// The series inside rotvec_to_quat (angles below 0.1 rad) and sincos_offset (offsets below 0.1
// rad) against libm in long double, on both sides of the switch to libm and at large angles.
TEST(Kinematics, SeriesAgreeWithLibmToDoublePrecision) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double scales[] = {1e-12, 1e-6, 1e-3, 0.02, 0.0999, 0.1001, 0.5};
  double worst_q = 0.0, worst_sc = 0.0;
  for (const double scale : scales)
    for (int k = 0; k < 200; ++k) {
      const Eigen::Vector3d phi = scale * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
      const long double a = std::sqrt(static_cast<long double>(phi.squaredNorm()));
      const long double ws = a > 0 ? std::sin(a / 2) / a : 0.5L;
      const Eigen::Quaterniond q = rotvec_to_quat(phi);
      double e = std::abs(static_cast<double>(q.w() - std::cos(a / 2)));
      for (int i = 0; i < 3; ++i) e = std::max(e, std::abs(static_cast<double>(q.vec()[i] - ws * phi[i])));
      worst_q = std::max(worst_q, e);

      const double base = 1e3 * unit(rng), d = scale * unit(rng);
      const SinCos sc = sincos_offset(SinCos{std::sin(base), std::cos(base)}, d);
      const long double t = static_cast<long double>(base) + d;
      worst_sc = std::max({worst_sc, std::abs(static_cast<double>(sc.s - std::sin(t))),
                           std::abs(static_cast<double>(sc.c - std::cos(t)))});
    }
  std::printf("[measured] worst |error|: rotvec_to_quat %.2e, sincos_offset %.2e\n", worst_q, worst_sc);
  EXPECT_LT(worst_q, 4e-16);   // a few units in the last place of numbers up to 1
  EXPECT_LT(worst_sc, 4e-16);
}

// Target 5: encoder-derived rates and accelerations against the profile
TEST(Encoder, DerivedRatesMatchTheProfile) {
  const Profile p(two_axis_scheme(), 200.0);
  EncoderDifferentiator d;
  EncoderRates r;
  const double h = 0.05;
  d.push(0.0, wrap_pi(p.at(0.0).theta_x), wrap_pi(p.at(0.0).theta_z), r);
  double max_mean = 0.0, max_rate = 0.0, max_acc = 0.0;
  for (int k = 1; k * h <= 200.0; ++k) {
    const double t = k * h;
    const GimbalState g = p.at(t);
    ASSERT_TRUE(d.push(t, wrap_pi(g.theta_x), wrap_pi(g.theta_z), r));
    // the mean rate is the exact integral of the profile rate over the interval
    const GimbalState g0 = p.at(t - h);
    max_mean = std::max(max_mean, std::abs(r.mean_rate_x - (g.theta_x - g0.theta_x) / h));
    EXPECT_NEAR(r.at_end.theta_z, g.theta_z, 1e-9);  // unwrapped
    // away from kinks the end-point estimates are exact for piecewise-linear rates
    if (p.next_breakpoint(t - 2.5 * h) > t) {
      max_rate = std::max({max_rate, std::abs(r.at_end.rate_x - g.rate_x), std::abs(r.at_end.rate_z - g.rate_z)});
      max_acc = std::max({max_acc, std::abs(r.at_end.accel_x - g.accel_x), std::abs(r.at_end.accel_z - g.accel_z)});
    }
  }
  std::printf("[measured] encoder differentiation: mean-rate error %.2e rad/s, rate error %.2e rad/s, "
              "accel error %.2e rad/s^2 (away from kinks)\n", max_mean, max_rate, max_acc);
  EXPECT_LT(max_mean, 1e-11);
  EXPECT_LT(max_rate, 1e-9);
  EXPECT_LT(max_acc, 1e-7);
}

}  // namespace
}  // namespace rins::rotation
