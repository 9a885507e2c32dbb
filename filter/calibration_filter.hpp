#pragma once
// The online calibration filter (docs/DESIGN.md §3.2): a closed-loop error-state EKF on top of the
// navigation pipeline of nav/, estimating the navigation errors together with the gyro drift,
// the accelerometer bias, Δβ_ax, Δβ_ay and the lever arms of the y and z accelerometers about
// X, from zero-velocity updates (ZUPT) of the rotation centre while the base stands still.
//
// Streaming: construct, then push() one raw sample (increments + encoder angles) at a time and
// read estimate() whenever needed. The host may tell the filter when the base moves
// (set_stationary) and feed external velocity and position fixes of O (update_velocity,
// update_position). push(), set_stationary(), update_velocity() and update_position() are
// noexcept, allocate nothing (also when they refuse an input) and report through status codes.
// save() / restore() snapshot the whole filter to continue it bit-identically elsewhere.

#include <cstdint>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "filter/ekf.hpp"
#include "filter/error_model.hpp"
#include "filter/gap_noise.hpp"
#include "filter/propagation.hpp"
#include "filter/layout_ops.hpp"
#include "filter/state_layout.hpp"
#include "models/imu_model.hpp"
#include "models/imu_sample.hpp"
#include "nav/navigator.hpp"

namespace rins::filter {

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
  double dbeta = 1e-4;          ///< Δβ_ax, Δβ_ay, rad
  double lever_arm = 0.05;      ///< every lever-arm component of the layout, m
  double install_angle = 1e-4;  ///< α_ax, α_ay, δ_azX, δ_azY (layout full), rad
  double gyro_scale = 1e-4;     ///< every entry of K_g (layouts full_gyro_scale, full_scale), dimensionless
  double accel_scale = 1e-4;    ///< every accelerometer scale-factor error k_i (layout full_scale), dimensionless
};

