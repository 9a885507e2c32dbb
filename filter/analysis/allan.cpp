#include "filter/analysis/allan.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/QR>

namespace rins::filter {
namespace {

constexpr double kFlicker = 2.0 * std::numbers::ln2 / std::numbers::pi;  // σ² of the floor per B²

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("allan: ") + what);
}

/// Noise terms linear in their squared coefficients: σ²(τ) = basis(τ) · c, c ≥ 0.
using Basis = std::function<Eigen::Vector3d(double tau_s)>;

/// min ‖sw ∘ (A c − v)‖² over c ≥ 0: the best unconstrained solution over every support (exact
/// for three columns).
Eigen::Vector3d nnls(const Eigen::MatrixX3d& A, const Eigen::VectorXd& v, const Eigen::VectorXd& sw) {
  const Eigen::MatrixX3d Aw = sw.asDiagonal() * A;
  const Eigen::VectorXd b = sw.cwiseProduct(v);
  Eigen::Vector3d best = Eigen::Vector3d::Zero();
  double best_cost = b.squaredNorm();
  for (int support = 1; support < 8; ++support) {
    std::vector<int> cols;
    for (int j = 0; j < 3; ++j)
      if (support >> j & 1) cols.push_back(j);
    const Eigen::MatrixXd S = Aw(Eigen::all, cols);
    const Eigen::VectorXd c = S.colPivHouseholderQr().solve(b);
    const double cost = (S * c - b).squaredNorm();
    if ((c.array() < 0.0).any() || !(cost < best_cost)) continue;
    best.setZero();
    best(cols) = c;
    best_cost = cost;
  }
  return best;
}

struct LinearFit {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  double nll = 0.0;  ///< negative log-likelihood, points χ²(edf) about the model (up to a constant)
};

/// Maximum likelihood of c by iteratively reweighted NNLS: its fixed point is the likelihood
/// equation Σ edf/(2 m²) (m − v) ∂m/∂c = 0.
LinearFit fit_linear(const AllanCurve& curve, const Basis& basis) {
  std::vector<const AllanPoint*> pts;
  for (const AllanPoint& p : curve)
    if (p.adev > 0.0 && std::isfinite(p.adev)) pts.push_back(&p);
  LinearFit fit;
  if (pts.empty()) return fit;
  const Eigen::Index n = static_cast<Eigen::Index>(pts.size());
  Eigen::MatrixX3d A(n, 3);
  Eigen::VectorXd v(n), half_edf(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    A.row(i) = basis(pts[i]->tau_s).transpose();
    v[i] = pts[i]->adev * pts[i]->adev;
    half_edf[i] = 0.5 * pts[i]->edf;
  }
  Eigen::VectorXd ref = v, model = v;
  for (int it = 0; it < 50; ++it) {
    fit.c = nnls(A, v, half_edf.cwiseSqrt().cwiseQuotient(ref));
    model = (A * fit.c).cwiseMax(1e-3 * v);
    const double change = (model.array() / ref.array() - 1.0).abs().maxCoeff();
    ref = model;
    if (change < 1e-10) break;
  }
  fit.nll = (half_edf.array() * (v.array() / model.array() + model.array().log())).sum();
  return fit;
}

std::pair<double, double> tau_range(const AllanCurve& curve) {
  double lo = INFINITY, hi = 0.0;
  for (const AllanPoint& p : curve)
    if (p.adev > 0.0) lo = std::min(lo, p.tau_s), hi = std::max(hi, p.tau_s);
  return {lo, hi};
}

}  // namespace

double AllanPoint::rel_error() const { return 1.0 / std::sqrt(2.0 * edf); }

std::vector<std::size_t> cluster_sizes(std::size_t samples, int per_decade) {
  std::vector<std::size_t> m;
  const std::size_t m_max = samples / 2;
  if (per_decade <= 0) {
    for (std::size_t k = 1; k <= m_max; k *= 2) m.push_back(k);
    return m;
  }
  for (int i = 0;; ++i) {
    const auto k = static_cast<std::size_t>(std::llround(std::pow(10.0, static_cast<double>(i) / per_decade)));
    if (k > m_max) return m;
    if (m.empty() || k > m.back()) m.push_back(k);
  }
}

AllanCurve allan_deviation_phase(std::span<const double> x, double tau0_s, const AllanOptions& options) {
  require(std::isfinite(tau0_s) && tau0_s > 0.0, "the sample interval τ0 must be > 0");
  require(x.size() >= 3, "need at least 2 samples");
  const std::size_t M = x.size() - 1;
  const bool overlapping = options.kind == AllanKind::Overlapping;
  AllanCurve curve;
  for (const std::size_t m : cluster_sizes(M, options.per_decade)) {
    AllanPoint p;
    p.m = m;
    p.tau_s = static_cast<double>(m) * tau0_s;
    const std::size_t stride = overlapping ? 1 : m;
    double sum = 0.0;
    for (std::size_t k = 0; k + 2 * m <= M; k += stride, ++p.terms) {
      const double d = x[k + 2 * m] - 2.0 * x[k + m] + x[k];
      sum += d * d;
    }
    p.adev = std::sqrt(sum / (2.0 * p.tau_s * p.tau_s * static_cast<double>(p.terms)));
    const double md = static_cast<double>(m), Md = static_cast<double>(M);
    p.edf = overlapping ? (1.5 * Md / md - 2.0 * (Md - 1.0) / (Md + 1.0)) * 4.0 * md * md / (4.0 * md * md + 5.0)
                        : static_cast<double>(p.terms);
    p.edf = std::max(p.edf, 1.0);
    curve.push_back(p);
  }
  return curve;
}

