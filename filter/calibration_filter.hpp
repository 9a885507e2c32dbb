#pragma once
// The online calibration filter (docs/DESIGN.md §3.2): a closed-loop error-state EKF on top of the
// navigation pipeline of nav/, estimating the navigation errors together with the gyro drift,
// the accelerometer bias, Δβ_ax, Δβ_ay and the lever arms of the y and z accelerometers about
// X, from zero-velocity updates (ZUPT) of the rotation centre while the base stands still.
//
// Streaming: construct, then push() one raw sample (increments + encoder angles) at a time and
// read estimates() whenever needed. push() allocates nothing.

#include <cstdint>
#include <numbers>
#include <string>

#include <Eigen/Core>

#include "filter/ekf.hpp"
#include "filter/error_model.hpp"
#include "filter/propagation.hpp"
#include "filter/state_layout.hpp"
#include "models/imu_model.hpp"
#include "models/imu_sample.hpp"
#include "nav/navigator.hpp"

namespace rins::filter {

using Layout = DefaultLayout;

/// Noise of the filter's process model, SI units.
struct ProcessNoise {
  double gyro_arw = 0.0;            ///< rad/√s
  double accel_vrw = 0.0;           ///< m/s/√s
  double gyro_bias_rw = 0.0;        ///< drift random walk, rad/s/√s
  double accel_bias_rw = 0.0;       ///< bias random walk, m/s^2/√s
  double dbeta_rw = 0.0;            ///< Δβ random walk, rad/√s (0 = random constant)
  double lever_arm_rw = 0.0;        ///< lever-arm random walk, m/√s (0 = random constant)
  /// Position-error random walk, m/√s: a small pseudo-noise that keeps the (nearly unobservable
  /// under ZUPTs) position states from making the model stiff; physically negligible.
  double position_rw = 1e-3;
};

/// Initial standard deviations of the error state, SI units.
struct InitialSigma {
  Eigen::Vector3d attitude = Eigen::Vector3d::Constant(1e-5);
  Eigen::Vector3d velocity = Eigen::Vector3d::Constant(1e-3);
  Eigen::Vector3d position = Eigen::Vector3d::Constant(0.1);
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Constant(1e-7);
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Constant(1e-3);
  double dbeta = 1e-4;
  double lever_arm = 0.05;
};

struct FilterConfig {
  ProcessNoise noise;
  InitialSigma initial;
  double propagation_rate_hz = 10.0;  ///< covariance propagation; 0 = every sample
  double zupt_rate_hz = 10.0;         ///< ZUPT updates; 0 = every sample
  double zupt_sigma_m_s = 1e-4;       ///< σ of each ZUPT component
  double gate_chi2 = 16.27;           ///< NIS threshold of a ZUPT (3 dof; 16.27 = 99.9 %); 0 = no gate
  /// A ZUPT is skipped at a sample where the encoder-derived angular acceleration of a gimbal
  /// jumped by more than this (rad/s²; 0 = never skip): see CalibrationFilter.
  double zupt_skip_accel_jump_rad_s2 = std::numbers::pi / 180.0;  // 1°/s²
  bool known_position = false;        ///< also update with the surveyed position of O
  double position_sigma_m = 0.01;
  bool feedback = true;               ///< closed loop: inject and reset after every update
  /// Damp the nominal's vertical channel on the site height (its loop enters F). Off online,
  /// where the ZUPTs aid the vertical channel; on for open-loop recordings, whose free vertical
  /// channel would otherwise diverge and leave the linear regime.
  bool damp_vertical = false;
  double vertical_loop_period_s = 100.0;
};

/// Throws std::invalid_argument naming the field when a value is impossible.
void validate(const FilterConfig& cfg);
/// P at the start: diag of the squared initial sigmas.
Matrix initial_covariance(const FilterConfig& cfg);
/// Diagonal of the continuous process noise Q (per second).
Vector continuous_noise(const FilterConfig& cfg);
/// Apply an error state (computed − true for navigation, true − compensated for calibration) to
/// a navigation state and a compensation: the closed-loop feedback.
void apply_correction(const Vector& dx, nav::NavState& state, models::ImuParameters& calibration);

struct FilterStats {
  std::uint64_t samples = 0;
  std::uint64_t propagations = 0;
  std::uint64_t zupt_accepted = 0;
  std::uint64_t zupt_rejected = 0;
  /// ZUPTs not made because the lever-arm compensation of that sample is unreliable (the
  /// sample just after a jump of a gimbal's angular acceleration; see CalibrationFilter)
  std::uint64_t zupt_skipped = 0;
  std::uint64_t position_accepted = 0;
  std::uint64_t position_rejected = 0;
  std::uint64_t health_failures = 0;  ///< covariance checks that failed (reported, never fatal)
  // the last ZUPT (accepted or not): for consistency tests and tuning
  double last_zupt_t = 0.0;
  double last_zupt_nis = 0.0;
  Eigen::Vector3d last_zupt_innovation = Eigen::Vector3d::Zero();  ///< r = v̂ − 0, m/s
  bool last_zupt_accepted = false;
  /// Σ over accepted ZUPTs of −½ (rᵀS⁻¹r + log det S + 3 log 2π): the innovation log-likelihood
  /// (prediction-error decomposition) of the run so far.
  double log_likelihood = 0.0;
};

/// Calibration estimates at one instant: the values the compensation now uses and the σ of
/// the error state about them.
struct Estimate {
  double t = 0.0;
  models::ImuParameters calibration;  ///< total compensated values (prior + estimated residuals)
  Vector sigma;                       ///< √diag(P), SI, layout order
  Vector error_state;                 ///< δx not yet fed back (zero in closed loop)
};

/// Sees the filter's linear model as it runs (for the offline smoothers): every covariance step
/// and every ZUPT with its measurement z = v̂ of O (the true velocity being zero).
class StepObserver {
 public:
  virtual ~StepObserver() = default;
  virtual void on_step(const ErrorStep& step) = 0;
  virtual void on_zupt(double t, const Eigen::Vector3d& z, double sigma_m_s, bool accepted) = 0;
};

class CalibrationFilter {
 public:
  /// `initial`: navigation state at the first sample's time; `first`: the initial epoch;
  /// `prior`: the calibration compensated at the start; `site`: the surveyed position of O
  /// (used by the known-position update).
  CalibrationFilter(const FilterConfig& cfg, const nav::NavState& initial, const models::ImuSample& first,
                    const models::ImuParameters& prior, const models::Geodetic& site);