struct FilterConfig {
  /// The error-state layout (state_layout.hpp); a CalibrationFilterT<L> needs L::kind here.
  LayoutKind layout = LayoutKind::Paper;
  ProcessNoise noise;
  InitialSigma initial;
  double propagation_rate_hz = 10.0;  ///< covariance propagation; 0 = every sample
  double zupt_rate_hz = 10.0;         ///< ZUPT updates; 0 = every sample
  double zupt_sigma_m_s = 1e-4;       ///< σ of each ZUPT component
  /// NIS threshold of a ZUPT and, by default, of an external fix (3 dof; 16.27 = 99.9 %); 0 = no gate
  double gate_chi2 = 16.27;
  /// A ZUPT is skipped at a sample where the encoder-derived angular acceleration of a gimbal
  /// jumped by more than this (rad/s²; 0 = never skip): see compensation_unreliable() in the .cpp.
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
/// Initial σ of calibration state `s` (SI: rad/s, m/s², rad, m, 1) from `i`.
double initial_sigma(const InitialSigma& i, const CalState& s);
/// P at the start: diag of the squared initial sigmas.
template <class L = DefaultLayout>
StateMatrix<L> initial_covariance(const FilterConfig& cfg);
/// Diagonal of the continuous process noise Q (per second).
template <class L = DefaultLayout>
StateVector<L> continuous_noise(const FilterConfig& cfg);
/// Apply an error state (computed − true for navigation, true − compensated for calibration) to
/// a navigation state and a compensation: the closed-loop feedback.
template <class L = DefaultLayout>
void apply_correction(const StateVector<L>& dx, nav::NavState& state, models::ImuParameters& calibration);

/// The calibration states of the layout, in layout order (SI).
template <class L>
using CalibrationVectorT = Eigen::Matrix<double, L::kCal, 1>;
using CalibrationVector = CalibrationVectorT<DefaultLayout>;

/// The residual `value − prior` of every calibration state of the layout (L::cal_states), in
/// layout order, SI.
template <class L = DefaultLayout>
CalibrationVectorT<L> calibration_residual(const models::ImuParameters& value, const models::ImuParameters& prior) {
  return parameters_of<L>(value) - parameters_of<L>(prior);
}

/// Outcome of CalibrationFilter::push().
enum class PushStatus : std::uint8_t {
  Ok,                   ///< sample consumed; every covariance check passed
  NonFiniteSample,      ///< refused: t, an increment or an encoder angle is NaN or infinite
  TimeNotIncreasing,    ///< refused: t is not after the last sample's time
  CovarianceUnhealthy,  ///< sample consumed, but a covariance check failed while processing it
                        ///< (see CalibrationFilter::last_health(); the filter keeps running)
};
/// Static name of a status ("ok", "non-finite sample", ...).
const char* to_string(PushStatus s) noexcept;
/// Whether push() consumed the sample (Ok or CovarianceUnhealthy). A refused sample leaves the
/// filter exactly as it was.
constexpr bool consumed(PushStatus s) { return s == PushStatus::Ok || s == PushStatus::CovarianceUnhealthy; }

/// Outcome of an external fix (CalibrationFilter::update_velocity / update_position).
enum class UpdateStatus : std::uint8_t {
  Accepted,             ///< applied (and fed back in closed loop); the covariance checks passed
  GateRejected,         ///< its NIS exceeded the gate; the filter is unchanged apart from the
                        ///< pending covariance step (see update_velocity) and the stats
  SingularInnovation,   ///< the innovation covariance is not positive definite or the NIS is
                        ///< not finite; not applied
  NonFiniteInput,       ///< refused: a measurement or σ component is NaN or infinite; filter unchanged
  InvalidSigma,         ///< refused: a σ component is not > 0; filter unchanged
  CovarianceUnhealthy,  ///< applied, but a covariance check failed afterwards (see last_health())
};
const char* to_string(UpdateStatus s) noexcept;
constexpr bool applied(UpdateStatus s) { return s == UpdateStatus::Accepted || s == UpdateStatus::CovarianceUnhealthy; }

/// Where a covariance health check is made.
enum class HealthStage : std::uint8_t { Propagation, Zupt, KnownPosition, VelocityFix, PositionFix };
const char* to_string(HealthStage s) noexcept;

/// A failed covariance health check, as a fixed-size record (no text in the real-time path).
struct HealthRecord {
  bool failed = false;  ///< false: no check has failed so far (the other fields are meaningless)
  HealthStage where = HealthStage::Propagation;
  double t = 0.0;                      ///< time of the last pushed sample when it failed, s
  bool non_finite = false;             ///< P has a NaN or infinite entry
  bool non_positive_diagonal = false;  ///< a variance is <= 0
};
/// "covariance unhealthy after <where> at t = <t>: <what failed>"; empty when !r.failed.
/// Allocates: call it outside the real-time path.
std::string format(const HealthRecord& r);

struct FilterStats {
  std::uint64_t samples = 0;
  std::uint64_t propagations = 0;
  std::uint64_t zupt_accepted = 0;
  std::uint64_t zupt_rejected = 0;
  /// ZUPTs not made because the lever-arm compensation of that sample is unreliable (the
  /// sample just after a jump of a gimbal's angular acceleration; see CalibrationFilter)
  std::uint64_t zupt_skipped = 0;
  /// ZUPTs not made because the host said the base was moving (set_stationary(false))
  std::uint64_t zupt_not_stationary = 0;
  std::uint64_t position_accepted = 0;  ///< known-position updates (cfg.known_position)
  std::uint64_t position_rejected = 0;
  std::uint64_t velocity_fix_accepted = 0;  ///< external velocity fixes (update_velocity)
  std::uint64_t velocity_fix_rejected = 0;  ///< by the gate or a singular innovation
  std::uint64_t position_fix_accepted = 0;  ///< external position fixes (update_position)
  std::uint64_t position_fix_rejected = 0;
  std::uint64_t health_failures = 0;  ///< covariance checks that failed (reported, never fatal)
  // the last ZUPT (accepted or not): for consistency tests and tuning
  double last_zupt_t = 0.0;
  double last_zupt_nis = 0.0;
  Eigen::Vector3d last_zupt_innovation = Eigen::Vector3d::Zero();  ///< r = v̂ − 0, m/s
  bool last_zupt_accepted = false;
  /// Σ over accepted ZUPTs of −½ (rᵀS⁻¹r + log det S + 3 log 2π): the innovation log-likelihood
  /// (prediction-error decomposition) of the run so far.
  double log_likelihood = 0.0;
  /// Σ of the NIS of the accepted ZUPTs (for the model verdict: its mean is 3 when the model fits)
  double zupt_nis_sum = 0.0;
};

/// Calibration estimates at one instant: the values the compensation now uses and the σ of
/// the error state about them.
template <class L>
struct EstimateT {
  double t = 0.0;
  models::ImuParameters calibration;  ///< total compensated values (prior + estimated residuals)
  StateVector<L> sigma;               ///< √diag(P), SI, layout order
  StateVector<L> error_state;         ///< δx not yet fed back (zero in closed loop)
};
using Estimate = EstimateT<DefaultLayout>;

/// The estimated residuals: compensated values − prior, plus the part of the error state not
/// yet fed back (zero in closed loop).
template <class L>
CalibrationVectorT<L> estimated_residual(const EstimateT<L>& estimate, const models::ImuParameters& prior) {
  return calibration_residual<L>(estimate.calibration, prior) + estimate.error_state.template tail<L::kCal>();
}

/// Sees the filter's linear model as it runs (for the offline smoothers): every covariance step
/// and every ZUPT with its measurement z = v̂ of O (the true velocity being zero). External
/// fixes and known-position updates are not reported.
template <class L>
class StepObserverT {
 public:
  virtual ~StepObserverT() = default;
  virtual void on_step(const ErrorStepT<L>& step) = 0;
  virtual void on_zupt(double t, const Eigen::Vector3d& z, double sigma_m_s, bool accepted) = 0;
};
using StepObserver = StepObserverT<DefaultLayout>;

/// The filter over layout L (state_layout.hpp); FilterConfig::layout must be L::kind.
template <class L>
class CalibrationFilterT {
 public:
  using Layout = L;
  using Vector = StateVector<L>;
  using Matrix = StateMatrix<L>;
  using NavRows = NavRowsT<L>;
  using ErrorStep = ErrorStepT<L>;
  using ErrorStepBuilder = ErrorStepBuilderT<L>;
  using Estimate = EstimateT<L>;
  using StepObserver = StepObserverT<L>;

