#pragma once
// The paper's backward, velocity-based calibration (Zhang et al. 2015 §4, Eq 21–23; DESIGN.md
// §3.3), the batch baseline of the online filter. Pure computation: it takes, sample by sample,
// the free-inertial velocity error of a stationary run and the encoder data, and fits:
//
//  * Z up or down from the data: the sign of (C_s^n)_Uz, the vertical component of the IMU z
//    axis from the site attitude and the encoder angles (a base with roll 180° or an FRD IMU
//    starts with Z down at θx = 0; DESIGN.md §3.3).
//  * Per period with X at rest and Z up or down, per horizontal axis k ∈ {E, N}, Eq 21 read
//    from the physics (Eq 17–19 is ΔV = ∫ C_s^n ∇ dt):
//      v_k(t) = b_x J_kx(t) + b_y J_ky(t) + Σ_j c_j (t − t_start)^j + Σ_m r_m L_km(t),
//    J_kx = ∫ (C_s^n e_x)_k dt, J_ky = ∫ (C_s^n e_y)_k dt from the period's start, integrated
//    (Simpson) from the encoder angles, C_s^n = C_b^n(site) R_x(θx) R_z(θz). Under one-way
//    rotation θz = ω_r t these are sin θz/ω_r, cos θz/ω_r, ... (Eq 21's A sin ω_r t + B cos ω_r t
//    with A, B = b/ω_r); under the paper's bi-directional rotation they follow the time
//    integrals of cos θz and sin θz, which sin/cos(ω_r t) do not (∫ sin θz alternates humps).
//    (b_x, b_y) is the period's equivalent horizontal accelerometer bias in s (Eq 14–16). The
//    trend is cubic by default (`trend_order`; 1 is the paper's C t + D): the free-inertial
//    Schuler motion bends over a period, and with a linear trend the tilt it carries leaks
//    into b. L are the lever-arm regressors below, with the lever arms of the stage fit held
//    fixed: the Z turns' centripetal term on the y accelerometer (−ω_z² r_y·e_y) would otherwise
//    enter b. The E and N fits each give (b_x, b_y); they are combined by inverse-covariance
//    weighting (the paper's "averaging the x and y fits").
//  * Δβ from the difference of the equivalent biases (Eq 14–16): ∇' = b_U − b_D =
//    [2Δβ_ax g, −2Δβ_ay g] at every Z-down period, b_U interpolated linearly in time between the
//    Z-up periods around it (so a linear bias drift cancels), and the weighted mean over the
//    Z-down periods ("five tests", Table 1). With `bias_calibrated_z_up` (the paper's §3.1
//    reading: the prior bias is the Z-up equivalent bias, so Z up shows nothing and Z down
//    twice the error) ∇' = −b_D from the Z-down periods alone. Both readings recover the truth
//    when the prior bias was so calibrated; only the difference does when it was not.
//  * The lever arms from the velocity stages at the X turns (Eq 20, 22, 23 generalized): over a
//    window from `flip_margin_s` before to `flip_margin_s` after each X turn, per axis,
//      v_k(t) = D + C (t − t_start) + ∫ (C_s^n)_k [m + d f_z^s/g, b_z] dt + Σ_m r_m L_km(t),
//    L_km = Σ over the intervals of (C_s^n e_i)_k (e_iᵀ ∫K dt e_j), (i, j) = (y,y), (y,z), (z,y),
//    (z,z), ∫K dt = [Δω]× + dt [ω̄]×[ω̄]× from the encoder rates (the model of the sensor
//    compensation; for a turn about X it is Eq 20's −α R cos θ + ω² R sin θ: Eq 22's steps at
//    the start and end, Eq 23's ramp in the middle). m = (b_U + b_D)/2 and d = (b_U − b_D)/2 are
//    the horizontal biases of the neighbouring periods (the Δβ part follows f_z^s through the
//    turn). The same equation is applied to the U channel, the free vertical velocity error
//    (Eq 22 on U): the z accelerometer's arm along e_y makes a step ω̇_x r_z·e_y at each edge of
//    the turn, where its axis is vertical, and the horizontal channel barely sees it (its two
//    edges cancel); the vertical stage determines r_z·e_y (DESIGN.md §3.3). The E, N and U
//    equations are weighted by the inverse of their pooled residual variances. b_z, the z accelerometer's equivalent bias, enters the horizontal
//    velocity during an X turn exactly like the centripetal term of r_z·e_z and cannot be
//    separated from it there; the paper's Eq 22–23 assume it calibrated.
//    It is taken from the rest periods' free vertical velocity error (FitInput::dv_up_free):
//    its slope is ±b_z plus what does not flip, and the step ∇' gives 2 b_z (as Eq 14–16 for x
//    and y); without vertical data b_z = 0 and the stages use E and N only. One linear least
//    squares in the four lever-arm components over all stages, a constant and a slope per stage
//    and axis eliminated. The
//    period and stage fits depend on each other (b, the Z-turn centripetal term) and are
//    alternated `iterations` times.
//
// Uncertainty, 1σ: per period and axis a sandwich covariance, A⁻¹(Σ_blocks s_b s_bᵀ)A⁻¹ with
// the least-squares scores of blocks of one full Z turn (the residuals are far from white:
// integrated accelerometer and gyro noise), scaled up when the E and N fits disagree more than
// it says (pooled χ² of their difference); Δβ: propagated through the interpolation and the
// mean, times the Birge ratio √(χ²/ν) of the steps centred on every period about the mean
// (pooled over x and y); lever arms: the formal σ (white residuals) times the pooled scatter
// ratio of the stages solved one by one (4(N − 1) degrees of freedom); b_z like Δβ, from the
// vertical fits' sandwich covariances. How well the stated σ matches the errors, and every
// figure of the fit's accuracy: docs/VALIDATION.md (filter/offline, the paper's fit).
//
// Sign conventions: residuals = truth − prior (the correction to add to the prior), Δβ as in
// paper Eq 8/9 (models::InstallationAngles), lever-arm polar form as in filter/report.hpp.

