#pragma once
// The public API of the real-time core: what a host links (rins::filter) to run the online
// calibration of a dual-axis RINS inside its own navigation software. One object, fed one raw
// sample at a time; SI units throughout (rad, m, s, m/s, m/s²); frames as in docs/DESIGN.md §1:
// n = East-North-Up at the rotation centre O, s = the IMU sensor frame carried by the gimbals,
// b = the base (x right, y forward, z up).
//
// Nothing here reads a file or knows YAML, CSV or a command line: the host fills EngineConfig
// in code. The real-time calls (push, set_stationary, update_velocity, update_position,
// estimate, model) are noexcept and allocate nothing, also when they refuse an input; failures
// are status codes. Construction, save() and restore() allocate and may throw.
//
//   rins::filter::Engine engine(config, first_sample);   // first_sample: the initial epoch t0
//   for (each sample) {
//     engine.set_stationary(host_says_still);            // ZUPTs only while the base is still
//     if (engine.push(sample) != rins::filter::PushStatus::Ok) { ... }
//     if (gnss_fix) engine.update_velocity(v_enu, sigma);
//   }
//   const rins::filter::Estimate e = engine.estimate();  // e.calibration: what to compensate with

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "filter/alignment.hpp"
#include "filter/calibration_filter.hpp"
#include "filter/state_layout.hpp"
#include "models/geodesy.hpp"
#include "models/imu_model.hpp"
#include "models/imu_sample.hpp"
#include "nav/initial_state.hpp"

namespace rins::filter {

/// Everything the engine needs, as plain values.
struct EngineConfig {
  FilterConfig filter;           ///< noise model, initial σ, update rates, gate (calibration_filter.hpp)
  models::ImuParameters prior;   ///< the calibration compensated at the start (drift, bias, installation, lever arms)
  models::Site site;             ///< surveyed position of O and attitude of the base C_b^n
  /// Offsets put on the initial navigation state (computed − true); zero for a host whose site
  /// attitude is its best knowledge. The simulated scenarios set them to test convergence.
  nav::InitialErrors initial_errors;
};

/// Whether the filter's model fits the data so far (the ZUPT innovations).
struct ModelVerdict {
  enum class Fit : std::uint8_t {
    TooEarly,    ///< fewer than kMinZupts ZUPTs made: no verdict yet
    Fits,        ///< NIS mean inside its band and the gate's rejection fraction below kMaxRejected
    DoesNotFit,  ///< the NIS mean is outside its band, or the gate rejects too many ZUPTs
  };
  static constexpr std::uint64_t kMinZupts = 100;
  /// The gate at 16.27 rejects 0.1 % of the ZUPTs of a consistent filter; ten times that is a
  /// model that does not describe the data.
  static constexpr double kMaxRejected = 0.01;
  /// The NIS-mean band is centred on the mean of χ²(3) truncated at the gate (what a consistent
  /// filter's accepted ZUPTs give) and is the wider of 3.29 standard errors of that mean (99.9 %
  /// two-sided, for white innovations) and ±kNisTolerance of it: a covariance that is off by a few
  /// per cent is still a model that fits (`rins consistency` tests that finer), one that is off by
  /// more is not.
  static constexpr double kBandSigmas = 3.29;
  static constexpr double kNisTolerance = 0.05;

