#pragma once
// The calibration table of the online filter (docs/DESIGN.md §3.2): the estimated residuals of the
// calibration parameters (compensated value − prior value), their 1σ and, when known, their
// truth (true value − prior value), in report units (arcsec, mm, deg, deg/h, µg). Units are
// converted here, at the edge; nothing here reads or writes a file.
//
// The lever arms are reported in two forms: the state's Cartesian components and the paper's
// polar form (Eq 20, Δa_y = ω² R_ay sin θ_ay − α R_ay cos θ_ay for a turn about X at θ_z = 0),
// which matches the accelerometer model with
//   y accelerometer: R_ay sin θ_ay = −(r_y·e_y),  R_ay cos θ_ay = r_y·e_z
//   z accelerometer: R_az cos θ_az = −(r_z·e_y),  R_az sin θ_az = −(r_z·e_z)
// The σ of R and θ come from linearizing the polar transform of the 2×2 covariance block.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "filter/calibration_filter.hpp"
#include "models/imu_model.hpp"

namespace rins::filter {

/// Which accelerometer's lever arm about X.
enum class LeverArm { Y, Z };

/// The paper's polar form of a lever arm with its 1σ (SI: m, rad; θ in (−π, π]).
struct PolarLeverArm {
  double R = 0.0, theta = 0.0;
  double sigma_R = 0.0, sigma_theta = 0.0;
};

/// Polar form of the lever-arm state `r` = (r·e_y, r·e_z) of accelerometer `which`, with the
/// σ of R and θ from its 2×2 covariance `cov`, linearized. Where R is not known to better than
/// about itself the linearized σ_θ grows without bound; it is capped at π/√3, the σ of an
/// angle uniform on the circle (θ unknown).
PolarLeverArm to_polar(LeverArm which, const Eigen::Vector2d& r, const Eigen::Matrix2d& cov = Eigen::Matrix2d::Zero());
/// The lever-arm state (r·e_y, r·e_z) of accelerometer `which` from its polar form (inverse of to_polar).
Eigen::Vector2d from_polar(LeverArm which, double R, double theta);

/// What is known of the truth of a run.
struct CalibrationTruth {
  models::ImuParameters parameters;  ///< the true parameters (installation, lever arms, constant biases)
  /// The true total gyro drift / accelerometer bias now (with bias instability it differs from
  /// the constant part in `parameters`); unset: the constant part.
  std::optional<Eigen::Vector3d> gyro_bias, accel_bias;
};

/// The true residuals: true values (with the current biases) − prior, in the order of layout L.
template <class L = DefaultLayout>
CalibrationVectorT<L> true_residual(const CalibrationTruth& truth, const models::ImuParameters& prior);

/// One row of the table, in its report unit.
struct CalibrationRow {
  std::string name;             ///< e.g. dbeta_ax, lever_y_z, R_ay, theta_az, gyro_drift_x
  std::string unit;             ///< arcsec, mm, deg, deg/h, ug
  std::optional<double> truth;  ///< true residual
  double estimate = 0.0;        ///< estimated residual
  double sigma = 0.0;           ///< 1σ
  bool angle = false;           ///< an angle in degrees: errors wrap to (−180, 180]
  /// The filter's initial 1σ of the state, when the table was given it (rows of the states only,
  /// not the polar forms): σ/σ₀ says how much the run informed the state (analysis/observability.hpp
  /// classifies it).
  std::optional<double> sigma0;

  /// estimate − truth (wrapped for angles); empty without a truth.
  std::optional<double> error() const;
};

/// The table: every calibration state of the layout but the biases, in layout order and named
/// after it (installation angles [arcsec], lever-arm components [mm], K_g entries [ppm]); for the
/// paper layout dbeta_ax, dbeta_ay, lever_y_y, lever_y_z, lever_z_y, lever_z_z. Then the polar
/// forms R_ay [mm], theta_ay [deg], R_az [mm], theta_az [deg] (of the (y, z) components of the y
/// and z accelerometers' lever arms); gyro_drift_x,y,z [deg/h]; accel_bias_x,y,z [ug]. `P`: the
/// filter's covariance (its calibration blocks give the σ). `initial`: the filter's initial σ,
/// which fills CalibrationRow::sigma0 (nullptr: left empty).
template <class L = DefaultLayout>
std::vector<CalibrationRow> calibration_table(const EstimateT<L>& estimate, const StateMatrix<L>& P,
                                              const models::ImuParameters& prior,
                                              const std::optional<CalibrationTruth>& truth = std::nullopt,
                                              const InitialSigma* initial = nullptr);

/// Report unit of a calibration state: its name and the SI value of one unit.
struct ReportUnit {
  const char* name;
  double si;
};
ReportUnit report_unit(const CalState& s);

}  // namespace rins::filter