#include <array>
#include <cstddef>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "filter/offline/report.hpp"
#include "models/geodesy.hpp"
#include "models/imu_sample.hpp"
#include "nav/navigator.hpp"
#include "rotation/scheme.hpp"

namespace rins::filter {

// ---- paper Table 1 and Eq 21 -----------------------------------------------------------------

/// Eq 21 coefficients of one test: v_x = A_x sin ω_r t + B_x cos ω_r t + ..., v_y = A_y sin + B_y cos + ... (m/s).
struct Eq21Coefficients {
  double A_x = 0.0, B_x = 0.0, A_y = 0.0, B_y = 0.0;
};

/// The five tests of paper Table 1 (ω_r = 6°/s).
std::array<Eq21Coefficients, 5> paper_table1();

/// Δβ from Eq 21 coefficients, read as Table 1 must be read to give the paper's final −5.5″ and
/// +12.3″: ΔV = ∫ R_z(ω_r t) ∇' dt (the Z-up modulation of Eq 1–3) with ∇' = Δf^U − Δf^D =
/// [2Δβ_ax g, −2Δβ_ay g] (Eq 16), i.e.
///   A_x = 2Δβ_ax g/ω_r,  B_x = −2Δβ_ay g/ω_r,  A_y = −2Δβ_ay g/ω_r,  B_y = −2Δβ_ax g/ω_r.
/// Relative to Eq 21 as printed, the y row's A and B are swapped (the printed A_y = −2Δβ_ax g/ω_r
/// is Table 1's B_y column) and the Δβ_ay relations change sign; why: docs/VALIDATION.md.
struct Eq21Dbeta {
  double ax_from_x = 0.0, ax_from_y = 0.0;  ///< Δβ_ax from the x fit (A_x) and from the y fit (B_y), rad
  double ay_from_x = 0.0, ay_from_y = 0.0;  ///< Δβ_ay from the x fit (B_x) and from the y fit (A_y), rad
  double ax() const { return 0.5 * (ax_from_x + ax_from_y); }  ///< averaging the x and y fits
  double ay() const { return 0.5 * (ay_from_x + ay_from_y); }
};
Eq21Dbeta dbeta_from_eq21(const Eq21Coefficients& c, double omega_r, double g);
/// The same reading backwards: the coefficients a period with ∇' (from the x fit and from the y
/// fit, [∇'_x, ∇'_y] in m/s²) shows in Table 1's form.
Eq21Coefficients eq21_from_bias_step(const Eigen::Vector2d& nabla_x_fit, const Eigen::Vector2d& nabla_y_fit,
                                     double omega_r);

// ---- the fit ---------------------------------------------------------------------------------

/// One epoch of a free-inertial run on a stationary base.
struct FitInput {
  double t = 0.0;
  /// Velocity error, ENU (computed − true; on a still base the computed velocity itself), m/s.
  Eigen::Vector3d dv_n = Eigen::Vector3d::Zero();
  /// Free vertical velocity error: ∫ (computed − true) vertical specific force dt, m/s (a vertical
  /// channel without feedback). NaN (in any epoch): unknown, the z accelerometer bias is taken as 0.
  double dv_up_free = std::numeric_limits<double>::quiet_NaN();
  rotation::GimbalState gimbal;  ///< unwrapped encoder angles and rates from the encoders (accel unused)
};

/// The epochs of a free-inertial run as fit input: the navigator's velocity error against the
/// true velocity, the free vertical velocity error from its specific force (the true one at rest
/// at `site`), the encoder data.
class FitFeed {
 public:
  explicit FitFeed(const models::Geodetic& site);
  /// The initial epoch, before the navigator's first push.
  const FitInput& start(const nav::Navigator& navigator, const models::ImuSample& first, const Eigen::Vector3d& v_true);
  /// The epoch of the navigator's last push.
  const FitInput& next(nav::Navigator& navigator, const Eigen::Vector3d& v_true);

