#pragma once
// Truth simulator of a dual-axis RINS on a stationary base (docs/DESIGN.md §2). It produces IMU
// increments (angle and velocity, in s, over (t − dt, t]) and encoder angles at t, together
// with the true state. The increments integrate the true motion with Gauss–Legendre quadrature
// on pieces split at every discontinuity of the rotation profile (and, under a servo lag,
// geometrically along its exponential tails: rotation::Profile::next_cut), so they are exact to
// round-off; sensor errors are added on top.

#include <array>
#include <cstdint>
#include <random>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "models/earth.hpp"
#include "models/geodesy.hpp"
#include "models/imu_model.hpp"
#include "models/imu_sample.hpp"
#include "rotation/scheme.hpp"

namespace rins::models {

/// True state at a sample's time.
struct TruthState {
  double t = 0.0;
  Eigen::Quaterniond q_s_n = Eigen::Quaterniond::Identity();  ///< s → n
  Eigen::Vector3d v_n = Eigen::Vector3d::Zero();              ///< velocity of O, ENU, m/s
  Geodetic position;                                          ///< of O
  rotation::GimbalState gimbal;
  Eigen::Vector3d gyro_bias_s = Eigen::Vector3d::Zero();      ///< total drift during the interval, rad/s
  Eigen::Vector3d accel_bias_s = Eigen::Vector3d::Zero();     ///< total bias during the interval, m/s^2
  /// True installation angles and accelerometer positions during the interval: those of
  /// SimulatorConfig::truth, moved by SimulatorConfig::drift when it is active. Filled by the
  /// simulator only (truth.csv does not carry them; its reader leaves them zero).
  InstallationAngles install;
  std::array<Eigen::Vector3d, 3> lever_arm{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                           Eigen::Vector3d::Zero()};
};

/// A short excursion of the base: it moves at constant velocity `speed_m_s` along `direction_n`
/// (ENU) for `duration_s` starting at `start_s`, with smooth (cosine) start and stop of
/// `ramp_s` each. Used to test that the ZUPT gate rejects a bump.
struct BaseMotion {
  double start_s = 0.0;
  double duration_s = 0.0;
  double ramp_s = 0.5;
  double speed_m_s = 0.0;
  Eigen::Vector3d direction_n = Eigen::Vector3d::UnitX();
  bool active() const { return duration_s > 0.0 && speed_m_s != 0.0; }
};

/// Slow drift of the true calibration parameters that the online filter estimates (continuous
/// self-calibration): the installation angles beta_ax, beta_ay (whose residuals are Δβ_ax,
/// Δβ_ay) and the lever-arm components (r_y·e_y, r_y·e_z), (r_z·e_y, r_z·e_z) of the y and z
/// accelerometers. Each follows a random walk p_k = p_{k−1} + q √dt n_k from its value in
/// SimulatorConfig::truth, held over each sample's interval like the bias processes, with
/// n_k ~ N(0, 1) from a generator of its own (`seed`; a stream apart from SimulatorConfig::seed's
/// even when the two are equal), so the sensor noise is the same with and without drift. This is
/// the filter's own model of a random-walk calibration state (ProcessNoise::dbeta_rw,
/// lever_arm_rw). Densities finite and >= 0; all zero (the default) = constant truth, the output
/// unchanged bit for bit.
struct TruthDrift {
  double beta_ax_rw = 0.0;                                ///< rad/√s
  double beta_ay_rw = 0.0;                                ///< rad/√s
  Eigen::Vector2d lever_y_rw = Eigen::Vector2d::Zero();   ///< of (r_y·e_y, r_y·e_z), m/√s
  Eigen::Vector2d lever_z_rw = Eigen::Vector2d::Zero();   ///< of (r_z·e_y, r_z·e_z), m/√s
  std::uint64_t seed = 1;
  bool active() const {
    return beta_ax_rw != 0.0 || beta_ay_rw != 0.0 || !lever_y_rw.isZero(0.0) || !lever_z_rw.isZero(0.0);
  }
};

struct SimulatorConfig {
  Site site;
  double rate_hz = 20.0;
  double duration_s = 3600.0;
  std::uint64_t seed = 1;
  rotation::Scheme scheme;
  ImuParameters truth;
  ImuNoise noise;
  BaseMotion bump;
  TruthDrift drift;
  int quadrature_pieces = 1;  ///< Gauss–Legendre pieces per smooth part of an interval
};

class Simulator {
 public:
  /// The most samples one run may have (a month at 10 kHz is 2.7e10).
  static constexpr double kMaxSamples = 1e11;

  /// Throws std::invalid_argument on an impossible configuration.
  explicit Simulator(const SimulatorConfig& cfg);

  /// Initial epoch t = 0: encoder angles and truth (increments are zero).
  const ImuSample& initial_sample() const { return initial_sample_; }
  const TruthState& initial_truth() const { return initial_truth_; }

  /// Next sample; false when the run is over.
  bool next(ImuSample& sample, TruthState& truth);

  std::size_t num_samples() const { return n_samples_; }
  double dt() const { return dt_; }
  const rotation::Profile& profile() const { return profile_; }
  const SimulatorConfig& config() const { return cfg_; }

  /// True kinematics of s at time t (exposed for tests): attitude, inertial rate in s and its
  /// derivative, specific force at O in s.
  struct Kinematics {
    Eigen::Matrix3d C_s_n;
    Eigen::Vector3d w_is_s, dw_is_s, f_O_s;
    Eigen::Vector3d v_n, a_n;  ///< velocity and acceleration of O relative to the Earth (ENU)
    rotation::GimbalState gimbal;
  };
  Kinematics kinematics(double t) const;
  /// Displacement of O (ENU, m) at time t due to the base motion.
  Eigen::Vector3d displacement_n(double t) const;

 private:
  static const SimulatorConfig& validated(const SimulatorConfig& cfg);
  void integrate(double t0, double t1, Eigen::Vector3d& dtheta, Eigen::Vector3d& dvel) const;
  double quantize(double angle) const;
  void step_drift();
  void fill_parameters(TruthState& truth) const;

  SimulatorConfig cfg_;
  rotation::Profile profile_;
  Eigen::Matrix3d C_b_n_;
  ImuParameters params_;  ///< the true parameters of the current interval (cfg_.truth + drift)
  Eigen::Matrix3d C_s_a_; ///< installation_matrix(params_.install)
  Eigen::Matrix3d gyro_gain_;
  Eigen::Vector3d g_n_, w_ie_n_;
  double dt_;
  std::size_t n_samples_;
  std::size_t k_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::mt19937_64 drift_rng_;
  std::normal_distribution<double> drift_normal_{0.0, 1.0};
  Eigen::Vector3d gyro_gm_ = Eigen::Vector3d::Zero(), gyro_rw_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_gm_ = Eigen::Vector3d::Zero(), accel_rw_ = Eigen::Vector3d::Zero();
  ImuSample initial_sample_;
  TruthState initial_truth_;
};

}  // namespace rins::models