  Fit fit = Fit::TooEarly;
  std::uint64_t zupts = 0;          ///< ZUPTs made (accepted + rejected by the gate)
  double rejected_fraction = 0.0;   ///< rejected by the gate / made
  double nis_mean = 0.0;            ///< mean NIS of the accepted ZUPTs (3 dof: about 2.98 when consistent, gate 16.27)
  double nis_low = 0.0, nis_high = 0.0;  ///< the band of nis_mean
  /// Static text naming what failed ("" when it fits): for the host's log.
  const char* reason = "";
};
/// "fits", "does not fit", "too early".
const char* to_string(ModelVerdict::Fit f) noexcept;
/// The verdict from a filter's statistics and its gate (no gate: the rejection test is skipped).
ModelVerdict model_verdict(const FilterStats& stats, double gate_chi2) noexcept;

class Engine {
 public:
  /// Starts at the initial epoch `first` (its encoder angles give the initial attitude of s with
  /// the site's C_b^n; its increments are not used). Throws std::invalid_argument naming the
  /// field when the configuration is impossible.
  Engine(const EngineConfig& config, const models::ImuSample& first);
  /// Starts where an alignment ended (filter/alignment.hpp), for a host that does not know the
  /// base attitude: the aligner's filter continues, with the attitude and covariance of the
  /// alignment, from the last sample of its window (config.site's attitude and
  /// config.initial_errors are not used). `config.filter` must be the configuration the aligner
  /// ran with. Throws std::invalid_argument when the aligner is not done (its phase and failure
  /// in the message) or its configuration differs.
  ///
  ///   rins::filter::Aligner aligner(config.filter, config.prior, config.site.position, {.window_s = 120}, first);
  ///   while (!aligner.done()) { if (aligner.phase() == AlignPhase::Failed) ...; (void)aligner.push(next_sample); }
  ///   rins::filter::Engine engine(config, std::move(aligner));
  Engine(const EngineConfig& config, Aligner&& aligner);

  /// One raw sample: increments over (t_prev, t] in s, encoder angles at t. A refused sample
  /// (PushStatus::NonFiniteSample, TimeNotIncreasing) leaves the engine as it was.
  [[nodiscard]] PushStatus push(const models::ImuSample& sample) noexcept { return filter_.push(sample); }
  /// The host's stationarity flag: true (the default) = the base stands still, ZUPTs at every
  /// due epoch; false = moving, no ZUPT until it is set again.
  void set_stationary(bool still) noexcept { filter_.set_stationary(still); }
  /// External velocity of O (ENU, m/s) with σ per component (m/s), valid at the last sample.
  [[nodiscard]] UpdateStatus update_velocity(const Eigen::Vector3d& v_n, const Eigen::Vector3d& sigma) noexcept {
    return filter_.update_velocity(v_n, sigma);
  }
  /// External position of O (geodetic) with σ per ENU component (m), valid at the last sample.
  [[nodiscard]] UpdateStatus update_position(const models::Geodetic& p, const Eigen::Vector3d& sigma) noexcept {
    return filter_.update_position(p, sigma);
  }

  /// The calibration now in force (prior + estimated residuals) with σ of the error state.
  Estimate estimate() const { return filter_.estimate(); }
  /// The estimated residuals (compensated − prior) of the calibration states, in layout order
  /// from Layout::kNav (state_names()), SI.
  CalibrationVector calibration_residual() const noexcept;
  /// Covariance of the error state, layout order (Layout::kSize square), SI.
  const Matrix& covariance() const noexcept { return filter_.covariance(); }
  const FilterStats& stats() const noexcept { return filter_.stats(); }
  /// The navigation state of O (attitude q_s^n, velocity ENU, position) after the last sample.
  const nav::NavState& nav_state() const noexcept { return filter_.nav_state(); }
  ModelVerdict model() const noexcept { return model_verdict(filter_.stats(), filter_.config().gate_chi2); }
  /// The last failed covariance health check (failed = false when none).
  const HealthRecord& last_health() const noexcept { return filter_.last_health(); }
  /// Names of the error-state components, layout order (e.g. "dbeta_ax", "lever_y_y").
  static std::span<const std::string_view> state_names() noexcept;

  /// A binary snapshot of the whole engine (see CalibrationFilter::save) to resume after a reboot.
  std::vector<std::uint8_t> save() const { return filter_.save(); }
  /// The engine continued bit-identically from save(). `config` must be the one it ran with;
  /// throws std::invalid_argument naming the reason for a snapshot that does not match.
  static Engine restore(const EngineConfig& config, std::span<const std::uint8_t> snapshot);

  const EngineConfig& config() const noexcept { return config_; }
  /// The filter underneath, for what this header does not expose.
  const CalibrationFilter& filter() const noexcept { return filter_; }

 private:
  Engine(const EngineConfig& config, CalibrationFilter&& filter);
  EngineConfig config_;
  CalibrationFilter filter_;
};

}  // namespace rins::filter
