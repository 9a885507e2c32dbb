// filter/offline/report: the calibration table, the paper's polar form of the lever arms and its σ.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Cholesky>

#include "filter/offline/report.hpp"
#include "models/units.hpp"

namespace rins::test {
namespace {

using filter::LeverArm;
using L = filter::DefaultLayout;

TEST(Report, PolarFormMatchesPaperEq20Definitions) {
  const Eigen::Vector2d ry(0.015, -0.010);  // (r_y·e_y, r_y·e_z), the shipped scenario's y accelerometer
  const filter::PolarLeverArm y = filter::to_polar(LeverArm::Y, ry);
  EXPECT_NEAR(y.R * std::sin(y.theta), -ry.x(), 1e-15);  // R_ay sin θ_ay = −(r_y·e_y)
  EXPECT_NEAR(y.R * std::cos(y.theta), ry.y(), 1e-15);   // R_ay cos θ_ay = r_y·e_z
  EXPECT_NEAR(y.R, 0.018028, 1e-6);
  const Eigen::Vector2d rz(-0.012, 0.022);
  const filter::PolarLeverArm z = filter::to_polar(LeverArm::Z, rz);
  EXPECT_NEAR(z.R * std::cos(z.theta), -rz.x(), 1e-15);  // R_az cos θ_az = −(r_z·e_y)
  EXPECT_NEAR(z.R * std::sin(z.theta), -rz.y(), 1e-15);  // R_az sin θ_az = −(r_z·e_z)
  EXPECT_NEAR(z.R, 0.025060, 1e-6);
}

TEST(Report, PolarFormRoundTripsInEveryQuadrant) {
  for (const LeverArm which : {LeverArm::Y, LeverArm::Z})
    for (int k = 0; k < 16; ++k) {
      const double a = -3.0 + 0.4 * k;
      const Eigen::Vector2d r = 0.02 * Eigen::Vector2d(std::cos(a), 0.7 * std::sin(a));
      const filter::PolarLeverArm p = filter::to_polar(which, r);
      EXPECT_GT(p.theta, -std::numbers::pi);
      EXPECT_LE(p.theta, std::numbers::pi);
      const Eigen::Vector2d back = filter::from_polar(which, p.R, p.theta);
      EXPECT_NEAR((back - r).norm(), 0.0, 1e-16) << "k = " << k;
    }
}

// σ of R and θ from the linearized polar transform against a Monte Carlo of the 2x2 Gaussian.
TEST(Report, PolarSigmaMatchesMonteCarlo) {
  const Eigen::Vector2d r(0.015, -0.010);
  Eigen::Matrix2d cov;
  const double sa = 3e-4, sb = 5e-4, rho = 0.4;
  cov << sa * sa, rho * sa * sb, rho * sa * sb, sb * sb;
  const Eigen::Matrix2d Lc = cov.llt().matrixL();
  for (const LeverArm which : {LeverArm::Y, LeverArm::Z}) {
    const filter::PolarLeverArm p = filter::to_polar(which, r, cov);
    std::mt19937_64 rng(42);
    std::normal_distribution<double> n;
    constexpr int kDraws = 100000;
    double sR = 0, sR2 = 0, sT = 0, sT2 = 0;
    for (int i = 0; i < kDraws; ++i) {
      const filter::PolarLeverArm d = filter::to_polar(which, r + Lc * Eigen::Vector2d(n(rng), n(rng)));
      const double dtheta = std::remainder(d.theta - p.theta, 2.0 * std::numbers::pi);
      sR += d.R;
      sR2 += d.R * d.R;
      sT += dtheta;
      sT2 += dtheta * dtheta;
    }
    const double sdR = std::sqrt(sR2 / kDraws - (sR / kDraws) * (sR / kDraws));
    const double sdT = std::sqrt(sT2 / kDraws - (sT / kDraws) * (sT / kDraws));
    EXPECT_NEAR(p.sigma_R / sdR, 1.0, 0.02);
    EXPECT_NEAR(p.sigma_theta / sdT, 1.0, 0.02);
  }
}

TEST(Report, AngleSigmaIsCappedWhereTheArmIsUnknown) {
  const filter::PolarLeverArm p =
      filter::to_polar(LeverArm::Y, Eigen::Vector2d(1e-6, 0.0), Eigen::Matrix2d::Identity() * 1e-4);
  EXPECT_NEAR(p.sigma_theta, std::numbers::pi / std::numbers::sqrt3, 1e-12);
}

TEST(Report, TableRowsUnitsAndTruth) {
  models::ImuParameters prior, cal, truth;
  prior.install.beta_ax = 20.0 * units::kArcsecToRad;
  prior.install.beta_ay = -40.0 * units::kArcsecToRad;
  prior.lever_arm[1] = Eigen::Vector3d(0, 0.001, 0.0);
  cal = prior;
  cal.install.beta_ax += -5.0 * units::kArcsecToRad;
  cal.install.beta_ay += 12.0 * units::kArcsecToRad;
  cal.lever_arm[1] += Eigen::Vector3d(0.0, 0.015, -0.010);
  cal.lever_arm[2] = Eigen::Vector3d(0.0, -0.012, 0.022);
  cal.gyro_bias = Eigen::Vector3d(0.03, -0.03, 0.01) * units::kDegToRad / 3600.0;
  cal.accel_bias = Eigen::Vector3d(50, -50, 20) * 9.80665e-6;
  truth = cal;
  truth.install.beta_ax += 0.5 * units::kArcsecToRad;

  filter::Estimate e;
  e.calibration = cal;
  e.error_state.setZero();
  filter::Matrix P = filter::Matrix::Identity() * 1e-10;
  P.diagonal().segment<2>(L::dbeta.idx).setConstant(std::pow(0.25 * units::kArcsecToRad, 2));
  e.sigma = P.diagonal().cwiseSqrt();

  filter::CalibrationTruth t{truth, Eigen::Vector3d(0.02, 0.0, 0.0) * units::kDegToRad / 3600.0, std::nullopt};
  const auto rows = filter::calibration_table(e, P, prior, t);
  const char* names[] = {"dbeta_ax",     "dbeta_ay",     "lever_y_y",    "lever_y_z",    "lever_z_y",
                         "lever_z_z",    "R_ay",         "theta_ay",     "R_az",         "theta_az",
                         "gyro_drift_x", "gyro_drift_y", "gyro_drift_z", "accel_bias_x", "accel_bias_y",
                         "accel_bias_z"};
  ASSERT_EQ(rows.size(), std::size(names));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].name, names[i]);
    EXPECT_TRUE(rows[i].truth.has_value());
  }
  EXPECT_EQ(rows[0].unit, "arcsec");
  EXPECT_NEAR(rows[0].estimate, -5.0, 1e-9);
  EXPECT_NEAR(*rows[0].truth, -4.5, 1e-9);
  EXPECT_NEAR(rows[0].sigma, 0.25, 1e-9);
  EXPECT_NEAR(*rows[0].error(), -0.5, 1e-9);
  EXPECT_NEAR(rows[1].estimate, 12.0, 1e-9);
  EXPECT_EQ(rows[2].unit, "mm");
  EXPECT_NEAR(rows[2].estimate, 15.0, 1e-9);  // residual to the prior's 1 mm
  EXPECT_NEAR(rows[3].estimate, -10.0, 1e-9);
  EXPECT_NEAR(rows[6].estimate, std::hypot(15.0, 10.0), 1e-9);
  EXPECT_EQ(rows[7].unit, "deg");
  EXPECT_TRUE(rows[7].angle);
  EXPECT_NEAR(rows[7].estimate, std::atan2(-15.0, -10.0) / units::kDegToRad, 1e-9);
  EXPECT_NEAR(rows[8].estimate, std::hypot(12.0, 22.0), 1e-9);
  EXPECT_EQ(rows[10].unit, "deg/h");
  EXPECT_NEAR(rows[10].estimate, 0.03, 1e-12);
  EXPECT_NEAR(*rows[10].truth, 0.02, 1e-12);  // the current true drift, given
  EXPECT_NEAR(*rows[11].truth, 0.0, 1e-12);    // the whole current vector replaces the constant part
  EXPECT_EQ(rows[13].unit, "ug");
  EXPECT_NEAR(rows[13].estimate, 50.0, 1e-9);
  EXPECT_NEAR(*rows[15].truth, 20.0, 1e-9);  // no current bias given: the constant part

  EXPECT_FALSE(filter::calibration_table(e, P, prior)[0].truth.has_value());
}

TEST(Report, AngleErrorsWrap) {
  filter::CalibrationRow r{"theta_ay", "deg", 179.0, -179.0, 1.0, true, std::nullopt};
  EXPECT_NEAR(*r.error(), 2.0, 1e-12);
  r.angle = false;
  EXPECT_NEAR(*r.error(), -358.0, 1e-12);
}

TEST(Report, OpenLoopErrorStateCountsInTheEstimate) {
  models::ImuParameters prior;
  filter::Estimate e;
  e.calibration = prior;
  e.error_state.setZero();
  e.error_state[L::dbeta.idx + 1] = 3.0 * units::kArcsecToRad;
  e.error_state[L::lever_z.idx] = 0.004;
  const filter::CalibrationVector r = filter::estimated_residual(e, prior);
  EXPECT_NEAR(r[L::dbeta.idx + 1 - L::kNav], 3.0 * units::kArcsecToRad, 1e-18);
  EXPECT_NEAR(r[L::lever_z.idx - L::kNav], 0.004, 1e-18);
}

}  // namespace
}  // namespace rins::test