  /// `initial`: navigation state at the first sample's time; `first`: the initial epoch;
  /// `prior`: the calibration compensated at the start; `site`: the surveyed position of O
  /// (used by the known-position update). Throws std::invalid_argument on an invalid config.
  CalibrationFilterT(const FilterConfig& cfg, const nav::NavState& initial, const models::ImuSample& first,
                    const models::ImuParameters& prior, const models::Geodetic& site);

  /// Process one raw sample: navigate, accumulate the error model, and at the due epochs
  /// propagate the covariance and make a ZUPT (unless the host said the base moves, or the
  /// sample follows a kink of a gimbal's angular acceleration) and the known-position update.
  /// A refused sample (NonFiniteSample, TimeNotIncreasing) leaves the filter exactly as it was.
  [[nodiscard]] PushStatus push(const models::ImuSample& sample) noexcept;

  /// Bridge a gap of a log (docs/DESIGN.md §3.5): `bridged` are the estimates of the samples
  /// lost after the last pushed one (nav::bridge_gap, equally spaced by h), to be followed by a
  /// push() of the first sample after the gap. Each is navigated and enters the error model as
  /// a pushed sample does, with no ZUPT and no known-position update among them (a ZUPT falling
  /// due inside the gap is made at the next pushed sample); after the last one the covariance is
  /// propagated and inflated by the error of the estimate, gap_variance (filter/gap_noise.hpp)
  /// with |ω| and |f| bounded by the bridged samples, on the attitude and velocity variances
  /// (per axis; the step's Qd carries it, so an observer sees it). Refused (the filter unchanged)
  /// when a sample is not finite or the times do not increase; an empty span is a no-op (Ok).
  /// The ZUPTs of the next 3 pushed samples are withheld (counted in stats().zupt_skipped): their
  /// encoder-derived gimbal rates still rest on bridged encoder angles.
  [[nodiscard]] PushStatus push_bridged(std::span<const models::ImuSample> bridged, const GapBounds& bounds) noexcept;

  /// The host's view of the base: true (the default) = standing still, ZUPTs at every due epoch;
  /// false = moving, no ZUPT and no known-position update (counted in stats().zupt_not_stationary),
  /// while the covariance keeps propagating. Takes effect from the next pushed sample.
  void set_stationary(bool stationary) noexcept { stationary_ = stationary; }
  bool stationary() const noexcept { return stationary_; }

  /// Gate value meaning "use cfg.gate_chi2" for the fixes below (so does any negative value);
  /// 0 disables the gate.
  static constexpr double kConfigGate = -1.0;
  /// External velocity fix: the velocity of the rotation centre O relative to the Earth, ENU,
  /// m/s, with independent σ per component (m/s, > 0), valid at the time of the last pushed
  /// sample. The covariance steps accumulated since the last propagation are propagated first
  /// (also when the fix is then gated out). Gated on its NIS (3 dof) against `gate_chi2`
  /// (kConfigGate: cfg.gate_chi2; 0: no gate); fed back at once in closed loop. Counted in
  /// stats().velocity_fix_*.
  [[nodiscard]] UpdateStatus update_velocity(const Eigen::Vector3d& v_n_m_s, const Eigen::Vector3d& sigma_m_s,
                               double gate_chi2 = kConfigGate) noexcept;
  /// External position fix of O (geodetic, WGS-84 height) with σ per ENU component (m, > 0),
  /// valid at the time of the last pushed sample; otherwise as update_velocity. The residual is
  /// the computed minus the fixed position in local ENU metres about the fix. Counted in
  /// stats().position_fix_*.
  [[nodiscard]] UpdateStatus update_position(const models::Geodetic& p, const Eigen::Vector3d& sigma_enu_m,
                               double gate_chi2 = kConfigGate) noexcept;