AllanCurve allan_deviation_increments(std::span<const double> increments, double tau0_s, const AllanOptions& options) {
  require(increments.size() >= 2, "need at least 2 samples");
  double mean = 0.0;
  for (const double d : increments) mean += d;
  mean /= static_cast<double>(increments.size());
  std::vector<double> x(increments.size() + 1, 0.0);
  for (std::size_t k = 0; k < increments.size(); ++k) x[k + 1] = x[k] + (increments[k] - mean);
  return allan_deviation_phase(x, tau0_s, options);
}

AllanCurve allan_deviation(std::span<const double> rate, double tau0_s, const AllanOptions& options) {
  std::vector<double> increments(rate.begin(), rate.end());
  for (double& d : increments) d *= tau0_s;
  return allan_deviation_increments(increments, tau0_s, options);
}

double gauss_markov_avar(double sigma, double T_s, double tau_s) {
  if (!(sigma > 0.0 && T_s > 0.0 && tau_s > 0.0)) return 0.0;
  const double x = tau_s / T_s;
  double f = 0.0;  // 1 − (3 − 4e^{−x} + e^{−2x})/(2x), by its series where that cancels
  if (x < 0.5) {
    double factorial = 6.0, power = x * x, pow2 = 8.0;  // n = 3: n!, x^{n−1}, 2^n
    for (int n = 3; n < 40; ++n) {
      const double term = (n % 2 ? 1.0 : -1.0) * (pow2 - 4.0) * power / (2.0 * factorial);
      f += term;
      if (std::abs(term) < 1e-17 * std::abs(f)) break;
      factorial *= n + 1, power *= x, pow2 *= 2.0;
    }
  } else {
    f = 1.0 - (3.0 - 4.0 * std::exp(-x) + std::exp(-2.0 * x)) / (2.0 * x);
  }
  return 2.0 * sigma * sigma * f / x;
}

double NoiseModel::avar(double tau_s) const {
  return white * white / tau_s + kFlicker * flicker * flicker + rrw * rrw * tau_s / 3.0 +
         gauss_markov_avar(gm_sigma, gm_time_s, tau_s);
}

AllanCurve model_curve(const NoiseModel& model, const AllanCurve& like) {
  AllanCurve out = like;
  for (AllanPoint& p : out) p.adev = std::sqrt(model.avar(p.tau_s));
  return out;
}

NoiseModel fit_ieee(const AllanCurve& curve) {
  const LinearFit f = fit_linear(curve, [](double tau) { return Eigen::Vector3d(1.0 / tau, kFlicker, tau / 3.0); });
  NoiseModel m;
  m.white = std::sqrt(f.c[0]);
  m.flicker = std::sqrt(f.c[1]);
  m.rrw = std::sqrt(f.c[2]);
  return m;
}

FloorReading read_floor(const AllanCurve& curve, double min_edf) {
  FloorReading r;
  for (const AllanPoint& p : curve) {
    if (p.edf < min_edf) continue;
    if (r.tau_s > 0.0 && p.adev >= r.adev) break;
    r = {p.tau_s, p.adev, p.adev / std::sqrt(kFlicker)};
  }
  return r;
}

NoiseModel fit_gauss_markov(const AllanCurve& curve) {
  const auto [tau_lo, tau_hi] = tau_range(curve);
  NoiseModel best;
  if (!(tau_hi > 0.0)) return best;
  const auto at = [&curve](double log_T) {
    const double T = std::exp(log_T);
    return fit_linear(
        curve, [T](double tau) { return Eigen::Vector3d(1.0 / tau, gauss_markov_avar(1.0, T, tau), tau / 3.0); });
  };
  // profile likelihood over ln T: a scan at 10 per decade, then golden section around the best
  const double step = std::log(10.0) / 10.0, lo = std::log(tau_lo / 10.0), hi = std::log(10.0 * tau_hi);
  double best_log_T = lo, best_nll = INFINITY;
  for (double s = lo; s <= hi + 1e-9; s += step)
    if (const double nll = at(s).nll; nll < best_nll) best_nll = nll, best_log_T = s;
  double a = best_log_T - step, b = best_log_T + step;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - g * (b - a), d = a + g * (b - a), fc = at(c).nll, fd = at(d).nll;
  for (int it = 0; it < 40; ++it) {
    if (fc < fd)
      b = d, d = c, fd = fc, c = b - g * (b - a), fc = at(c).nll;
    else
      a = c, c = d, fc = fd, d = a + g * (b - a), fd = at(d).nll;
  }
  const double log_T = std::min(fc, fd) < best_nll ? 0.5 * (a + b) : best_log_T;
  const LinearFit f = at(log_T);
  best.white = std::sqrt(f.c[0]);
  best.gm_sigma = std::sqrt(f.c[1]);
  best.gm_time_s = best.gm_sigma > 0.0 ? std::exp(log_T) : 0.0;
  best.rrw = std::sqrt(f.c[2]);
  return best;
}

}  // namespace rins::filter
