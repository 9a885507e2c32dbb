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

}  // namespace rins::filter
