#pragma once
// IMU error model (docs/DESIGN.md §2.1). The same deterministic parameter set describes the
// truth of the simulator and the "calibrated beforehand" prior that navigation compensates with;
// the residuals (truth − prior) are what the filter estimates.

#include <array>

#include <Eigen/Core>

namespace rins::models {

/// The six small installation angles of the accelerometers (paper Eq 8), rad.
struct InstallationAngles {
  double beta_ax = 0.0;   ///< x accelerometer axis tilted towards s-z (row x: +beta_ax on z)
  double beta_ay = 0.0;   ///< y accelerometer axis tilted towards s-z (row y: −beta_ay on z)
  double alpha_ax = 0.0;  ///< x axis towards s-y (row x: −alpha_ax on y)
  double alpha_ay = 0.0;  ///< y axis towards s-x (row y: +alpha_ay on x)
  double delta_azx = 0.0; ///< z axis towards s-y (row z: +delta_azX on y)
  double delta_azy = 0.0; ///< z axis towards s-x (row z: +delta_azY on x)
};

/// C_s^a of paper Eq 8: row i is the sensitive axis u_i of accelerometer i in s.
Eigen::Matrix3d installation_matrix(const InstallationAngles& a);

/// Deterministic sensor parameters, in the sensor frame s, SI units.
struct ImuParameters {
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();        ///< constant drift ε, rad/s
  Eigen::Matrix3d gyro_scale_misalignment = Eigen::Matrix3d::Zero();  ///< K_g: ω̃ = (I + K_g) ω
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();       ///< ∇ per accelerometer, m/s^2
  /// Scale-factor error k_i of accelerometer i, dimensionless: its output is
  /// (1 + k_i)·(u_i · f at accelerometer i) + ∇_i (+ noise).
  Eigen::Vector3d accel_scale = Eigen::Vector3d::Zero();
  InstallationAngles install;
  /// Position r_i of accelerometer i (x, y, z) in s relative to the rotation centre O, m.
  std::array<Eigen::Vector3d, 3> lever_arm{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                           Eigen::Vector3d::Zero()};
};

/// Stochastic part of the truth (all ≥ 0; zero switches a term off).
struct ImuNoise {
  double gyro_arw = 0.0;                  ///< angle random walk, rad/√s
  double gyro_bias_instability = 0.0;     ///< σ of a first-order Gauss–Markov drift, rad/s
  double gyro_bias_corr_time_s = 3600.0;  ///< its correlation time, s
  double gyro_rate_random_walk = 0.0;     ///< drift random walk, rad/s/√s
  double accel_vrw = 0.0;                 ///< velocity random walk, m/s/√s
  double accel_bias_instability = 0.0;    ///< σ of a first-order Gauss–Markov bias, m/s^2
  double accel_bias_corr_time_s = 3600.0; ///< s
  double accel_random_walk = 0.0;         ///< bias random walk, m/s^2/√s
  double encoder_resolution_rad = 0.0;    ///< encoder quantum; 0 = ideal encoders
};

/// Output of accelerometer i for the specific force at O and the inertial rate of s
/// (docs/DESIGN.md §2.1): (1 + k_i) u_i · (f_O + ω̇ × r_i + ω × (ω × r_i)), m/s^2, with k_i =
/// p.accel_scale[i] and u_i row i of C_s_to_a; without bias and noise.
double accelerometer_output(const ImuParameters& p, const Eigen::Matrix3d& C_s_to_a, int i,
                            const Eigen::Vector3d& f_O_s, const Eigen::Vector3d& w_is_s,
                            const Eigen::Vector3d& dw_is_s);

/// K(ω, ω̇) = [ω̇]x + [ω]x[ω]x: the lever-arm acceleration of a point at r is K r.
Eigen::Matrix3d lever_arm_matrix(const Eigen::Vector3d& w_is_s, const Eigen::Vector3d& dw_is_s);

}  // namespace rins::models