 private:
  double f_up_;
  FitInput in_;
};

struct FitOptions {
  models::Site site;                  ///< orientation of the base: C_b^n
  double g = 9.8;                     ///< magnitude of the specific force at rest, m/s²
  int trend_order = 3;                ///< polynomial trend per period fit (1: Eq 21's C t + D)
  double flip_margin_s = 5.0;         ///< rest before and after an X turn in its stage window
  bool bias_calibrated_z_up = false;  ///< the prior bias is the Z-up equivalent bias: Δβ from Z down alone
  double min_turn_rad = 6.0;          ///< total Z turn a period needs to be fitted
  int iterations = 4;                 ///< alternations of the period and stage fits
};

/// Options for a base at `site`: g = |normal gravity| there (GeographicLib).
FitOptions fit_options_for(const models::Site& site);

/// The fit of one horizontal axis over one period: (b_x, b_y) and the trend.
struct AxisFit {
  Eigen::Vector2d bias = Eigen::Vector2d::Zero();  ///< m/s²
  Eigen::Matrix2d bias_cov = Eigen::Matrix2d::Zero();
  Eigen::VectorXd trend;  ///< D, C, ...: coefficients of (t − t_start)^j, m/s/s^j
  double rms = 0.0;       ///< residual RMS, m/s
};

struct PeriodFit {
  int index = 0;  ///< order of the period in the run (0 = first)
  bool z_down = false;
  double t_start = 0.0, t_end = 0.0;
  std::size_t samples = 0;
  double omega_r = 0.0;  ///< Z cruise rate, rad/s
  double t_mid() const { return 0.5 * (t_start + t_end); }
  bool fitted = false;  ///< enough Z turn to fit
  AxisFit east, north;
  bool has_vertical = false;                       ///< the free vertical velocity error was given
  double slope_up = 0.0, var_slope_up = 0.0;       ///< its slope (m/s², ±b_z + what does not flip) and variance
  Eigen::Vector2d bias = Eigen::Vector2d::Zero();  ///< E and N fits combined, m/s²
  Eigen::Matrix2d bias_cov = Eigen::Matrix2d::Zero();
  // Z-down periods with a Z-up reference (interpolated between the Z-up periods around it):
  bool has_step = false;
  Eigen::Vector2d nabla = Eigen::Vector2d::Zero();  ///< ∇' = b_U − b_D (Eq 16), combined
  Eq21Coefficients eq21;                            ///< the period in Table 1's form (from the E and N fits)
  double dbeta_ax = 0.0, dbeta_ay = 0.0;            ///< the period's own values, rad (dbeta_from_eq21)
};

/// One stage window (an X turn with its margins).
struct StageFit {
  double t_start = 0.0, t_end = 0.0;  ///< the window
  std::size_t samples = 0;
  bool used = false;                                ///< a Z-up and a Z-down bias were available
  bool solo = false;                                ///< the stage alone determined all five unknowns
  Eigen::Vector4d alone = Eigen::Vector4d::Zero();  ///< r_y·e_y, r_y·e_z, r_z·e_y, r_z·e_z (m)
  double rms = 0.0;                                 ///< residual RMS with the joint solution, m/s
};

struct FitResult {
  std::vector<PeriodFit> periods;
  std::vector<StageFit> stages;

