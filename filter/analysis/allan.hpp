#pragma once
// Allan deviation of static inertial-sensor data (IEEE Std 952-1997 Annex C; NIST SP 1065 §5)
// and the noise terms read off it (docs/DESIGN.md §3.4: the starting point of the tuning). Pure
// computation on samples in memory; the unit of a curve is the unit of the rate given.
//
// Formulation: the phase x_k = τ0 Σ_{j<k} y_j (k = 0 … M for M rate samples y_j; for a
// rate-integrating IMU x is the accumulated angle or velocity), and at τ = m τ0
//   AVAR(τ) = Σ_k (x_{k+2m} − 2 x_{k+m} + x_k)² / (2 τ² · terms),
// over k = 0, 1, 2, … (overlapping, terms = M + 1 − 2m) or k = 0, m, 2m, … (non-overlapping,
// terms = ⌊M/m⌋ − 1): O(M) per τ. A constant rate (a linear phase) does not change it.
//
// Confidence: `edf`, the equivalent degrees of freedom of the Allan variance assuming white
// rate noise (ARW/VRW): Howe, Allan & Barnes (1981) for the overlapping estimator,
// edf = (3M/(2m) − 2(M − 1)/(M + 1)) · 4m²/(4m² + 5) (M + 1 phase points); for the
// non-overlapping one, edf = terms. AVAR·edf/AVAR_true is then ≈ χ²(edf), so the 1σ relative
// error of the deviation is ≈ 1/√(2 edf). For noise redder than white (flicker, random walk,
// Gauss–Markov at τ ≪ T) the true edf at long τ is smaller: those error bars are optimistic.
// `edf_noise` holds the overlapping estimator's edf for each noise type of the IEEE 952 model
// (Howe, Allan & Barnes 1981; NIST SP 1065 Table 5, N = M + 1 phase points):
//   white PM (quantization)  (N + 1)(N − 2m) / (2(N − m))
//   white FM (ARW/VRW)       the `edf` above
//   flicker FM (bias inst.)  2(N − 2)²/(2.3N − 4.9) at m = 1, 5N²/(4m(N + 3m)) for m ≥ 2
//   random-walk FM (RRW)     ((N − 2)/m) ((N − 1)² − 3m(N − 1) + 4m²)/(N − 3)²
//   rate ramp                the random-walk FM edf (the reddest of the table)
// each clamped to [1, N − 2m] (to `terms` for the non-overlapping estimator, whose edf is
// `terms` for every type here: optimistic for the red ones).

#include <array>
#include <cstddef>
#include <span>
#include <vector>