  /// Process one raw sample. Throws std::invalid_argument on a non-finite value or a time that
  /// does not increase; the filter is then left exactly as it was.
  void push(const models::ImuSample& sample);

  Estimate estimate() const;
  const FilterStats& stats() const { return stats_; }
  const Matrix& covariance() const { return P_; }
  const nav::NavState& nav_state() const { return nav_.state(); }
  const models::ImuParameters& prior() const { return prior_; }
  const FilterConfig& config() const { return cfg_; }
  /// Attach an observer (not owned; nullptr detaches). It is called from push().
  void set_observer(StepObserver* observer) { observer_ = observer; }
  /// The last failed health check, empty when none failed.
  const std::string& health_message() const { return health_message_; }

 private:
  void propagate();
  bool zupt();
  bool known_position_update();
  void inject();
  void check(const char* where);
  bool compensation_unreliable() const;

  FilterConfig cfg_;
  models::ImuParameters prior_;
  models::Geodetic site_;
  nav::Navigator nav_;
  Matrix P_;
  Vector dx_;
  ErrorStepBuilder steps_{Vector::Zero()};
  ErrorStep step_;
  StepObserver* observer_ = nullptr;
  CompensationTerms comp_terms_;  // of the calibration in force, for the error model
  double since_zupt_ = 0.0;
  Eigen::Matrix3d C_prev_;
  models::earth::Local earth_;
  FilterStats stats_;
  std::string health_message_;
  NavRows scratch_;
  double t_last_;
  // The ZUPT skip rule (docs/DESIGN.md §3.2): the compensated velocity of O carries (ω̂ − ω) × r
  // of each accelerometer, ω̂ the gimbal rate extrapolated from the encoders; it is exact while
  // α is constant and off by about ¼ Δα dt just after a jump Δα, where the error model is off
  // by the same. The ZUPT of a sample whose estimated α of a gimbal changed by more than
  // zupt_skip_accel_jump since the previous sample is skipped. Figures: docs/VALIDATION.md.
  rotation::GimbalState gimbal_before_;  // the encoder estimates of the previous sample
};

}  // namespace rins::filter