  /// A versioned little-endian binary snapshot of the whole mutable state (navigation pipeline,
  /// compensation, covariance, error state, the covariance step being accumulated, stats, the
  /// stationary flag, ...) and of the configuration, with a checksum. The observer is not saved.
  std::vector<std::uint8_t> save() const;
  /// A filter that continues bit-identically from a snapshot of save(). `cfg` must equal the
  /// configuration it was saved with. Throws std::invalid_argument naming the reason on a
  /// snapshot that is too short, has the wrong magic, version or state size, a bad checksum or
  /// trailing bytes, or was saved with a different configuration.
  static CalibrationFilterT restore(const FilterConfig& cfg, std::span<const std::uint8_t> snapshot);

  /// Replace the attitude block of P (φ, ENU, rad²) and its cross-covariances (set to zero) at the
  /// start, before the first push(): a covariance from an alignment (filter/alignment.hpp). `P_phi`
  /// must be symmetric positive definite (the caller checks).
  void set_initial_attitude_covariance(const Eigen::Matrix3d& P_phi);

  Estimate estimate() const;
  /// The calibration in force (estimate().calibration, without the rest of the estimate).
  const models::ImuParameters& calibration() const { return nav_.compensator().calibration(); }
  /// The error state δx (estimate().error_state; zero after every reset when feedback is on).
  const Vector& error_state() const { return dx_; }
  const FilterStats& stats() const { return stats_; }
  const Matrix& covariance() const { return P_; }
  const nav::NavState& nav_state() const { return nav_.state(); }
  const models::ImuParameters& prior() const { return prior_; }
  const FilterConfig& config() const { return cfg_; }
  /// Time of the last pushed sample (of the first epoch before any), s.
  double time() const { return t_last_; }
  /// Attach an observer (not owned; nullptr detaches). It is called from push() and from the
  /// covariance step that an external fix makes first.
  void set_observer(StepObserver* observer) { observer_ = observer; }
  /// The last failed health check (failed = false when none failed).
  const HealthRecord& last_health() const { return health_; }
  /// format(last_health()): allocates, for reports.
  std::string health_message() const { return format(health_); }
  /// The message of the std::invalid_argument the filter used to throw for a refused sample:
  /// "calibration filter: ..." (empty for a consumed one). Call it right after the refusing
  /// push(), before the next sample. Allocates.
  std::string refusal_message(PushStatus status, const models::ImuSample& sample) const;

 private:
  PushStatus step(const models::ImuSample& sample, bool updates, const GapVariance* inflation) noexcept;
  void propagate(const GapVariance* inflation = nullptr);
  bool zupt();
  bool known_position_update();
  template <Block B>
  UpdateStatus selector_update(const Eigen::Vector3d& r, const Eigen::Vector3d& sigma, double gate, HealthStage where);
  /// p − ref in local ENU metres about ref (the residual of the position updates)
  Eigen::Vector3d enu_offset(const models::Geodetic& ref, const models::Geodetic& p) const;
  void inject();
  bool check(HealthStage where);
  bool compensation_unreliable() const;
  // The snapshot's list of members (after the configuration), for save() and restore().
  template <class A, class Self>
  static void io_members(A& a, Self& f, nav::Navigator::Snapshot& nav, typename ErrorStepBuilder::Snapshot& steps);

  FilterConfig cfg_;
  models::ImuParameters prior_;
  models::Geodetic site_;
  nav::Navigator nav_;
  Matrix P_;
  Vector dx_;
  ErrorStepBuilder steps_{Vector::Zero()};
  ErrorStep step_;
  StepObserver* observer_ = nullptr;
  double since_zupt_ = 0.0;
  Eigen::Matrix3d C_prev_;
  models::earth::Local earth_;
  FilterStats stats_;
  HealthRecord health_;
  bool unhealthy_now_ = false;  // a check failed during the current push or fix
  bool stationary_ = true;
  NavRows scratch_;
  double t_last_;
  // The encoder estimates of the previous sample, for the ZUPT skip rule (compensation_unreliable
  // in the .cpp explains it).
  rotation::GimbalState gimbal_before_;
  // Pushed samples after a bridged gap whose ZUPT is withheld: the encoder rates of the lever-arm
  // compensation come from a cubic through the last four encoder angles (nav/navigator.hpp), which
  // holds bridged (interpolated) angles for kGapHoldSamples samples after the gap.
  static constexpr int kGapHoldSamples = 3;
  int gap_hold_ = 0;
};

using CalibrationFilter = CalibrationFilterT<DefaultLayout>;

/// push() for callers outside the real-time path that want the old exception: throws
/// std::invalid_argument with f.refusal_message() when the sample is refused.
template <class L>
void push_or_throw(CalibrationFilterT<L>& f, const models::ImuSample& sample);

}  // namespace rins::filter
