#include "filter/offline/report.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "models/earth.hpp"
#include "models/units.hpp"

namespace rins::filter {
namespace {

using L = DefaultLayout;

constexpr double kSigmaUniformAngle = std::numbers::pi / std::numbers::sqrt3;  // σ of an angle uniform on the circle

/// Index of a calibration block inside CalibrationVector.
template <Block B>
constexpr int cal(int k = 0) {
  return B.idx - L::kNav + k;
}

/// (R cos θ, R sin θ) = M r for the lever arm of `which` (a signed permutation, M⁻¹ = Mᵀ).
Eigen::Matrix2d polar_map(LeverArm which) {
  Eigen::Matrix2d M;
  if (which == LeverArm::Y)
    M << 0.0, 1.0, -1.0, 0.0;  // R cos θ = r_y·e_z, R sin θ = −r_y·e_y
  else
    M << -1.0, 0.0, 0.0, -1.0;  // R cos θ = −r_z·e_y, R sin θ = −r_z·e_z
  return M;
}

}  // namespace

CalibrationVector true_residual(const CalibrationTruth& truth, const models::ImuParameters& prior) {
  models::ImuParameters t = truth.parameters;
  if (truth.gyro_bias) t.gyro_bias = *truth.gyro_bias;
  if (truth.accel_bias) t.accel_bias = *truth.accel_bias;
  return calibration_residual(t, prior);
}

PolarLeverArm to_polar(LeverArm which, const Eigen::Vector2d& r, const Eigen::Matrix2d& cov) {
  const Eigen::Matrix2d M = polar_map(which);
  const Eigen::Vector2d cs = M * r;  // (R cos θ, R sin θ)
  const Eigen::Matrix2d C = M * cov * M.transpose();
  PolarLeverArm out;
  out.R = cs.norm();
  out.theta = std::atan2(cs.y(), cs.x());
  const double R2 = out.R * out.R;
  const Eigen::RowVector2d dR(cs.x() / out.R, cs.y() / out.R);
  const Eigen::RowVector2d dtheta(-cs.y() / R2, cs.x() / R2);
  out.sigma_R = std::sqrt(std::max(0.0, (dR * C * dR.transpose())(0, 0)));
  out.sigma_theta = std::min(kSigmaUniformAngle, std::sqrt(std::max(0.0, (dtheta * C * dtheta.transpose())(0, 0))));
  return out;
}

Eigen::Vector2d from_polar(LeverArm which, double R, double theta) {
  return polar_map(which).transpose() * Eigen::Vector2d(R * std::cos(theta), R * std::sin(theta));
}

std::optional<double> CalibrationRow::error() const {
  if (!truth) return std::nullopt;
  double e = estimate - *truth;
  if (angle) e = std::remainder(e, 360.0);
  return e;
}

std::vector<CalibrationRow> calibration_table(const Estimate& estimate, const Matrix& P,
                                              const models::ImuParameters& prior,
                                              const std::optional<CalibrationTruth>& truth) {
  const CalibrationVector est = estimated_residual(estimate, prior);
  const CalibrationVector sigma = estimate.sigma.tail<L::kCal>();
  std::optional<CalibrationVector> tru;
  if (truth) tru = true_residual(*truth, prior);

  std::vector<CalibrationRow> rows;
  const auto add = [&](std::string name, const char* unit, int k, double scale) {
    rows.push_back({std::move(name), unit, tru ? std::optional<double>((*tru)[k] / scale) : std::nullopt,
                    est[k] / scale, sigma[k] / scale, false});
  };
  add("dbeta_ax", "arcsec", cal<L::dbeta>(0), units::kArcsecToRad);
  add("dbeta_ay", "arcsec", cal<L::dbeta>(1), units::kArcsecToRad);
  add("lever_y_y", "mm", cal<L::lever_y>(0), units::kMmToM);
  add("lever_y_z", "mm", cal<L::lever_y>(1), units::kMmToM);
  add("lever_z_y", "mm", cal<L::lever_z>(0), units::kMmToM);
  add("lever_z_z", "mm", cal<L::lever_z>(1), units::kMmToM);

  const auto add_polar = [&](LeverArm which, const char* suffix, const Eigen::Matrix2d& cov, int k) {
    const PolarLeverArm e = to_polar(which, est.segment<2>(k), cov);
    std::optional<PolarLeverArm> t;
    if (tru) t = to_polar(which, tru->segment<2>(k));
    rows.push_back({std::string("R_") + suffix, "mm", t ? std::optional<double>(t->R / units::kMmToM) : std::nullopt, e.R / units::kMmToM,
                    e.sigma_R / units::kMmToM, false});
    rows.push_back({std::string("theta_") + suffix, "deg", t ? std::optional<double>(t->theta / units::kDegToRad) : std::nullopt,
                    e.theta / units::kDegToRad, e.sigma_theta / units::kDegToRad, true});
  };
  add_polar(LeverArm::Y, "ay", blk<L::lever_y, L::lever_y>(P), cal<L::lever_y>());
  add_polar(LeverArm::Z, "az", blk<L::lever_z, L::lever_z>(P), cal<L::lever_z>());

  constexpr const char* kXyz[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) add(std::string("gyro_drift_") + kXyz[i], "deg/h", cal<L::gyro_bias>(i), units::kDegPerHourToRadPerS);
  for (int i = 0; i < 3; ++i) add(std::string("accel_bias_") + kXyz[i], "ug", cal<L::accel_bias>(i), units::kMicroGToMPerS2);
  return rows;
}

}  // namespace rins::filter