namespace rins::filter {

enum class AllanKind { NonOverlapping, Overlapping };

struct AllanOptions {
  AllanKind kind = AllanKind::Overlapping;
  int per_decade = 0;  ///< cluster sizes log-spaced this many per decade; 0: octaves m = 1, 2, 4, …
};

/// One point of an Allan deviation curve.
struct AllanPoint {
  std::size_t m = 0;      ///< cluster size, samples
  double tau_s = 0.0;     ///< averaging time m τ0, s
  double adev = 0.0;      ///< Allan deviation, unit of the rate
  std::size_t terms = 0;  ///< second differences summed
  double edf = 0.0;       ///< equivalent degrees of freedom (white rate noise, see above), ≥ 1
  /// edf per IEEE 952 noise type, in Ieee952Term order (see above); 0: unknown (use `edf`).
  std::array<double, 5> edf_noise{};
  /// Approximate 1σ relative error of adev: 1/√(2 edf).
  double rel_error() const;
};
using AllanCurve = std::vector<AllanPoint>;

/// Cluster sizes m in [1, M/2] for M rate samples: octaves, or `per_decade` log-spaced (rounded,
/// distinct), ascending.
std::vector<std::size_t> cluster_sizes(std::size_t samples, int per_decade = 0);

/// From the phase x_0 … x_M (M ≥ 2 intervals of τ0 s; x in unit·s). Throws std::invalid_argument.
AllanCurve allan_deviation_phase(std::span<const double> phase, double tau0_s, const AllanOptions& options = {});
/// From M ≥ 2 rate samples y_k (unit), τ0 s apart.
AllanCurve allan_deviation(std::span<const double> rate, double tau0_s, const AllanOptions& options = {});
/// From M ≥ 2 increments Δθ_k (unit·s) over consecutive intervals of τ0 s: the phase is their
/// cumulative sum (after removing their mean, which only keeps the numbers small).
AllanCurve allan_deviation_increments(std::span<const double> increments, double tau0_s,
                                      const AllanOptions& options = {});

/// Noise terms of a rate signal, in the unit u of its curve, and their exact Allan variance:
///   white (ARW/VRW)      N, u·√s     N²/τ
///   flicker (bias inst.)  B, u        (2 ln 2/π) B²       (the flat floor σ = 0.664 B)
///   rate random walk      K, u/√s     K² τ/3
///   first-order Gauss–Markov σ, u, with correlation time T s (continuous time; the sampled AR(1)
///   process of the simulator differs by O(τ0/T)):
///                                     (2σ²T/τ) [1 − (T/2τ)(3 − 4e^{−τ/T} + e^{−2τ/T})]
///   which rises as 2σ²τ/(3T) for τ ≪ T (a rate random walk), peaks at 0.6174 σ (deviation) at
///   τ ≈ 1.893 T, and falls as 2σ²T/τ for τ ≫ T (white).
struct NoiseModel {
  double white = 0.0;                      ///< N
  double flicker = 0.0;                    ///< B
  double rrw = 0.0;                        ///< K
  double gm_sigma = 0.0, gm_time_s = 0.0;  ///< Gauss–Markov σ and T (off while either is 0)
  double avar(double tau_s) const;
};

/// The Gauss–Markov term alone (see NoiseModel), stable for every τ/T.
double gauss_markov_avar(double sigma, double T_s, double tau_s);

/// `model`'s exact Allan deviation at the points of `like` (m, τ, terms and edf kept).
AllanCurve model_curve(const NoiseModel& model, const AllanCurve& like);

/// The IEEE 952 reading: N, B, K ≥ 0 of σ²(τ) = N²/τ + (2 ln 2/π) B² + K²τ/3 fitted to every
/// point of the curve by maximum likelihood, each point's variance taken as χ²(edf)-distributed
/// about the model (iteratively reweighted non-negative least squares, weights edf/(2 model²);
/// the points are treated as independent, which they are not, but the estimate is unbiased).
/// The same as reading N at the −1/2 slope, the floor 0.664 B and K at the +1/2 slope where each
/// dominates, without choosing the regions by hand. Known bias: for a first-order Gauss–Markov
/// bias there is no floor; B then depends on the white noise and on the τ range, not only on the
/// Gauss–Markov σ, and varies from run to run (how the hump is shared between B and K): use
/// fit_gauss_markov for such a process (figures: docs/VALIDATION.md).
NoiseModel fit_ieee(const AllanCurve& curve);

/// The classic reading of the floor: B = σ_min/0.664 at the first local minimum of the curve
/// among its points with edf ≥ `min_edf` (at the last of them if the curve only falls). For a
/// Gauss–Markov bias this minimum lies between the white noise and the hump, well below σ
/// (figures: docs/VALIDATION.md).
struct FloorReading {
  double tau_s = 0.0, adev = 0.0, B = 0.0;
};
FloorReading read_floor(const AllanCurve& curve, double min_edf = 10.0);

/// N, Gauss–Markov σ and T, and K ≥ 0 fitted the same way (T by a log-scan and golden-section
/// refinement of the profile likelihood over τ_min/10 … 10 τ_max). T is well determined only
/// when the hump (τ ≈ 1.9 T) lies inside the curve; outside, the term degenerates to white
/// noise (T small) or a rate random walk (T large).
NoiseModel fit_gauss_markov(const AllanCurve& curve);

/// The full IEEE Std 952-1997 (Annex C) rate-noise model, in the unit u of the curve (u = deg/h
/// or µg in `rins allan`), each term with its coefficient, the coefficient's unit and its exact
/// Allan variance:
///   quantization (angle/velocity quantum q: Q = q/√12)   Q, u·s    3Q²/τ²        slope −1
///   white rate noise (ARW/VRW)                           N, u·√s   N²/τ          slope −1/2
///   flicker rate noise (bias instability)                B, u      (2 ln 2/π) B² slope 0
///   rate random walk                                     K, u/√s   K²τ/3         slope +1/2
///   rate ramp (drift rate)                               R, u/s    R²τ²/2        slope +1
/// (slopes of the deviation on log–log axes). The quantization term is white phase noise: exact
/// when the quantization error of the accumulated angle is independent from sample to sample
/// (e.g. randomized by an RLG's dither), the rate ramp exact for a rate R t.
enum Ieee952Term : int { kTermQuantization = 0, kTermWhite, kTermFlicker, kTermRateRandomWalk, kTermRateRamp };
inline constexpr int kIeee952Terms = 5;
/// "Q", "N", "B", "K", "R".
const char* ieee952_symbol(int term);

struct Ieee952Model {
  std::array<double, kIeee952Terms> coef{};  ///< Q, N, B, K, R in the units above, ≥ 0
  double term_avar(int term, double tau_s) const;  ///< one term's Allan variance, u²
  double avar(double tau_s) const;                 ///< their sum, u²
};

/// A bump: a contiguous range of curve points that lie above the fitted model by more than their
/// confidence allows (see fit_ieee952) — a dither or vibration line, a hump no term explains.
struct AllanBump {
  std::size_t first = 0, last = 0;  ///< indices into the curve, inclusive
  double tau_first_s = 0.0, tau_last_s = 0.0;
  double tau_peak_s = 0.0;  ///< τ of the point of largest excess
  double excess = 0.0;      ///< at that point: adev / model adev (×)
  double excess_db() const;  ///< 20 log10(excess) = 10 log10 of the variance ratio, dB
};

struct Ieee952Options {
  /// significance level of the likelihood-ratio test that keeps a term (χ²(1) threshold
  /// 15.14 at 1e-4). Neighbouring points are correlated, so under the null the statistic has a
  /// heavier tail than χ²(1) (the octave weighting does not remove it all): hence the small level.
  double term_alpha = 1e-4;
  /// a point is above the model when its variance exceeds the model's upper (1 − bump_alpha)
  /// χ²(edf)/edf quantile
  double bump_alpha = 1e-4;
  bool flag_bumps = true;  ///< false: fit every point
};

struct Ieee952Fit {
  Ieee952Model model;  ///< the supported terms (the others 0), fitted to the points in `used`
  std::array<bool, kIeee952Terms> supported{};
  /// Likelihood-ratio statistic 2 Δln L of each term: for a supported term, of the final model
  /// against the same model without it; for an unsupported one, of the model with it added
  /// against the final one (0 when adding it does not improve the fit).
  std::array<double, kIeee952Terms> lr{};
  double lr_threshold = 0.0;  ///< the χ²(1) quantile the statistics are compared with
  std::vector<AllanBump> bumps;
  std::vector<bool> used;  ///< per point of the curve: fitted (false: in a bump, or adev not > 0)
  std::vector<double> edf;  ///< per point: the edf used, the edf_noise mixed by the model's shares
};

/// The full IEEE 952 model fitted to `curve` by maximum likelihood, each point's variance taken
/// as χ²(edf)-distributed about the model (iteratively reweighted non-negative least squares,
/// weights edf/(2 model²); exact over every support of the five terms). Its edf is that of the
/// noise types mixed by the model's shares at that τ: 1/edf = Σ_j share_j/edf_noise_j. The
/// points are treated as independent, which neighbours are not: each point's log-likelihood is
/// weighted by its spacing in octaves, min(1, ½ log2(τ_{i+1}/τ_{i−1})), so that a dense curve
/// carries the evidence of an octave one.
///
/// Terms the curve supports: by stepwise elimination, a term is kept when dropping it raises
/// −2 ln L by more than the χ²(1) quantile at `term_alpha` (and an eliminated term is added back
/// when adding it lowers −2 ln L by more); an unsupported term is 0 in `model`, not fitted.
///
/// Bumps (when `flag_bumps`): a point is above the model when adev²/model² exceeds the
/// χ²(edf)/edf quantile at 1 − `bump_alpha` (Wilson–Hilferty). The contiguous range of such
/// points around the most significant one (the largest ln(adev²/model²)·√(edf/2)) is left out and
/// the model refitted, until no fitted point is above it; then a fitted neighbour of a left-out
/// range is left out too when it lies above the model fitted without it (a bump's shoulder, which
/// the fit through it had bent a term to take in); left-out points that lie within their
/// confidence of the model fitted without them are put back (stopping where a point would go in
/// and out by turns). The ranges still left out are the bumps, their excess against the final
/// model. At least 6 points stay fitted. With fewer than 2 points of adev > 0 (a noiseless
/// sensor) no term is supported and no point used. Throws std::invalid_argument for an alpha
/// outside (0, 1).
Ieee952Fit fit_ieee952(const AllanCurve& curve, const Ieee952Options& options = {});

/// `model`'s exact Allan deviation at the points of `like` (m, τ, terms and edf kept).
AllanCurve model_curve(const Ieee952Model& model, const AllanCurve& like);

/// Upper quantile of χ²(ν)/ν at tail probability `alpha` (Wilson–Hilferty; ν ≥ 1 real).
double chi2_upper_over_nu(double alpha, double nu);

}  // namespace rins::filter
