#pragma once
// Covariance consistency of the calibration filter by Monte Carlo (docs/DESIGN.md §3.4): N seeded
// truth simulations of one scenario, each with its truth parameters and initial navigation
// errors drawn from the filter's own initial covariance and with fresh sensor noise; per epoch
// the average NEES of the whole state and of every block of the layout against two-sided
// chi-square bounds, the average NIS of the ZUPTs, and the whiteness of the normalized ZUPT
// innovations. Runs are spread over threads (and, by the tools, over MPI ranks: trace_runs,
// pack_trace, reduce_consistency); the result does not depend on their number.
//
// Error convention (that of the filter's error state, so that the cross-covariances of P keep
// their sign): navigation errors are computed − true (φ of nav::attitude_error, v̂ − v, p̂ − p in
// ENU metres); calibration errors are true − compensated, the true drift and bias being the
// simulator's total values at that epoch (constant + Gauss–Markov + random walk).

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <string_view>
#include <vector>

#include "filter/calibration_filter.hpp"
#include "models/simulator.hpp"

namespace rins::filter {

/// Regularized lower incomplete gamma function P(a, x) = γ(a, x) / Γ(a), for a > 0, x ≥ 0
/// (series below a + 1, Lentz continued fraction above).
double regularized_gamma_p(double a, double x);

/// Quantile of the chi-square distribution with `dof` > 0 degrees of freedom: the x with
/// P(χ² ≤ x) = p, 0 < p < 1. Bisection on regularized_gamma_p to 1e-12 relative; throws
/// std::invalid_argument outside the domain.
double chi2_quantile(double p, double dof);

/// Regularized incomplete beta function I_x(a, b), for a, b > 0, 0 ≤ x ≤ 1 (Lentz continued
/// fraction, with the symmetry I_x(a, b) = 1 − I_{1−x}(b, a) where it converges faster).
double regularized_beta(double a, double b, double x);

/// Quantile of Student's t distribution with `nu` > 0 degrees of freedom: the t with
/// P(T ≤ t) = p, 0 < p < 1. Bisection on the CDF 1 − I_{ν/(ν+t²)}(ν/2, 1/2)/2 (t > 0) to 1e-12
/// relative; throws std::invalid_argument outside the domain.
double student_t_quantile(double p, double nu);

struct Interval {
  double lower = 0.0, upper = 0.0;
  bool contains(double v) const { return v >= lower && v <= upper; }
};

/// Two-sided `confidence` interval of the average of `runs` independent χ²(dof) variables:
/// [χ²_{runs·dof}((1 − c)/2), χ²_{runs·dof}((1 + c)/2)] / runs.
Interval average_chi2_bounds(int runs, int dof, double confidence = 0.95);

/// A simulated experiment as a scenario gives it (filter/ reads no files: the tools fill this
/// from a config::Scenario); also the input of the observability analysis. `sim.truth` supplies only the parameters
/// that the layout does not estimate (α, δ installation angles, x-accelerometer lever arm, gyro K_g): for a consistent
/// experiment they equal the prior's.
struct SimulationSetup {
  models::SimulatorConfig sim;
  models::ImuParameters prior;
  FilterConfig filter;
};

/// The filter with every process-noise density and the ZUPT σ multiplied by `k` (> 0).
FilterConfig scale_noise(FilterConfig cfg, double k);

/// The truth of one run and the initial navigation errors.
struct DrawnRun {
  models::SimulatorConfig sim;                               ///< seed = the run's seed; truth drawn as below
  Eigen::Vector3d attitude_error = Eigen::Vector3d::Zero();  ///< φ of the initial attitude, ENU, rad
  Eigen::Vector3d velocity_error = Eigen::Vector3d::Zero();  ///< v̂ − v, ENU, m/s
  Eigen::Vector3d position_error = Eigen::Vector3d::Zero();  ///< p̂ − p, ENU, m
};

/// Draws run `seed` (its own random stream, independent of the simulator's noise stream that the
/// same seed drives): every calibration state of the layout = prior + N(0, σ₀²) with σ₀ the
/// filter's initial σ, and φ, δv, δp ~ N(0, σ₀²). The gyro drift and accelerometer bias keep
/// the filter's initial variance in total: the simulator starts its Gauss–Markov part in the
/// stationary distribution (σ_GM), so the constant part is drawn with √(σ₀² − σ_GM²).
DrawnRun draw_run(const SimulationSetup& setup, std::uint64_t seed);

/// NEES checks of a layout: 0 = the whole state, 1 + b = block b of the layout. Traces and
/// results hold room for the largest layout (kMaxNeesChecks); a result uses its first `checks`.
inline constexpr int kMaxNeesChecks = 1 + static_cast<int>(FullScaleLayout::blocks.size());
static_assert(PaperLayout::blocks.size() <= FullScaleLayout::blocks.size() &&
              FullLayout::blocks.size() <= FullScaleLayout::blocks.size() &&
              FullGyroScaleLayout::blocks.size() <= FullScaleLayout::blocks.size());
int nees_check_count(LayoutKind layout);                          ///< 1 + the layout's blocks
std::string_view nees_check_name(LayoutKind layout, int check);  ///< "state", then the block names
int nees_check_dof(LayoutKind layout, int check);

/// Which test judges a NEES check. The per-epoch fraction inside the bounds is a fair test only if
/// the check's error decorrelates within the run: the fraction is then an average over many
/// independent trials. A state that changes only slowly keeps one error draw per run: a random
/// constant (zero process-noise density in the filter: with the shipped tuning Δβ and the lever
/// arms, dbeta_rw = lever_arm_rw = 0), informed only when the rotation excites it, or a state
/// driven by process noise whose estimation error decorrelates over hours (the drift that a
/// scheme observes weakly, the unobservable position). Its ANEES moves in steps or slowly, and
/// the fraction of epochs inside is a handful of correlated trials whatever the number of runs.
/// Which checks are slow is measured from the runs: K_eff, the effective number of independent
/// epochs per run (NeesSeries::keff), against K_min = 9 p(1 − p)/(p − f)² for per-epoch
/// confidence p and required fraction f (the K at which f lies 3 binomial σ below p; 171 for
/// p = 0.95, f = 0.9).
///  - PerEpoch (a fast check: every state driven by process noise and K_eff ≥ K_min): the
///    fraction of the epochs t ≥ skip_s whose ANEES is inside the per-epoch bounds must be ≥ f.
///  - RandomConstant (some state of the check has zero process noise; also the whole state, which
///    contains them) and Slow (process noise in every state, but K_eff < K_min): (1) the ANEES at
///    the last epoch, an average of `runs` independent χ²(dof) variables, inside its two-sided
///    `final_confidence` bounds (an exact test, one trial), and (2) the time-mean ANEES over
///    t ≥ skip_s inside NeesSeries::mean_band, dof ± t_{N−1}·(standard error of the mean of the
///    runs' own time-means): the time correlation within a run is in that spread, whatever it is.
enum class NeesTest { PerEpoch = 0, RandomConstant = 1, Slow = 2 };

/// The model part of the rule: RandomConstant if a state of `check` (of the layout cfg.layout) has
/// zero process noise under filter `cfg` (from the filter's continuous_noise), else PerEpoch.
NeesTest nees_check_test(int check, const FilterConfig& cfg);
std::string_view nees_test_name(NeesTest t);  ///< "epochs", "constant", "slow"

/// K_min above for per-epoch confidence p and required fraction f; +∞ if f ≥ p (no check can
/// then be judged on its fraction).
double min_effective_epochs(double confidence, double min_fraction);

struct ConsistencyOptions {
  int runs = 50;
  std::uint64_t first_seed = 1;  ///< run j (0-based) has seed first_seed + j
  double epoch_s = 1.0;          ///< evaluation grid
  double skip_s = 60.0;          ///< epochs before this time are not counted in the fractions
  double confidence = 0.95;
  double final_confidence = 0.99;  ///< bounds of the last-epoch ANEES (RandomConstant checks: one trial)
  int whiteness_lags = 10;  ///< autocorrelation lags 1..L (in ZUPT periods)
  int threads = 0;          ///< 0 = std::thread::hardware_concurrency()
  /// Refuse (std::invalid_argument) a check whose per-epoch traces would exceed this, bytes.
  double max_trace_bytes = 8e9;
};

/// The NEES is evaluated at the grid epochs, which are ZUPT epochs, either after the update (the
/// filter's covariance() as it is) or before it (the state and covariance before the ZUPT,
/// rebuilt exactly from those after it, the innovation r and R = σ²I: the gain is K = P⁺Hᵀ R⁻¹,
/// S = R (R − P⁺_vv)⁻¹ R, e⁻ = e⁺ + K r, P⁻ = P⁺ + K S Kᵀ). The simulated ZUPT
/// is noise-free (the base is perfectly still) while the filter must assume R > 0, so after the
/// update the velocity error is far smaller than P⁺_vv ≈ R says (NEES_v → 0 as R → 0): only the
/// a-priori velocity NEES can be consistent.
enum class NeesAt { Prior = 0, Posterior = 1 };

/// Average NEES of one evaluation point over the grid.
struct NeesSeries {
  std::vector<std::array<double, kMaxNeesChecks>> anees;  ///< average over the runs, per epoch and check
  /// Over the epochs t ≥ skip_s: fraction inside the bounds, below, above; time-mean of the ANEES.
  std::array<double, kMaxNeesChecks> inside{}, below{}, above{}, mean{};
  std::array<double, kMaxNeesChecks> last{};  ///< the ANEES at the last epoch
  /// From the runs' own time-means m_j of the NEES over t ≥ skip_s (independent across runs, so
  /// their spread holds every time correlation within a run): standard error sd_j(m_j)/√N of
  /// `mean`; the band dof ± t_{N−1}((1 + final_confidence)/2)·mean_se; and K_eff = the pooled
  /// per-epoch variance of the NEES across the runs / var_j(m_j), the effective number of
  /// independent epochs per run (1 for a frozen error, the number of epochs for a white one).
  std::array<double, kMaxNeesChecks> mean_se{}, keff{};
  std::array<Interval, kMaxNeesChecks> mean_band{};
};

struct ConsistencyResult {
  LayoutKind layout = LayoutKind::Paper;  ///< the filter's (SimulationSetup::filter.layout)
  int checks = 0;                         ///< nees_check_count(layout): the entries used below
  int runs = 0;
  double confidence = 0.0, final_confidence = 0.0;  ///< the options'
  std::vector<double> t;  ///< the epoch grid, s
  std::array<Interval, kMaxNeesChecks> nees_bounds{};  ///< per epoch, `confidence`
  std::array<Interval, kMaxNeesChecks> last_bounds{};  ///< of the last epoch, `final_confidence`
  std::array<NeesTest, kMaxNeesChecks> test{};         ///< nees_check_test of every check
  std::array<NeesSeries, 2> nees;  ///< [NeesAt]
  const NeesSeries& at(NeesAt a) const { return nees[static_cast<std::size_t>(a)]; }

