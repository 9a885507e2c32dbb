#pragma once
// Attitude errors: perturb a true attitude by an error φ, and measure φ between two attitudes.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rins::nav {

/// Apply an attitude error φ (rad, ENU, the filter's convention C_s^n_computed = (I − [φ]x) C_s^n)
/// to a true attitude.
Eigen::Quaterniond perturb_attitude(const Eigen::Quaterniond& q_s_n_true, const Eigen::Vector3d& phi_n);

/// Attitude error φ (ENU) of a computed attitude against the truth: (I − [φ]x) ≈ C_computed C_true^T.
Eigen::Vector3d attitude_error(const Eigen::Quaterniond& q_s_n_computed, const Eigen::Quaterniond& q_s_n_true);

}  // namespace rins::nav

#include "models/earth.hpp"
#include "models/imu_model.hpp"
#include "models/imu_sample.hpp"
#include "nav/compensation.hpp"
#include "rotation/encoder.hpp"

namespace rins::nav {

/// Heading, pitch and roll of a base attitude, rad, in the convention of models::Site
/// (C_b^n = R_z(−heading) R_x(pitch) R_y(roll), docs/DESIGN.md §1); heading in [0, 2π),
/// pitch in [−π/2, π/2], roll in (−π, π].
struct BaseAngles {
  double heading_rad = 0.0, pitch_rad = 0.0, roll_rad = 0.0;
};
BaseAngles base_angles(const Eigen::Matrix3d& C_b_n);
/// ∂(heading, pitch, roll)/∂φ at C_b^n for an attitude error φ (ENU, rad) in the convention of
/// perturb_attitude: the Jacobian that carries a covariance of φ to the three angles.
Eigen::Matrix3d base_angles_jacobian(const Eigen::Matrix3d& C_b_n);

/// The coarse (analytic) alignment of a base at rest: over a window the IMU samples, compensated
/// with a calibration (drift, scale, bias, installation, lever arms with the encoder rates) and
/// expressed in the base frame b with the encoder angles (so the gimbals may turn), give the mean
/// specific force f^b (which is −g^b) and the Earth rate ω_ie^b (the inertial rotation of b over
/// the window, from the gyro-integrated attitude of s composed with C_s^b at both ends);
/// C_b^n follows from the double-vector (TRIAD) construction: up = f/|f|, east = ω × up,
/// north = up × east, matched to the same triad of f^n = −g^n and ω_ie^n.
/// push() is noexcept and allocates nothing (for the real-time engine).
class CoarseAlignment {
 public:
  /// `calibration`: what the samples are compensated with; `first`: the initial epoch (its
  /// encoder angles prime the differentiator; its increments are not used).
  CoarseAlignment(const models::ImuParameters& calibration, const models::ImuSample& first);

  /// Add one raw sample (finite values, t after the last; the caller checks).
  void push(const models::ImuSample& sample) noexcept;

  double duration_s() const { return t_last_ - t0_; }
  double start_time() const { return t0_; }
  double last_time() const { return t_last_; }
  /// Mean specific force of O in b over the window, m/s².
  Eigen::Vector3d specific_force_b() const;
  /// Earth rate seen in b, rad/s: rotvec(C_{b(t)}^{b(t0)}) / (t − t0) with b(t0) held inertially.
  Eigen::Vector3d earth_rate_b() const;
  /// Largest distance of a 1 s block mean of f^b from the window mean, m/s² (whole blocks only;
  /// 0 before the second block): what moved the base during the window.
  double max_block_deviation_m_s2() const;
  /// C_b^n by TRIAD at latitude `lat_rad` and height `height_m` (precondition: duration_s() > 0).
  Eigen::Matrix3d C_b_n(double lat_rad, double height_m) const;
  /// Encoder angles of the last sample (for C_s^b there).
  double last_enc_x() const { return enc_x_; }
  double last_enc_z() const { return enc_z_; }

 private:
  SensorCompensator comp_;
  rotation::EncoderDifferentiator diff_;
  rotation::EncoderRates enc_;
  IntervalMotion motion_;
  CompensatedIncrement inc_;
  Eigen::Quaterniond q_s_s0_ = Eigen::Quaterniond::Identity();  // s(t) → s(t0), inertially held
  Eigen::Matrix3d C_s_b0_;                                       // C_s^b at t0
  Eigen::Vector3d dv_b_ = Eigen::Vector3d::Zero();               // Σ ∫ f^b dt
  Eigen::Vector3d block_dv_ = Eigen::Vector3d::Zero();
  // component-wise extremes of the 1 s block means, compared with the window mean at the end
  Eigen::Vector3d block_min_ = Eigen::Vector3d::Constant(1e300), block_max_ = Eigen::Vector3d::Constant(-1e300);
  int blocks_ = 0;
  double t0_, t_last_, block_start_;
  double enc_x_, enc_z_;
};

/// The coarse alignment's 1σ error of φ (E, N, U; rad) over a window of `window_s` seconds at
/// latitude `lat_rad`, from the accelerometer bias σ `accel_bias_sigma` (m/s²), the gyro drift σ
/// `gyro_bias_sigma` (rad/s), the VRW (m/s/√s) and the ARW (rad/√s): the tilt is
/// √((σ_∇/g)² + (VRW/(g√T))²), the heading √((σ_ε/(Ω cos φ))² + (ARW/(Ω cos φ √T))² + (tilt tan φ)²).
Eigen::Vector3d coarse_alignment_sigma(double window_s, double lat_rad, double accel_bias_sigma,
                                       double gyro_bias_sigma, double vrw, double arw);

}  // namespace rins::nav
