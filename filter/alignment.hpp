#pragma once
// Alignment of a base at rest whose attitude is not known (docs/DESIGN.md §3.6): a coarse
// analytic alignment (nav::CoarseAlignment: gravity and Earth rate in the base frame, TRIAD) over
// the first part of a window of S seconds, then a fine alignment over the rest of it: the online
// calibration filter of the layout (its states: attitude, velocity, position errors, gyro drift,
// accelerometer bias and the layout's calibration states), started at the end of the coarse part
// from the coarse attitude with the coarse alignment's covariance and aided by ZUPTs, which makes
// it a gyrocompass (a heading error φ_U tilts the platform at −Ω cos φ φ_U about East, seen in the
// north velocity). The gimbals may turn throughout: the encoder angles carry the samples to b.
// The two parts use disjoint samples, so the covariance handed on counts every sample once. At
// the end of the window the same filter continues as the calibration filter (release()), or its
// attitude goes to free navigation.

#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "filter/calibration_filter.hpp"
#include "models/earth.hpp"
#include "models/imu_model.hpp"
#include "models/imu_sample.hpp"
#include "nav/alignment.hpp"

namespace rins::filter {

struct AlignmentConfig {
  double window_s = 0.0;         ///< S, seconds of rest from the first sample (> 0)
  double coarse_fraction = 0.25;  ///< the coarse part of the window, (0, 1)
  /// The covariance handed from the coarse to the fine part is this many times the analytic σ of
  /// nav::coarse_alignment_sigma (the coarse attitude is a linearization point; a wider σ costs
  /// nothing but a slower start).
  double coarse_sigma_factor = 3.0;
  /// The unit is moving when a 1 s mean of f^b lies further than this from the window mean (m/s²).
  double max_block_deviation_m_s2 = 0.02;
  /// ... or when |ω_ie^b| differs from the Earth rate by more than this fraction of it (the base
  /// turns, or the gyros cannot see the Earth rate)
  double max_earth_rate_error = 0.5;
  /// ... or when |f^b| differs from normal gravity by more than this fraction of it
  double max_gravity_error = 0.01;
  /// ... or when the gate rejects more than this fraction of the fine part's ZUPTs
  double max_rejected_zupts = 0.01;
  /// Gyrocompassing needs the horizontal Earth rate: |latitude| up to this (rad)
  double max_abs_latitude_rad = 80.0 * 3.14159265358979323846 / 180.0;
};
/// Throws std::invalid_argument naming the field when a value is impossible.
void validate(const AlignmentConfig& a);

enum class AlignPhase : std::uint8_t { Coarse, Fine, Done, Failed };

/// Why an alignment failed (AlignPhase::Failed).
enum class AlignFailure : std::uint8_t {
  None,
  Moving,             ///< a 1 s mean of the specific force moved beyond max_block_deviation_m_s2
  NotGravity,         ///< |f^b| is not normal gravity within max_gravity_error
  NotEarthRate,       ///< |ω_ie^b| is not the Earth rate within max_earth_rate_error
  ZuptsRejected,      ///< the fine part's gate rejected more than max_rejected_zupts of its ZUPTs
  FilterUnhealthy,    ///< a covariance check of the fine part failed
};
/// A static sentence for the failure ("the base moved during the coarse alignment: ...").
const char* to_string(AlignFailure f) noexcept;

/// What the alignment found.
struct AlignmentResult {
  double t_start = 0.0, t_coarse = 0.0, t_end = 0.0;  ///< window start, end of the coarse part, end, s
  Eigen::Matrix3d C_b_n_coarse = Eigen::Matrix3d::Identity();
  Eigen::Vector3d coarse_sigma = Eigen::Vector3d::Zero();  ///< φ σ handed to the fine part (E, N, U), rad
  Eigen::Vector3d f_b = Eigen::Vector3d::Zero();           ///< coarse: mean specific force in b, m/s²
  Eigen::Vector3d w_ie_b = Eigen::Vector3d::Zero();        ///< coarse: Earth rate in b, rad/s
  double block_deviation_m_s2 = 0.0;                       ///< coarse: see CoarseAlignment
  nav::NavState state;                                     ///< fine: the navigation state at t_end
  /// fine: the compensation at t_end (prior + the filter's residuals). At rest without rotation a
  /// tilt and a horizontal accelerometer error are one to the accelerometers; the fine filter
  /// splits them by their prior σ, so the attitude levels the specific force only together with
  /// this compensation: free navigation takes both.
  models::ImuParameters calibration;
  Eigen::Matrix3d C_b_n = Eigen::Matrix3d::Identity();     ///< fine: base attitude at t_end
  Eigen::Matrix3d P_phi = Eigen::Matrix3d::Zero();         ///< fine: covariance of φ (ENU), rad²
  nav::BaseAngles angles;                                  ///< heading, pitch, roll of C_b_n
  Eigen::Vector3d angles_sigma = Eigen::Vector3d::Zero();  ///< their 1σ from P_phi, rad
  std::uint64_t zupts_accepted = 0, zupts_rejected = 0;    ///< fine part
};

/// The alignment over layout L (FilterConfig::layout must be L::kind).
template <class L>
class AlignerT {
 public:
  /// `prior`: the compensation; `site`: the surveyed position of O; `first`: the initial epoch.
  /// Throws std::invalid_argument on an impossible configuration (either one).
  AlignerT(const FilterConfig& cfg, const models::ImuParameters& prior, const models::Geodetic& site,
           const AlignmentConfig& align, const models::ImuSample& first);

  /// One raw sample. Refuses (PushStatus) a non-finite sample or one whose time does not increase,
  /// leaving the aligner as it was. After Done or Failed it refuses nothing and does nothing.
  [[nodiscard]] PushStatus push(const models::ImuSample& sample) noexcept;

  AlignPhase phase() const noexcept { return phase_; }
  bool done() const noexcept { return phase_ == AlignPhase::Done; }
  AlignFailure failure() const noexcept { return failure_; }
  /// Complete when done(); after a failure, what was found up to it.
  const AlignmentResult& result() const noexcept { return result_; }
  /// The fine part's filter (present from AlignPhase::Fine on).
  const std::optional<CalibrationFilterT<L>>& filter() const noexcept { return filter_; }
  /// The filter, to continue as the calibration filter from t_end (precondition: done()).
  CalibrationFilterT<L> release() && { return std::move(*filter_); }
  const AlignmentConfig& config() const noexcept { return align_; }

 private:
  void start_fine(const models::ImuSample& s) noexcept;
  void finish() noexcept;
  void fail(AlignFailure f) noexcept {
    failure_ = f;
    phase_ = AlignPhase::Failed;
  }

  FilterConfig cfg_;
  models::ImuParameters prior_;
  models::Geodetic site_;
  AlignmentConfig align_;
  nav::CoarseAlignment coarse_;
  std::optional<CalibrationFilterT<L>> filter_;
  AlignmentResult result_;
  AlignPhase phase_ = AlignPhase::Coarse;
  AlignFailure failure_ = AlignFailure::None;
  double t_last_;
  double last_enc_x_ = 0.0, last_enc_z_ = 0.0;
};

using Aligner = AlignerT<DefaultLayout>;

}  // namespace rins::filter
