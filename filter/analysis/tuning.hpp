#pragma once
// Noise tuning (docs/DESIGN.md §3.4): choose noise parameters of the calibration filter by
// maximizing the innovation log-likelihood of a recorded run (prediction-error decomposition,
// FilterStats::log_likelihood), optionally plus a Gaussian prior on the log-parameters (e.g.
// centred on Allan-deviation values), with a derivative-free optimizer (NLopt) over the
// natural logarithms of the chosen parameters, bounded to ± a few decades around the start.
//
// Every evaluation is one full filter run over the samples, with the ZUPT gate OFF: a gate
// switches ZUPTs in and out of the sum as the parameters move, which makes the likelihood
// discontinuous (and lets a too-small σ reject the data it cannot explain). No file I/O: the
// caller supplies the samples in memory.

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "filter/calibration_filter.hpp"
#include "models/imu_model.hpp"
#include "models/geodesy.hpp"
#include "models/imu_sample.hpp"
#include "nav/strapdown.hpp"

namespace rins::filter {

/// A tunable noise parameter of FilterConfig (SI units, see ProcessNoise).
enum class TuneParam { gyro_arw, accel_vrw, gyro_bias_rw, accel_bias_rw, zupt_sigma, dbeta_rw, lever_arm_rw };
inline constexpr std::array<TuneParam, 7> kAllTuneParams = {
    TuneParam::gyro_arw,   TuneParam::accel_vrw, TuneParam::gyro_bias_rw, TuneParam::accel_bias_rw,
    TuneParam::zupt_sigma, TuneParam::dbeta_rw,  TuneParam::lever_arm_rw};
/// The default subset: the white-noise densities, the bias random walks and the ZUPT noise.
inline const std::vector<TuneParam> kDefaultTuneParams = {TuneParam::gyro_arw, TuneParam::accel_vrw,
                                                          TuneParam::gyro_bias_rw, TuneParam::accel_bias_rw,
                                                          TuneParam::zupt_sigma};

/// Short name: arw, vrw, gyro_bias_rw, accel_bias_rw, zupt, dbeta_rw, lever_arm_rw.
const char* name(TuneParam p);
std::optional<TuneParam> parse_tune_param(std::string_view name);
/// The member of `cfg` that holds `p` (SI).
double& value(FilterConfig& cfg, TuneParam p);
double value(const FilterConfig& cfg, TuneParam p);

/// What the filter's parameter should be for the simulator's noise `n` (SI): ARW and VRW are the
/// same white densities; the filter models each bias as a random walk, whose equivalent for the
/// simulator's first-order Gauss–Markov bias (σ, τ) has the same short-term increment variance,
/// q² = 2σ²/τ (plus the simulator's own random walk, q² += rw²). The calibration states are
/// random constants in the simulator (0). The ZUPT noise has no truth in the simulator (the base
/// is perfectly still): `base_velocity_sigma` is the σ of a white base velocity added to the data
/// (0 = none), see add_base_velocity_noise.
double truth_equivalent(const models::ImuNoise& n, TuneParam p, double base_velocity_sigma = 0.0);

/// A recorded run held in memory: what CalibrationFilter's constructor needs, then the samples.
struct TuningRun {
  nav::NavState initial;        ///< navigation state at first.t
  models::ImuSample first;      ///< the initial epoch
  models::ImuParameters prior;  ///< calibration compensated at the start
  models::Geodetic site;        ///< surveyed position of O
  std::vector<models::ImuSample> samples;
};

/// The innovation log-likelihood of one filter run over `run` with `cfg`, the gate forced off.
/// −∞ when the covariance turned unhealthy or the likelihood is not finite.
double log_likelihood(const TuningRun& run, FilterConfig cfg);

/// Test data with a ZUPT noise that has a truth: adds a white base velocity u_k ~ N(0, σ² I)
/// (ENU, m/s, independent at every sample) to the samples, i.e. dvel_k += C_n^s(t_k) (u_k − u_{k−1}),
/// with C_s^n the true attitudes (`q_s_n[k]` of samples[k]; `q0_s_n` at the initial epoch). Its
/// displacement (σ dt √N after N samples) is neglected.
void add_base_velocity_noise(std::vector<models::ImuSample>& samples, const std::vector<Eigen::Quaterniond>& q_s_n,
                             double sigma_m_s, std::uint64_t seed);

enum class TuneAlgorithm { bobyqa, sbplx, neldermead };

/// Gaussian prior on ln(p): centre (SI) and σ of the natural logarithm.
struct LogPrior {
  TuneParam param;
  double centre = 0.0;
  double sigma_ln = 1.0;
};

/// The search runs in two stages: a coarse one with the same step for every ln p, then, after
/// probing the curvature of each ln p at the coarse optimum, a rescaled one whose steps and
/// tolerances are the conditional σ of each ln p. The curvatures of the parameters differ by
/// orders of magnitude (docs/VALIDATION.md), which stalls a search with one scale for all.
struct TuneOptions {
  std::vector<TuneParam> params = kDefaultTuneParams;
  TuneAlgorithm algorithm = TuneAlgorithm::bobyqa;
  double bound_decades = 3.0;  ///< search ln p within ln p_start ± this many decades
  double initial_step_ln = 1.0;  ///< coarse stage: the step of every ln p
  int coarse_evals = 0;        ///< budget of the coarse stage; 0 = 8 (n + 1)
  double xtol_sigma = 0.05;    ///< rescaled stage: stop when a step moves every ln p by less than this many σ
  double ftol_abs = 0.01;      ///< ... or the objective by less than this (a change of 0.5 is 1σ)
  int max_evals = 200;         ///< both stages and the curvature probe (the Hessian comes on top)
  std::vector<LogPrior> priors;
  bool hessian = true;         ///< finite-difference Hessian at the optimum for σ(ln p)
  int threads = 1;             ///< parallel evaluations of the probe and the Hessian stencil
  /// Evaluations spread over processes (e.g. MPI ranks), each running tune() on the same input:
  /// process `process` of `processes` evaluates the points k ≡ process (mod processes) of every
  /// batch, on its threads, and `share` (called by every process, batch after batch) returns the
  /// vectors that every process passed it, in process order. Each passes its points' values in
  /// ascending k and then 1 if one of them failed, else 0. Every process then holds the same
  /// numbers and the search takes the same path. Empty: one process.
  int process = 0, processes = 1;
  std::function<std::vector<std::vector<double>>(const std::vector<double>&)> share;
};

struct TuneEvaluation {
  int index = 0;               ///< 1-based
  const char* stage = "";      ///< coarse, probe, rescaled, hessian
  std::vector<double> values;  ///< SI, in the order of TuneOptions::params
  double log_likelihood = 0.0;
  double objective = 0.0;      ///< log-likelihood + log prior
};

struct TuneResult {
  FilterConfig config;              ///< the start config with the tuned values (gate as given)
  std::vector<TuneParam> params;
  std::vector<double> start, values;
  std::vector<double> lower, upper; ///< bounds, SI
  std::vector<double> sigma_ln;     ///< approximate σ of ln p (NaN: at a bound or not computed)
  std::vector<bool> at_bound;
  double start_log_likelihood = 0.0;
  double log_likelihood = 0.0;      ///< at the optimum, without the prior
  double objective = 0.0;
  int evaluations = 0;              ///< both stages and the probe
  int hessian_evaluations = 0;
  std::string stop_reason;
};

/// Maximizes log_likelihood(run, cfg) + Σ log prior over the chosen parameters, from `start`.
/// `on_evaluation` sees every evaluation (serially). σ(ln p) = √diag((−∇²)⁻¹) of the objective
/// over the parameters not at a bound (central differences, each step the conditional σ of the
/// probe, within [0.002, 0.5]): the Laplace approximation; where −∇² is not positive definite,
/// the conditional σ = 1/√(−∂²f/∂(ln p)²) of the parameters with a negative curvature. Throws
/// std::invalid_argument on a parameter whose start is not > 0, or bad options; std::runtime_error
/// when a filter run or the optimizer fails during the search.
TuneResult tune(const TuningRun& run, const FilterConfig& start, const TuneOptions& options,
                const std::function<void(const TuneEvaluation&)>& on_evaluation = {});

}  // namespace rins::filter