  bool dbeta_valid = false;
  double dbeta_ax = 0.0, dbeta_ay = 0.0;              ///< rad (residual: truth − prior)
  double sigma_dbeta_ax = 0.0, sigma_dbeta_ay = 0.0;  ///< rad
  double period_inflation = 1.0;  ///< of the periods' formal σ, from the disagreement of their E and N fits
  double dbeta_birge = 1.0;       ///< further inflation of the Δβ σ by the scatter of the periods
  int dbeta_dof = 0;

  bool lever_valid = false;
  Eigen::Vector4d lever = Eigen::Vector4d::Zero();  ///< r_y·e_y, r_y·e_z, r_z·e_y, r_z·e_z, m (residual)
  Eigen::Matrix4d lever_cov = Eigen::Matrix4d::Zero();
  PolarLeverArm polar_y, polar_z;           ///< paper Eq 20 form (report.hpp conventions)
  double bias_z = 0.0, sigma_bias_z = 0.0;  ///< z accelerometer equivalent bias (vertical, Z up vs down), m/s²
  int lever_dof = 0;                        ///< stages − 1 (0: formal σ only)

  Eigen::Vector4d sigma_lever() const { return lever_cov.diagonal().cwiseMax(0.0).cwiseSqrt(); }
  /// `prior` with the fitted residuals added (Δβ and lever arms, where valid).
  models::ImuParameters corrected(const models::ImuParameters& prior) const;
};

/// The final values as rows in report units (arcsec, mm, deg, µg), residuals to the prior, with
/// the truth (true − prior) when known: dbeta_ax, dbeta_ay, lever_y_y, lever_y_z, lever_z_y,
/// lever_z_z, R_ay, theta_ay, R_az, theta_az (report.hpp's polar convention), accel_bias_z (b_z).
std::vector<CalibrationRow> fit_table(const FitResult& r, const models::ImuParameters& prior,
                                      const std::optional<CalibrationTruth>& truth = std::nullopt);

/// Streaming fit: push every epoch (the first one only starts the integration), then solve.
/// Memory: a fixed amount per closed period and stage, however long: a period keeps the lower
/// triangles of its E and N Gram matrices and its per-turn blocks of the sandwich covariance
/// reduced to fixed-size sums; a stage its E, N and U Gram matrices with the locals eliminated
/// (lower triangles); plus the per-turn blocks of the open period and the last margin of samples.
/// solve() keeps nothing per stage beyond its result.
class PaperFit {
 public:
  explicit PaperFit(const FitOptions& options);
  ~PaperFit();
  PaperFit(const PaperFit&) = delete;
  PaperFit& operator=(const PaperFit&) = delete;

  /// Throws std::invalid_argument when t does not increase or a value is not finite.
  void push(const FitInput& in);
  /// Solve with the epochs so far (closes the open windows of a copy; push may continue).
  FitResult solve() const;
  const FitOptions& options() const { return opt_; }

 private:
  struct Impl;
  FitOptions opt_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rins::filter
