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
    const double N = Md + 1.0, cap = std::max(1.0, static_cast<double>(p.terms));  // phase points
    const auto clamp = [cap](double e) { return std::isfinite(e) ? std::clamp(e, 1.0, cap) : 1.0; };
    if (overlapping && N > 3.0) {
      const double rw = clamp((N - 2.0) / md * ((N - 1.0) * (N - 1.0) - 3.0 * md * (N - 1.0) + 4.0 * md * md) /
                              ((N - 3.0) * (N - 3.0)));
      p.edf_noise = {clamp((N + 1.0) * (N - 2.0 * md) / (2.0 * (N - md))), p.edf,
                     clamp(m == 1 ? 2.0 * (N - 2.0) * (N - 2.0) / (2.3 * N - 4.9)
                                  : 5.0 * N * N / (4.0 * md * (N + 3.0 * md))),
                     rw, rw};
    } else {
      p.edf_noise.fill(p.edf);
    }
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

// ---------------------------------------------------------------------------------------------
// The full IEEE 952 model

namespace rins::filter {
namespace {

constexpr int kTerms = kIeee952Terms;
using TermSet = unsigned;  // bit j: term j in the model

/// Allan variance of each term per unit squared coefficient at τ.
std::array<double, kTerms> term_basis(double tau) {
  return {3.0 / (tau * tau), 1.0 / tau, kFlicker, tau / 3.0, 0.5 * tau * tau};
}

/// The points of a fit: their variance, basis rows, octave weights and the edf in use.
struct Points {
  std::vector<std::size_t> index;  ///< into the curve
  Eigen::MatrixXd A;               ///< n × 5: term_basis
  Eigen::VectorXd v, octave, edf;  ///< adev², spacing weight, edf
};

/// min Σ w_i (A c − v)_i² / ref_i² over c ≥ 0 on the columns in `set` (exact: the best feasible
/// unconstrained solution over every support within `set`; columns scaled to unit norm first).
Eigen::VectorXd nnls5(const Eigen::MatrixXd& A, const Eigen::VectorXd& v, const Eigen::VectorXd& sw, TermSet set) {
  const Eigen::MatrixXd Aw = sw.asDiagonal() * A;
  const Eigen::VectorXd b = sw.cwiseProduct(v);
  Eigen::VectorXd best = Eigen::VectorXd::Zero(kTerms);
  double best_cost = b.squaredNorm();
  for (TermSet support = 1; support < (1u << kTerms); ++support) {
    if ((support & ~set) != 0) continue;
    std::vector<int> cols;
    for (int j = 0; j < kTerms; ++j)
      if (support >> j & 1) cols.push_back(j);
    if (static_cast<Eigen::Index>(cols.size()) > A.rows()) continue;
    Eigen::MatrixXd S = Aw(Eigen::all, cols);
    const Eigen::VectorXd norm = S.colwise().norm().transpose();
    if ((norm.array() <= 0.0).any()) continue;
    S = S * norm.cwiseInverse().asDiagonal();
    const Eigen::VectorXd c = S.colPivHouseholderQr().solve(b).cwiseQuotient(norm);
    if (!c.allFinite() || (c.array() < 0.0).any()) continue;
    const double cost = (Aw(Eigen::all, cols) * c - b).squaredNorm();
    if (!(cost < best_cost)) continue;
    best.setZero();
    best(cols) = c;
    best_cost = cost;
  }
  return best;
}

struct Fit5 {
  Eigen::VectorXd c = Eigen::VectorXd::Zero(kTerms);  ///< squared coefficients, basis units
  double nll = 0.0;  ///< −ln L up to a constant: Σ octave·edf/2 (v/model + ln model)
};

/// Maximum likelihood on the terms in `set` by iteratively reweighted NNLS (see fit_linear).
Fit5 fit5(const Points& p, TermSet set) {
  Fit5 fit;
  const Eigen::VectorXd half = (0.5 * p.edf.cwiseProduct(p.octave)).cwiseSqrt();
  Eigen::VectorXd ref = p.v, model = p.v;
  for (int it = 0; it < 60; ++it) {
    fit.c = nnls5(p.A, p.v, half.cwiseQuotient(ref), set);
    model = (p.A * fit.c).cwiseMax(1e-3 * p.v);
    const double change = (model.array() / ref.array() - 1.0).abs().maxCoeff();
    ref = model;
    if (change < 1e-10) break;
  }
  fit.nll = (0.5 * p.edf.cwiseProduct(p.octave).array() * (p.v.array() / model.array() + model.array().log())).sum();
  return fit;
}

struct Selection {
  TermSet set = 0;
  Fit5 fit;
  std::array<double, kTerms> lr{};
};

/// Stepwise selection by the likelihood-ratio test (see fit_ieee952).
Selection select_terms(const Points& p, double threshold) {
  Selection s;
  s.set = (1u << kTerms) - 1;
  s.fit = fit5(p, s.set);
  for (int round = 0; round < 4 * kTerms; ++round) {
    // backward: the least needed term, if below the threshold
    int drop = -1;
    double drop_lr = INFINITY;
    Fit5 drop_fit;
    for (int j = 0; j < kTerms; ++j) {
      if (!(s.set >> j & 1)) continue;
      const Fit5 f = s.fit.c[j] > 0.0 ? fit5(p, s.set & ~(1u << j)) : s.fit;
      const double lr = std::max(0.0, 2.0 * (f.nll - s.fit.nll));
      if (lr < drop_lr) drop_lr = lr, drop = j, drop_fit = f;
    }
    if (drop >= 0 && drop_lr < threshold) {
      s.set &= ~(1u << drop);
      s.fit = drop_fit;
      continue;
    }
    // forward: the most useful eliminated term, if above the threshold
    int add = -1;
    double add_lr = threshold;
    Fit5 add_fit;
    for (int j = 0; j < kTerms; ++j) {
      if (s.set >> j & 1) continue;
      const Fit5 f = fit5(p, s.set | (1u << j));
      if (const double lr = 2.0 * (s.fit.nll - f.nll); lr > add_lr) add_lr = lr, add = j, add_fit = f;
    }
    if (add < 0) break;
    s.set |= 1u << add;
    s.fit = add_fit;
  }
  for (int j = 0; j < kTerms; ++j) {
    const bool in = s.set >> j & 1;
    const Fit5 f = fit5(p, in ? s.set & ~(1u << j) : s.set | (1u << j));
    s.lr[j] = std::max(0.0, 2.0 * (in ? f.nll - s.fit.nll : s.fit.nll - f.nll));
  }
  return s;
}

/// Standard normal upper quantile z with P(Z > z) = alpha, by bisection on erfc.
double normal_upper(double alpha) {
  double lo = -40.0, hi = 40.0;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(mid / std::numbers::sqrt2) > alpha ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// The edf of a point under `model`: 1/edf = Σ share_j / edf_noise_j.
double mixed_edf(const AllanPoint& pt, const Ieee952Model& model) {
  const double total = model.avar(pt.tau_s);
  if (!(total > 0.0)) return pt.edf;
  double inv = 0.0;
  for (int j = 0; j < kTerms; ++j) {
    const double e = pt.edf_noise[j] > 0.0 ? pt.edf_noise[j] : pt.edf;
    inv += model.term_avar(j, pt.tau_s) / total / e;
  }
  return inv > 0.0 ? 1.0 / inv : pt.edf;
}

}  // namespace

const char* ieee952_symbol(int term) {
  static constexpr std::array<const char*, kTerms> kSymbols = {"Q", "N", "B", "K", "R"};
  return term >= 0 && term < kTerms ? kSymbols[static_cast<std::size_t>(term)] : "?";
}

double Ieee952Model::term_avar(int term, double tau_s) const {
  if (term < 0 || term >= kTerms) return 0.0;
  const double c = coef[static_cast<std::size_t>(term)];
  return c * c * term_basis(tau_s)[static_cast<std::size_t>(term)];
}

double Ieee952Model::avar(double tau_s) const {
  double sum = 0.0;
  for (int j = 0; j < kTerms; ++j) sum += term_avar(j, tau_s);
  return sum;
}

double AllanBump::excess_db() const { return 20.0 * std::log10(excess); }

AllanCurve model_curve(const Ieee952Model& model, const AllanCurve& like) {
  AllanCurve out = like;
  for (AllanPoint& p : out) p.adev = std::sqrt(model.avar(p.tau_s));
  return out;
}

double chi2_upper_over_nu(double alpha, double nu) {
  const double z = normal_upper(alpha), h = 2.0 / (9.0 * nu);
  const double c = 1.0 - h + z * std::sqrt(h);
  return std::max(0.0, c * c * c);
}

Ieee952Fit fit_ieee952(const AllanCurve& curve, const Ieee952Options& options) {
  require(options.term_alpha > 0.0 && options.term_alpha < 1.0, "term_alpha must be in (0, 1)");
  require(options.bump_alpha > 0.0 && options.bump_alpha < 1.0, "bump_alpha must be in (0, 1)");
  std::vector<std::size_t> valid;
  for (std::size_t i = 0; i < curve.size(); ++i)
    if (curve[i].adev > 0.0 && std::isfinite(curve[i].adev) && curve[i].tau_s > 0.0) valid.push_back(i);
  const std::size_t n = valid.size();
  Ieee952Fit out;
  out.used.assign(curve.size(), false);
  out.edf.assign(curve.size(), 0.0);
  {
    const double z = normal_upper(0.5 * options.term_alpha);
    out.lr_threshold = z * z;
  }
  if (n < 2) return out;  // a noiseless sensor: no term
  // spacing weights, in octaves
  std::vector<double> octave(n, 1.0);
  for (std::size_t k = 0; k < n && n > 1; ++k) {
    const double lo = curve[valid[k == 0 ? 0 : k - 1]].tau_s, hi = curve[valid[k + 1 == n ? k : k + 1]].tau_s;
    const double span = std::log2(hi / lo) / (k == 0 || k + 1 == n ? 1.0 : 2.0);
    octave[k] = std::clamp(span, 1e-3, 1.0);
  }
  std::vector<bool> fitted(n, true);
  std::vector<double> edf(n);
  for (std::size_t k = 0; k < n; ++k) edf[k] = curve[valid[k]].edf;

  const auto points = [&](const std::vector<bool>& use) {
    Points p;
    for (std::size_t k = 0; k < n; ++k)
      if (use[k]) p.index.push_back(k);
    const auto rows = static_cast<Eigen::Index>(p.index.size());
    p.A.resize(rows, kTerms);
    p.v.resize(rows), p.octave.resize(rows), p.edf.resize(rows);
    for (Eigen::Index r = 0; r < rows; ++r) {
      const std::size_t k = p.index[static_cast<std::size_t>(r)];
      const AllanPoint& pt = curve[valid[k]];
      const auto b = term_basis(pt.tau_s);
      for (int j = 0; j < kTerms; ++j) p.A(r, j) = b[static_cast<std::size_t>(j)];
      p.v[r] = pt.adev * pt.adev, p.octave[r] = octave[k], p.edf[r] = edf[k];
    }
    return p;
  };
  const auto run_fit = [&](const std::vector<bool>& use) { return select_terms(points(use), out.lr_threshold); };
  const auto to_model = [](const Selection& s) {
    Ieee952Model m;
    for (int j = 0; j < kTerms; ++j) m.coef[static_cast<std::size_t>(j)] = std::sqrt(s.fit.c[j]);
    return m;
  };
  // log variance ratio in σ units and whether above the model's upper quantile
  const auto excess = [&](std::size_t k, const Ieee952Model& m, double* zscore) {
    const AllanPoint& pt = curve[valid[k]];
    const double ratio = pt.adev * pt.adev / m.avar(pt.tau_s);
    *zscore = std::log(ratio) * std::sqrt(0.5 * edf[k]);
    return ratio > chi2_upper_over_nu(options.bump_alpha, edf[k]);
  };

  Selection sel;
  Ieee952Model model;
  const std::size_t min_fitted = std::min<std::size_t>(n, 6);
  std::vector<std::vector<bool>> seen;  // point sets fitted before
  for (int iteration = 0; iteration < 8 * static_cast<int>(n) + 8; ++iteration) {
    sel = run_fit(fitted);
    model = to_model(sel);
    // the edf of each point under the new model; refit while it moves
    bool edf_moved = false;
    for (std::size_t k = 0; k < n; ++k) {
      const double e = mixed_edf(curve[valid[k]], model);
      edf_moved |= std::abs(e / edf[k] - 1.0) > 1e-3;
      edf[k] = e;
    }
    if (edf_moved) continue;
    if (!options.flag_bumps) break;
    std::vector<bool> above(n);
    std::vector<double> zs(n);
    for (std::size_t k = 0; k < n; ++k) above[k] = excess(k, model, &zs[k]);
    // the most significant fitted point above the model, and its contiguous range
    std::size_t worst = n;
    for (std::size_t k = 0; k < n; ++k)
      if (fitted[k] && above[k] && (worst == n || zs[k] > zs[worst])) worst = k;
    const auto count_fitted = [&] { return static_cast<std::size_t>(std::count(fitted.begin(), fitted.end(), true)); };
    if (worst < n) {
      std::size_t lo = worst, hi = worst;
      while (lo > 0 && above[lo - 1]) --lo;
      while (hi + 1 < n && above[hi + 1]) ++hi;
      std::vector<bool> next = fitted;
      for (std::size_t k = lo; k <= hi; ++k) next[k] = false;
      if (static_cast<std::size_t>(std::count(next.begin(), next.end(), true)) >= min_fitted) {
        seen.push_back(fitted);
        fitted = std::move(next);
        continue;
      }
      if (count_fitted() == n) break;  // no room to leave the range out
    }
    // a bump's shoulder: a fitted neighbour of a left-out range that lies above the model fitted
    // without it (same terms), where the fit through it had bent a term to take it in
    bool extended = false;
    if (count_fitted() > min_fitted)
      for (std::size_t k = 0; k < n && !extended; ++k) {
        if (!fitted[k] || !((k > 0 && !fitted[k - 1]) || (k + 1 < n && !fitted[k + 1]))) continue;
        std::vector<bool> without = fitted;
        without[k] = false;
        const Fit5 f = fit5(points(without), sel.set);
        Selection s;
        s.fit = f;
        double zk = 0.0;
        if (excess(k, to_model(s), &zk)) {
          seen.push_back(fitted);
          fitted = std::move(without);
          extended = true;
        }
      }
    if (extended) continue;
    // put back left-out points that lie within their confidence
    std::vector<bool> next = fitted;
    for (std::size_t k = 0; k < n; ++k)
      if (!fitted[k] && !above[k]) next[k] = true;
    // none to put back, or back to a state already fitted (a point in and out by turns): stop
    if (next == fitted || std::find(seen.begin(), seen.end(), next) != seen.end()) break;
    seen.push_back(fitted);
    fitted = std::move(next);
  }
  out.model = model;
  out.lr = sel.lr;
  for (int j = 0; j < kTerms; ++j) out.supported[static_cast<std::size_t>(j)] = sel.set >> j & 1;
  for (std::size_t k = 0; k < n; ++k) out.used[valid[k]] = fitted[k], out.edf[valid[k]] = edf[k];
  for (std::size_t k = 0; k < n;) {
    if (fitted[k]) {
      ++k;
      continue;
    }
    AllanBump b;
    b.first = valid[k];
    for (; k < n && !fitted[k]; ++k) {
      const AllanPoint& pt = curve[valid[k]];
      const double x = pt.adev / std::sqrt(model.avar(pt.tau_s));
      if (x > b.excess) b.excess = x, b.tau_peak_s = pt.tau_s;
      b.last = valid[k];
    }
    b.tau_first_s = curve[b.first].tau_s, b.tau_last_s = curve[b.last].tau_s;
    out.bumps.push_back(b);
  }
  return out;
}

}  // namespace rins::filter
