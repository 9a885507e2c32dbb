#pragma once
// Sensor compensation (docs/DESIGN.md §3.1): raw IMU increments corrected with the current
// calibration — gyro drift and scale/misalignment, accelerometer bias and scale factor, installation matrix and
// the lever arms (using ω and ω̇ of the IMU from the encoders) — so that the mechanization
// integrates the specific force at the rotation centre O.

#include <array>

#include <Eigen/Core>

#include "models/imu_model.hpp"
#include "rotation/encoder.hpp"

namespace rins::nav {

/// Increments over (t − dt, t] after compensation: angle increment of s (rad) and velocity
/// increment of the specific force at O (m/s), both in s.
struct CompensatedIncrement {
  double t = 0.0;
  double dt = 0.0;
  Eigen::Vector3d dtheta = Eigen::Vector3d::Zero();
  Eigen::Vector3d dvel = Eigen::Vector3d::Zero();
};

/// Motion of s over one interval, as the lever-arm terms need it (rad/s, rad/s^2, in s).
/// The lever-arm velocity increment of a point r over the interval is exactly
///   ∫ (ω̇ × r + ω × (ω × r)) dt = (ω_end − ω_start) × r + dt (W − tr(W) I) r,  W = ww_mean,
/// so the tangential part needs the rates at the two ends and the centripetal part the mean of
/// ω ωᵀ over the interval — not the square of the mean rate, which misses dt·Var(ω).
struct IntervalMotion {
  Eigen::Vector3d w_mean = Eigen::Vector3d::Zero();   ///< mean inertial rate of s over the interval
  Eigen::Vector3d w_start = Eigen::Vector3d::Zero();  ///< inertial rate at t − dt
  Eigen::Vector3d w_end = Eigen::Vector3d::Zero();    ///< inertial rate at t
  Eigen::Matrix3d ww_mean = Eigen::Matrix3d::Zero();  ///< (1/dt) ∫ ω ωᵀ dt over the interval, rad²/s²
};

/// The gimbal part of the motion from the encoders, plus the Earth rate seen in s (taken as
/// constant over the interval). Within the interval each gimbal angle is the cubic (Hermite)
/// through the encoder angles at both ends with the differentiator's rates there
/// (rotation/encoder.hpp), exact while the gimbal's angle is a quadratic over the samples the
/// rates come from (rest, cruise, constant acceleration); ww_mean integrates ω ωᵀ of it with a
/// 4-point Gauss–Legendre rule (exact for that cubic at constant θ_z).
IntervalMotion interval_motion(const rotation::EncoderRates& enc, const Eigen::Vector3d& w_ie_s);

/// The interval mean of K(ω, ω̇) = [ω̇]× + [ω]×² (models::lever_arm_matrix): 
/// [(ω_end − ω_start)/dt]× + W − tr(W) I with W = ww_mean, so that dt·K̄ r is the exact
/// lever-arm velocity increment of r (what the error model integrates over the interval).
Eigen::Matrix3d mean_lever_arm_matrix(const IntervalMotion& motion, double dt);

/// What a calibration's compensation is made of (and the exact linearization of the sensor
/// errors needs, filter/error_model.hpp): f̂ = Ĉ_a_s ([(f̃_i − ∇̂_i)/(1 + k̂_i)] − [û_i·K r̂_i]),
/// ω̂ = Ĝ (ω̃ − ε̂).
struct CompensationTerms {
  Eigen::Matrix3d C_s_a = Eigen::Matrix3d::Identity();     ///< installation matrix (rows û_i)
  Eigen::Matrix3d C_a_s = Eigen::Matrix3d::Identity();     ///< its inverse
  Eigen::Matrix3d gyro_inv = Eigen::Matrix3d::Identity();  ///< Ĝ = (I + K̂_g)⁻¹
  Eigen::Vector3d accel_gain_inv = Eigen::Vector3d::Ones();  ///< 1 / (1 + k̂_i) per accelerometer
  std::array<Eigen::Vector3d, 3> lever_arm{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
};
CompensationTerms compensation_terms(const models::ImuParameters& calibration);

class SensorCompensator {
 public:
  explicit SensorCompensator(const models::ImuParameters& calibration);
  void set_calibration(const models::ImuParameters& calibration);
  const models::ImuParameters& calibration() const { return cal_; }
  /// The calibration's derived terms (compensation_terms of calibration()).
  const CompensationTerms& terms() const { return terms_; }

  /// Compensate raw increments. `motion` gives ω and ω̇ for the lever-arm terms.
  void apply(double t, double dt, const Eigen::Vector3d& dtheta_raw, const Eigen::Vector3d& dvel_raw,
             const IntervalMotion& motion, CompensatedIncrement& out) const;

  /// The lever-arm velocity increment of accelerometer i over the interval, ∫ u_i·K r_i dt,
  /// with the calibration's u_i and r_i (m/s).
  double lever_arm_increment(int i, const IntervalMotion& motion, double dt) const;

 private:
  models::ImuParameters cal_;
  CompensationTerms terms_;
};

}  // namespace rins::nav
