#include "filter/offline/report.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "models/earth.hpp"
#include "models/units.hpp"

namespace rins::filter {
namespace {

constexpr double kSigmaUniformAngle = std::numbers::pi / std::numbers::sqrt3;  // σ of an angle uniform on the circle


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

template <class L>
CalibrationVectorT<L> true_residual(const CalibrationTruth& truth, const models::ImuParameters& prior) {
  models::ImuParameters t = truth.parameters;
  if (truth.gyro_bias) t.gyro_bias = *truth.gyro_bias;
  if (truth.accel_bias) t.accel_bias = *truth.accel_bias;
  return calibration_residual<L>(t, prior);
}

ReportUnit report_unit(const CalState& s) {
  switch (s.q) {
    case Quantity::GyroBias: return {"deg/h", units::kDegPerHourToRadPerS};
    case Quantity::AccelBias: return {"ug", units::kMicroGToMPerS2};
    case Quantity::InstallAngle: return {"arcsec", units::kArcsecToRad};
    case Quantity::LeverArm: return {"mm", units::kMmToM};
    case Quantity::GyroScale: return {"ppm", units::kPpmToRatio};
    case Quantity::AccelScale: return {"ppm", units::kPpmToRatio};
  }
  return {"", 1.0};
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

template <class L>
std::vector<CalibrationRow> calibration_table(const EstimateT<L>& estimate, const StateMatrix<L>& P,
                                              const models::ImuParameters& prior,
                                              const std::optional<CalibrationTruth>& truth,
                                              const InitialSigma* initial) {
  using Cal = CalibrationVectorT<L>;
  const Cal est = estimated_residual(estimate, prior);
  const Cal sigma = estimate.sigma.template tail<L::kCal>();
  std::optional<Cal> tru;
  if (truth) tru = true_residual<L>(*truth, prior);

  std::vector<CalibrationRow> rows;
  const auto add = [&](std::string name, const char* unit, int k, double scale) {
    rows.push_back({std::move(name), unit, tru ? std::optional<double>((*tru)[k] / scale) : std::nullopt,
                    est[k] / scale, sigma[k] / scale, false,
                    initial != nullptr ? std::optional<double>(
                                             initial_sigma(*initial, L::cal_states[static_cast<std::size_t>(k)]) / scale)
                                       : std::nullopt});
  };
  for (int k = 6; k < L::kCal; ++k) {  // every state but the six biases (common_head<L>)
    const ReportUnit u = report_unit(L::cal_states[static_cast<std::size_t>(k)]);
    add(std::string(L::state_names[static_cast<std::size_t>(L::kNav + k)]), u.name, k, u.si);
  }

  const auto add_polar = [&](LeverArm which, const char* suffix, int accel) {
    const int ky = cal_index<L>(Quantity::LeverArm, accel, 1), kz = cal_index<L>(Quantity::LeverArm, accel, 2);
    if (ky < 0 || kz < 0) return;
    Eigen::Matrix2d cov;
    cov << P(L::kNav + ky, L::kNav + ky), P(L::kNav + ky, L::kNav + kz), P(L::kNav + kz, L::kNav + ky),
        P(L::kNav + kz, L::kNav + kz);
    const PolarLeverArm e = to_polar(which, Eigen::Vector2d(est[ky], est[kz]), cov);
    std::optional<PolarLeverArm> t;
    if (tru) t = to_polar(which, Eigen::Vector2d((*tru)[ky], (*tru)[kz]));
    rows.push_back({std::string("R_") + suffix, "mm", t ? std::optional<double>(t->R / units::kMmToM) : std::nullopt, e.R / units::kMmToM,
                    e.sigma_R / units::kMmToM, false, std::nullopt});
    rows.push_back({std::string("theta_") + suffix, "deg", t ? std::optional<double>(t->theta / units::kDegToRad) : std::nullopt,
                    e.theta / units::kDegToRad, e.sigma_theta / units::kDegToRad, true, std::nullopt});
  };
  add_polar(LeverArm::Y, "ay", 1);
  add_polar(LeverArm::Z, "az", 2);

  constexpr const char* kXyz[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i)
    add(std::string("gyro_drift_") + kXyz[i], "deg/h", cal_index<L>(Quantity::GyroBias, i), units::kDegPerHourToRadPerS);
  for (int i = 0; i < 3; ++i)
    add(std::string("accel_bias_") + kXyz[i], "ug", cal_index<L>(Quantity::AccelBias, i), units::kMicroGToMPerS2);
  return rows;
}

#define RINS_REPORT_LAYOUT(Lay)                                                                                   \
  template CalibrationVectorT<Lay> true_residual<Lay>(const CalibrationTruth&, const models::ImuParameters&);    \
  template std::vector<CalibrationRow> calibration_table<Lay>(const EstimateT<Lay>&, const StateMatrix<Lay>&,    \
                                                              const models::ImuParameters&,                     \
                                                              const std::optional<CalibrationTruth>&,          \
                                                              const InitialSigma*);
RINS_REPORT_LAYOUT(PaperLayout)
RINS_REPORT_LAYOUT(FullLayout)
RINS_REPORT_LAYOUT(FullGyroScaleLayout)
RINS_REPORT_LAYOUT(FullScaleLayout)
#undef RINS_REPORT_LAYOUT

}  // namespace rins::filter