  /// Average NIS (3 dof) of the ZUPTs at the grid epochs where the ZUPT was accepted in every run.
  std::vector<double> nis_t, anis;
  Interval nis_bounds;
  double nis_inside = 0.0, nis_below = 0.0, nis_above = 0.0, nis_mean = 0.0;  ///< over t ≥ skip_s
  std::size_t nis_excluded = 0;  ///< grid ZUPTs rejected by the gate in some run

  /// Whiteness: per run and ZUPT axis, the sample autocorrelation ρ(l), l = 1..L, of the
  /// normalized innovation sequence ν = S^{-1/2} r (all ZUPTs from skip_s on, K of them);
  /// fraction of the runs·3·L values inside ±1.96/√K (expected ≈ 0.95 for a white sequence).
  int lags = 0;
  double whiteness_inside = 0.0;
  double whiteness_bound = 0.0;   ///< 1.96/√K (K of the first run)
  double mean_rho1 = 0.0;         ///< mean ρ(1) over runs and axes, for the summary
  double max_nis_mismatch = 0.0;  ///< max |rᵀS⁻¹r − stats.last_zupt_nis| / NIS: checks S

  std::uint64_t health_failures = 0;  ///< summed over the runs
  /// Per state, at the last epoch after its ZUPT: the RMS over the runs of the error (what the
  /// calibration leaves) and the RMS of the filter's σ (what it says it leaves); SI.
  std::vector<double> final_rms_error, final_rms_sigma;
  double wall_s = 0.0;
};

/// The test that judges check `check` at `at` (NeesTest): r.test, a PerEpoch check turned Slow
/// when its K_eff < min_effective_epochs(r.confidence, min_fraction).
NeesTest nees_test_applied(const ConsistencyResult& r, NeesAt at, int check, double min_fraction);

/// Whether NEES check `check` at `at` passes its test (nees_test_applied; `min_fraction` for PerEpoch).
bool nees_check_passes(const ConsistencyResult& r, NeesAt at, int check, double min_fraction);

/// What one run leaves for the reduction: per grid epoch the NEES of every check (before and
/// after the ZUPT), the last ZUPT's time, NIS and acceptance; the whiteness autocorrelations.
struct RunTrace {
  std::array<std::vector<std::array<double, kMaxNeesChecks>>, 2> nees;  ///< [NeesAt], per epoch
  std::vector<double> t, nis_t, nis;                                 ///< s, s, 1
  std::vector<char> nis_accepted;
  std::vector<Eigen::Vector3d> rho;  ///< lags 1..L, per ZUPT axis
  std::size_t K = 0;                 ///< number of normalized innovations behind rho
  double max_nis_mismatch = 0.0;
  std::uint64_t health_failures = 0;
  /// At the last grid epoch, after its ZUPT: the error state (the convention above; SI) and the
  /// filter's σ, Layout::kSize each.
  std::vector<double> final_error, final_sigma;
};

/// A trace as bytes and back (for moving traces between processes, e.g. MPI ranks): every number
/// is copied exactly, so unpack_trace(pack_trace(t)) equals t bit for bit. unpack_trace throws
/// std::invalid_argument on a buffer that pack_trace did not make.
std::vector<char> pack_trace(const RunTrace& trace);
RunTrace unpack_trace(const char* data, std::size_t size);

/// Throws std::invalid_argument on options or a filter configuration the check cannot take.
void check_consistency_options(const SimulationSetup& setup, const ConsistencyOptions& options);

/// Traces the runs j in `runs` (0-based; seed first_seed + j) on options.threads threads, in the
/// order given; `progress` as below. Throws the first failure of a run.
std::vector<RunTrace> trace_runs(const SimulationSetup& setup, const ConsistencyOptions& options,
                                 const std::vector<int>& runs, const std::function<void(double)>& progress = {});

/// The result from the traces of all runs, run j at traces[j] (reduced in run order, so it does not
/// depend on where or in which order the runs were traced). wall_s is left 0.
ConsistencyResult reduce_consistency(const SimulationSetup& setup, const ConsistencyOptions& options,
                                     const std::vector<RunTrace>& traces);

/// Runs the experiment in this process: check_consistency_options, trace_runs over every run,
/// reduce_consistency. `progress` (may be empty) gets the fraction of runs done, from the worker
/// threads one at a time. Throws what a run throws.
ConsistencyResult run_consistency(const SimulationSetup& setup, const ConsistencyOptions& options,
                                  const std::function<void(double)>& progress = {});

}  // namespace rins::filter
