#include "filter/analysis/consistency.hpp"

#include <Eigen/Cholesky>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <mutex>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include "nav/alignment.hpp"

namespace rins::filter {

// ---- chi-square ------------------------------------------------------------------------------

double regularized_gamma_p(double a, double x) {
  if (!(a > 0.0) || !(x >= 0.0)) throw std::invalid_argument("regularized_gamma_p: need a > 0, x >= 0");
  if (x == 0.0) return 0.0;
  if (std::isinf(x)) return 1.0;
  const double log_prefix = a * std::log(x) - x - std::lgamma(a);
  constexpr double kEps = 1e-16;
  if (x < a + 1.0) {  // series: γ(a,x) = e^{-x} x^a Σ x^n / (a (a+1) … (a+n))
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 100000 && std::abs(term) > kEps * std::abs(sum); ++n) {
      term *= x / (a + n);
      sum += term;
    }
    return std::min(1.0, sum * std::exp(log_prefix));
  }
  // continued fraction for Γ(a,x) (modified Lentz)
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / kTiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 100000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < kEps) break;
  }
  return std::max(0.0, 1.0 - std::exp(log_prefix) * h);
}

double chi2_quantile(double p, double dof) {
  if (!(p > 0.0 && p < 1.0) || !(dof > 0.0) || !std::isfinite(dof))
    throw std::invalid_argument("chi2_quantile: need 0 < p < 1 and dof > 0");
  auto cdf = [&](double x) { return regularized_gamma_p(0.5 * dof, 0.5 * x); };
  double lo = 0.0, hi = std::max(1.0, 2.0 * dof);
  while (cdf(hi) < p) {
    lo = hi;
    hi *= 2.0;
  }
  for (int i = 0; i < 400 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (cdf(mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double regularized_beta(double a, double b, double x) {
  if (!(a > 0.0) || !(b > 0.0) || !(x >= 0.0 && x <= 1.0))
    throw std::invalid_argument("regularized_beta: need a, b > 0 and 0 <= x <= 1");
  if (x == 0.0 || x == 1.0) return x;
  if (x > (a + 1.0) / (a + b + 2.0)) return 1.0 - regularized_beta(b, a, 1.0 - x);
  const double log_prefix = std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  constexpr double kTiny = 1e-300, kEps = 1e-16;
  double c = 1.0, d = 1.0 - (a + b) * x / (a + 1.0);
  if (std::abs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m < 100000; ++m) {
    for (int half = 0; half < 2; ++half) {
      const double num = half == 0 ? m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m))
                                   : -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0));
      d = 1.0 + num * d;
      if (std::abs(d) < kTiny) d = kTiny;
      c = 1.0 + num / c;
      if (std::abs(c) < kTiny) c = kTiny;
      d = 1.0 / d;
      h *= d * c;
      if (half == 1 && std::abs(d * c - 1.0) < kEps) return std::exp(log_prefix) * h / a;
    }
  }
  return std::exp(log_prefix) * h / a;
}

double student_t_quantile(double p, double nu) {
  if (!(p > 0.0 && p < 1.0) || !(nu > 0.0) || !std::isfinite(nu))
    throw std::invalid_argument("student_t_quantile: need 0 < p < 1 and nu > 0");
  if (p < 0.5) return -student_t_quantile(1.0 - p, nu);
  auto upper_tail = [&](double t) { return 0.5 * regularized_beta(0.5 * nu, 0.5, nu / (nu + t * t)); };
  const double q = 1.0 - p;
  double lo = 0.0, hi = 1.0;
  while (upper_tail(hi) > q) {
    lo = hi;
    hi *= 2.0;
  }
  for (int i = 0; i < 400 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (upper_tail(mid) > q ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

Interval average_chi2_bounds(int runs, int dof, double confidence) {
  if (runs < 1 || dof < 1 || !(confidence > 0.0 && confidence < 1.0))
    throw std::invalid_argument("average_chi2_bounds: need runs >= 1, dof >= 1, 0 < confidence < 1");
  const double n = static_cast<double>(runs) * dof;
  return {chi2_quantile(0.5 * (1.0 - confidence), n) / runs, chi2_quantile(0.5 * (1.0 + confidence), n) / runs};
}

// ---- the experiment --------------------------------------------------------------------------

FilterConfig scale_noise(FilterConfig cfg, double k) {
  if (!(k > 0.0) || !std::isfinite(k)) throw std::invalid_argument("noise scale must be a finite number > 0");
  ProcessNoise& n = cfg.noise;
  for (double* v : {&n.gyro_arw, &n.accel_vrw, &n.gyro_bias_rw, &n.accel_bias_rw, &n.dbeta_rw, &n.lever_arm_rw})
    *v *= k;
  cfg.zupt_sigma_m_s *= k;
  return cfg;
}

DrawnRun draw_run(const SimulationSetup& setup, std::uint64_t seed) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32), 0x636f6e73u};
  std::mt19937_64 rng(seq);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto draw3 = [&](const Eigen::Vector3d& sd) {
    return Eigen::Vector3d(sd.x() * normal(rng), sd.y() * normal(rng), sd.z() * normal(rng));
  };
  const InitialSigma& s0 = setup.filter.initial;
  const models::ImuNoise& noise = setup.sim.noise;
  auto constant_part = [](const Eigen::Vector3d& sd, double sigma_gm) {
    return (sd.array().square() - sigma_gm * sigma_gm).max(0.0).sqrt().matrix().eval();
  };
  DrawnRun d;
  d.sim = setup.sim;
  d.sim.seed = seed;
  models::ImuParameters& t = d.sim.truth;
  const models::ImuParameters& p = setup.prior;
  t.gyro_bias = p.gyro_bias + draw3(constant_part(s0.gyro_bias, noise.gyro_bias_instability));
  t.accel_bias = p.accel_bias + draw3(constant_part(s0.accel_bias, noise.accel_bias_instability));
  // the other calibration states of the layout, in layout order (the biases lead every layout)
  with_layout(setup.filter.layout, [&]<class L>(L) {
    for (const CalState& c : L::cal_states)
      if (c.q != Quantity::GyroBias && c.q != Quantity::AccelBias)
        parameter(t, c) = parameter(p, c) + initial_sigma(s0, c) * normal(rng);
  });
  d.attitude_error = draw3(s0.attitude);
  d.velocity_error = draw3(s0.velocity);
  d.position_error = draw3(s0.position);
  return d;
}

int nees_check_count(LayoutKind layout) {
  return with_layout(layout, []<class L>(L) { return 1 + static_cast<int>(L::blocks.size()); });
}

std::string_view nees_check_name(LayoutKind layout, int check) {
  return with_layout(layout, [&]<class L>(L) {
    return check == 0 ? std::string_view("state") : L::block_names.at(static_cast<std::size_t>(check - 1));
  });
}

int nees_check_dof(LayoutKind layout, int check) {
  return with_layout(layout, [&]<class L>(L) {
    return check == 0 ? L::kSize : L::blocks.at(static_cast<std::size_t>(check - 1)).dof;
  });
}

NeesTest nees_check_test(int check, const FilterConfig& cfg) {
  return with_layout(cfg.layout, [&]<class L>(L) {
    const StateVector<L> q = continuous_noise<L>(cfg);
    const int idx = check == 0 ? 0 : L::blocks.at(static_cast<std::size_t>(check - 1)).idx;
    const bool constant = (q.segment(idx, nees_check_dof(cfg.layout, check)).array() == 0.0).any();
    return constant ? NeesTest::RandomConstant : NeesTest::PerEpoch;
  });
}

std::string_view nees_test_name(NeesTest t) {
  return t == NeesTest::PerEpoch ? "epochs" : t == NeesTest::RandomConstant ? "constant" : "slow";
}

double min_effective_epochs(double confidence, double min_fraction) {
  if (!(min_fraction < confidence)) return std::numeric_limits<double>::infinity();
  const double gap = confidence - min_fraction;
  return 9.0 * confidence * (1.0 - confidence) / (gap * gap);
}

NeesTest nees_test_applied(const ConsistencyResult& r, NeesAt at, int check, double min_fraction) {
  const std::size_t c = static_cast<std::size_t>(check);
  const NeesTest model = r.test.at(c);
  if (model != NeesTest::PerEpoch) return model;
  return r.at(at).keff[c] < min_effective_epochs(r.confidence, min_fraction) ? NeesTest::Slow : NeesTest::PerEpoch;
}

bool nees_check_passes(const ConsistencyResult& r, NeesAt at, int check, double min_fraction) {
  const std::size_t c = static_cast<std::size_t>(check);
  const NeesSeries& ns = r.at(at);
  if (nees_test_applied(r, at, check, min_fraction) == NeesTest::PerEpoch) return ns.inside[c] >= min_fraction;
  return r.last_bounds[c].contains(ns.last[c]) && ns.mean_band[c].contains(ns.mean[c]);
}

namespace {

/// eᵀ P⁻¹ e over one block, on the correlation scale (diagonal scaling does not change it).
template <Block B, class V, class M>
double block_nees(const V& e, const M& P) {
  using D = Eigen::Matrix<double, B.dof, 1>;
  const D d = P.diagonal().template segment<B.dof>(B.idx).cwiseSqrt().cwiseInverse();
  const D es = d.cwiseProduct(e.template segment<B.dof>(B.idx));
  const Eigen::Matrix<double, B.dof, B.dof> C =
      d.asDiagonal() * P.template block<B.dof, B.dof>(B.idx, B.idx) * d.asDiagonal();
  return es.dot(C.ldlt().solve(es));
}

template <class L>
std::array<double, kMaxNeesChecks> all_nees(const StateVector<L>& e, const StateMatrix<L>& P) {
  std::array<double, kMaxNeesChecks> out{};
  out[0] = block_nees<Block{0, L::kSize}>(e, P);
  [&]<std::size_t... I>(std::index_sequence<I...>) { ((out[I + 1] = block_nees<L::blocks[I]>(e, P)), ...); }
  (std::make_index_sequence<L::blocks.size()>{});
  return out;
}

/// The filter's error state against the truth (see the header for the convention).
template <class L>
StateVector<L> error_state(const CalibrationFilterT<L>& f, const models::TruthState& truth,
                           const models::ImuParameters& truth_par) {
  const EstimateT<L> est = f.estimate();
  const nav::NavState& x = f.nav_state();
  const models::ImuParameters& c = est.calibration;
  // the true total drift and bias at this epoch (constant + Gauss–Markov + random walk); every
  // other calibration state is a constant of the run
  models::ImuParameters tru = truth_par;
  tru.gyro_bias = truth.gyro_bias_s;
  tru.accel_bias = truth.accel_bias_s;
  StateVector<L> e;
  seg<L::att>(e) = nav::attitude_error(x.q_s_n, truth.q_s_n);
  seg<L::vel>(e) = x.v_n - truth.v_n;
  seg<L::pos>(e) = models::position_difference_enu(x.position, truth.position);
  e.template tail<L::kCal>() = calibration_residual<L>(tru, c);
  return e - est.error_state;  // the part not yet fed back is the filter's estimate of the error
}

/// Streaming autocorrelation of a vector sequence at lags 1..L.
class Autocorrelation {
 public:
  explicit Autocorrelation(int lags)
      : ring_(static_cast<std::size_t>(lags)), c_(static_cast<std::size_t>(lags), Eigen::Vector3d::Zero()) {}
  void add(const Eigen::Vector3d& v) {
    const std::size_t L = ring_.size();
    for (std::size_t l = 1; l <= L && l <= k_; ++l) c_[l - 1] += v.cwiseProduct(ring_[(k_ - l) % L]);
    c0_ += v.cwiseAbs2();
    if (L > 0) ring_[k_ % L] = v;
    ++k_;
  }
  std::size_t count() const { return k_; }
  /// ρ(l) per axis
  Eigen::Vector3d rho(int l) const { return c_[static_cast<std::size_t>(l - 1)].cwiseQuotient(c0_); }

 private:
  std::vector<Eigen::Vector3d> ring_, c_;
  Eigen::Vector3d c0_ = Eigen::Vector3d::Zero();
  std::size_t k_ = 0;
};

/// Turns the error and covariance after the ZUPT of this sample into those before it (see the
/// header): the gain is K = P⁺Hᵀ R⁻¹, S = R (R − P⁺_vv)⁻¹ R; e⁻ = e⁺ + K r, P⁻ = P⁺ + K S Kᵀ.
template <class L>
void before_zupt(StateVector<L>& e, StateMatrix<L>& P, const Eigen::Vector3d& r, double r2) {
  const Eigen::Matrix<double, L::kSize, 3> K = P.template middleCols<3>(L::vel.idx) / r2;
  const Eigen::Matrix3d S = (r2 * r2) * (r2 * Eigen::Matrix3d::Identity() - blk<L::vel, L::vel>(P)).inverse();
  e += K * r;
  P += K * S * K.transpose();
}

template <class L>
RunTrace trace_run(const SimulationSetup& setup, const ConsistencyOptions& o, std::uint64_t seed) {
  const DrawnRun d = draw_run(setup, seed);
  models::Simulator sim(d.sim);
  nav::NavState x0;
  x0.t = sim.initial_sample().t;
  x0.q_s_n = nav::perturb_attitude(sim.initial_truth().q_s_n, d.attitude_error);
  x0.v_n = sim.initial_truth().v_n + d.velocity_error;
  x0.position = models::offset_position(sim.initial_truth().position, d.position_error);
  CalibrationFilterT<L> f(setup.filter, x0, sim.initial_sample(), setup.prior, setup.sim.site.position);

  RunTrace tr;
  const std::size_t n_epochs = static_cast<std::size_t>(std::floor(d.sim.duration_s / o.epoch_s + 1e-9));
  for (auto* v : {&tr.t, &tr.nis_t, &tr.nis}) v->reserve(n_epochs);
  for (auto& v : tr.nees) v.reserve(n_epochs);
  tr.nis_accepted.reserve(n_epochs);
  Autocorrelation ac(o.whiteness_lags);
  const double r2 = setup.filter.zupt_sigma_m_s * setup.filter.zupt_sigma_m_s;
  const Eigen::Matrix3d R = r2 * Eigen::Matrix3d::Identity();
  std::uint64_t zupts = 0;
  std::size_t k = 1;
  models::ImuSample sample;
  models::TruthState truth;
  while (sim.next(sample, truth)) {
    push_or_throw(f, sample);
    const FilterStats& st = f.stats();
    const bool zupt_now = st.zupt_accepted + st.zupt_rejected != zupts;
    if (zupt_now) {
      zupts = st.zupt_accepted + st.zupt_rejected;
      if (sample.t >= o.skip_s && !setup.filter.known_position) {
        // S from the covariance after the update: S⁻¹ = R⁻¹ (R − P⁺_vv) R⁻¹ for an accepted ZUPT
        // (exact for the optimal gain, R = σ²I); P_vv + R when the gate rejected it
        const Eigen::Matrix3d Pvv = blk<L::vel, L::vel>(f.covariance());
        const Eigen::Matrix3d S_inv =
            st.last_zupt_accepted ? ((R - Pvv) / (r2 * r2)).eval() : (Pvv + R).inverse().eval();
        const Eigen::LLT<Eigen::Matrix3d> llt(S_inv);
        if (llt.info() == Eigen::Success) {
          const Eigen::Vector3d& r = st.last_zupt_innovation;
          const Eigen::Vector3d nu = llt.matrixU() * r;  // νᵀν = rᵀS⁻¹r, cov(ν) = I
          tr.max_nis_mismatch = std::max(
              tr.max_nis_mismatch, std::abs(nu.squaredNorm() - st.last_zupt_nis) / std::max(1.0, st.last_zupt_nis));
          ac.add(nu);
        }
      }
    }
    if (sample.t >= k * o.epoch_s - 1e-9) {
      ++k;
      tr.t.push_back(sample.t);
      StateVector<L> e = error_state(f, truth, d.sim.truth);
      StateMatrix<L> P = f.covariance();
      tr.nees[1].push_back(all_nees<L>(e, P));
      tr.final_error.assign(e.data(), e.data() + e.size());
      const StateVector<L> sd = P.diagonal().cwiseSqrt();
      tr.final_sigma.assign(sd.data(), sd.data() + sd.size());
      if (zupt_now && st.last_zupt_accepted && !setup.filter.known_position)
        before_zupt<L>(e, P, st.last_zupt_innovation, r2);
      tr.nees[0].push_back(all_nees<L>(e, P));
      tr.nis_t.push_back(st.last_zupt_t);
      tr.nis.push_back(st.last_zupt_nis);
      tr.nis_accepted.push_back(st.last_zupt_accepted);
    }
  }
  tr.K = ac.count();
  for (int l = 1; l <= o.whiteness_lags; ++l) tr.rho.push_back(ac.rho(l));
  tr.health_failures = f.stats().health_failures;
  return tr;
}

/// Fractions of `values` (at times `t` ≥ skip) below, inside, above `b`, and their mean.
struct Tally {
  std::size_t n = 0, below = 0, inside = 0, above = 0;
  double sum = 0.0;
  void add(double v, const Interval& b) {
    ++n;
    sum += v;
    (v < b.lower ? below : v > b.upper ? above : inside)++;
  }
  double frac(std::size_t c) const { return n ? static_cast<double>(c) / static_cast<double>(n) : 0.0; }
  double mean() const { return n ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN(); }
};

}  // namespace

namespace {

/// Shortest text of v, for messages.
std::string num(double v) {
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

/// Throws std::invalid_argument on options or a filter configuration the check cannot take.
void check_consistency_options_impl(const SimulationSetup& setup, const ConsistencyOptions& o) {
  if (o.runs < 2) throw std::invalid_argument("consistency: need at least 2 runs");
  if (!(o.epoch_s > 0.0) || !std::isfinite(o.epoch_s)) throw std::invalid_argument("consistency: epoch must be > 0 s");
  if (!(o.skip_s >= 0.0) || !(o.skip_s < setup.sim.duration_s))
    throw std::invalid_argument("consistency: skip must be >= 0 s and shorter than the run");
  if (!(o.confidence > 0.0 && o.confidence < 1.0) || !(o.final_confidence > 0.0 && o.final_confidence < 1.0))
    throw std::invalid_argument("consistency: confidences must be in (0, 1)");
  if (o.whiteness_lags < 1) throw std::invalid_argument("consistency: need at least one whiteness lag");
  const double dt = 1.0 / setup.sim.rate_hz;
  if (o.epoch_s < dt)
    throw std::invalid_argument("consistency: the epoch " + num(o.epoch_s) + " s is shorter than the sample interval " +
                                num(dt) + " s");
  // resource estimate before allocating: every run keeps a trace of a few numbers per epoch
  const double epochs = std::floor(setup.sim.duration_s / o.epoch_s + 1e-9) * static_cast<double>(o.runs);
  const double bytes = epochs * ((3.0 + 2.0 * kMaxNeesChecks) * sizeof(double) + 1.0);
  if (bytes > o.max_trace_bytes)
    throw std::invalid_argument("consistency: " + std::to_string(o.runs) + " runs of " + num(setup.sim.duration_s) +
                                " s at epochs of " + num(o.epoch_s) + " s would keep " +
                                num(std::round(bytes / 1e8) / 10.0) + " GB of traces (at most " +
                                num(o.max_trace_bytes / 1e9) + " GB): fewer runs or a longer epoch");
  validate(setup.filter);
}

}  // namespace

void check_consistency_options(const SimulationSetup& setup, const ConsistencyOptions& o) {
  check_consistency_options_impl(setup, o);
}

std::vector<RunTrace> trace_runs(const SimulationSetup& setup, const ConsistencyOptions& o,
                                 const std::vector<int>& runs, const std::function<void(double)>& progress) {
  const int n = static_cast<int>(runs.size());
  std::vector<RunTrace> traces(runs.size());
  if (n == 0) return traces;
  std::atomic<int> next{0};
  std::mutex mutex;
  std::exception_ptr error;
  int done = 0;
  auto worker = [&] {
    for (int i; (i = next++) < n;) {
      const std::size_t si = static_cast<std::size_t>(i);
      try {
        const std::uint64_t seed = o.first_seed + static_cast<std::uint64_t>(runs[si]);
        traces[si] = with_layout(setup.filter.layout, [&]<class L>(L) { return trace_run<L>(setup, o, seed); });
      } catch (...) {
        const std::lock_guard lock(mutex);
        if (!error) error = std::current_exception();
        next = n;
        return;
      }
      const std::lock_guard lock(mutex);
      ++done;
      if (progress) progress(static_cast<double>(done) / n);
    }
  };
  const int hw = static_cast<int>(std::thread::hardware_concurrency());
  const int n_threads = std::clamp(o.threads > 0 ? o.threads : std::max(1, hw), 1, n);
  std::vector<std::thread> pool;
  for (int i = 1; i < n_threads; ++i) pool.emplace_back(worker);
  worker();
  for (std::thread& th : pool) th.join();
  if (error) std::rethrow_exception(error);
  return traces;
}

namespace {

/// NeesSeries::mean_se, mean_band and keff of evaluation point `a`, from the runs' time-means
/// (accumulated in run order).
void time_mean_spread(const std::vector<RunTrace>& traces, const ConsistencyOptions& o, ConsistencyResult& r,
                      std::size_t a) {
  const std::size_t n = traces.size(), ne = r.t.size(), nc = static_cast<std::size_t>(r.checks);
  NeesSeries& ns = r.nees[a];
  std::vector<std::array<double, kMaxNeesChecks>> m(n);  // per run: the time-mean
  std::vector<std::array<double, kMaxNeesChecks>> sq(ne);  // per epoch: Σ_j (NEES_j − ANEES)²
  std::size_t used = 0;
  for (std::size_t j = 0; j < n; ++j) {
    m[j].fill(0.0);
    used = 0;
    for (std::size_t k = 0; k < ne; ++k) {
      if (r.t[k] < o.skip_s) continue;
      ++used;
      for (std::size_t c = 0; c < nc; ++c) {
        const double v = traces[j].nees[a][k][c];
        m[j][c] += v;
        sq[k][c] += (v - ns.anees[k][c]) * (v - ns.anees[k][c]);
      }
    }
  }
  const double t = student_t_quantile(0.5 * (1.0 + o.final_confidence), static_cast<double>(n - 1));
  for (std::size_t c = 0; c < nc; ++c) {
    double mean = 0.0, var = 0.0, pooled = 0.0;
    for (std::size_t j = 0; j < n; ++j) mean += (m[j][c] /= static_cast<double>(used)) / static_cast<double>(n);
    for (std::size_t j = 0; j < n; ++j) var += (m[j][c] - mean) * (m[j][c] - mean) / static_cast<double>(n - 1);
    for (std::size_t k = 0; k < ne; ++k)
      if (r.t[k] >= o.skip_s) pooled += sq[k][c] / static_cast<double>(n - 1) / static_cast<double>(used);
    const double dof = nees_check_dof(r.layout, static_cast<int>(c));
    ns.mean_se[c] = std::sqrt(var / static_cast<double>(n));
    ns.mean_band[c] = {dof - t * ns.mean_se[c], dof + t * ns.mean_se[c]};
    ns.keff[c] = var > 0.0 ? std::min(static_cast<double>(used), pooled / var) : static_cast<double>(used);
  }
}

/// The average NEES of every check before and after the ZUPTs, and its fractions in the bounds.
void reduce_nees(const std::vector<RunTrace>& traces, const ConsistencyOptions& o, ConsistencyResult& r) {
  const int n = r.runs;
  const std::size_t ne = r.t.size();
  for (int c = 0; c < r.checks; ++c) {
    r.nees_bounds[static_cast<std::size_t>(c)] = average_chi2_bounds(n, nees_check_dof(r.layout, c), o.confidence);
    r.last_bounds[static_cast<std::size_t>(c)] = average_chi2_bounds(n, nees_check_dof(r.layout, c), o.final_confidence);
  }
  for (std::size_t a = 0; a < 2; ++a) {
    NeesSeries& ns = r.nees[a];
    ns.anees.assign(ne, {});
    for (const RunTrace& tr : traces) {
      if (tr.t.size() != ne) throw std::logic_error("consistency: runs with different epoch grids");
      for (std::size_t k = 0; k < ne; ++k)
        for (std::size_t c = 0; c < static_cast<std::size_t>(r.checks); ++c) ns.anees[k][c] += tr.nees[a][k][c] / n;
    }
    time_mean_spread(traces, o, r, a);
    for (std::size_t c = 0; c < static_cast<std::size_t>(r.checks); ++c) {
      Tally tally;
      for (std::size_t k = 0; k < ne; ++k)
        if (r.t[k] >= o.skip_s) tally.add(ns.anees[k][c], r.nees_bounds[c]);
      ns.inside[c] = tally.frac(tally.inside);
      ns.below[c] = tally.frac(tally.below);
      ns.above[c] = tally.frac(tally.above);
      ns.mean[c] = tally.mean();
      ns.last[c] = ne ? ns.anees[ne - 1][c] : std::numeric_limits<double>::quiet_NaN();
    }
  }
}

/// The average NIS at the grid epochs with a new ZUPT accepted in every run, and its fractions.
void reduce_nis(const std::vector<RunTrace>& traces, const ConsistencyOptions& o, ConsistencyResult& r) {
  const int n = r.runs;
  const RunTrace& first = traces.front();
  r.nis_bounds = average_chi2_bounds(n, 3, o.confidence);
  Tally nis;
  double last_t = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < r.t.size(); ++k) {
    const double tz = first.nis_t[k];
    if (!(tz > last_t)) continue;  // no new ZUPT since the previous epoch
    last_t = tz;
    bool all = true;
    double sum = 0.0;
    for (const RunTrace& tr : traces) {
      all = all && tr.nis_accepted[k];
      sum += tr.nis[k];
    }
    if (!all) {
      ++r.nis_excluded;
      continue;
    }
    r.nis_t.push_back(tz);
    r.anis.push_back(sum / n);
    if (tz >= o.skip_s) nis.add(sum / n, r.nis_bounds);
  }
  r.nis_inside = nis.frac(nis.inside);
  r.nis_below = nis.frac(nis.below);
  r.nis_above = nis.frac(nis.above);
  r.nis_mean = nis.mean();
}

/// The fraction of the innovations' autocorrelations inside ±1.96/√K, and the mean ρ(1).
void reduce_whiteness(const std::vector<RunTrace>& traces, const ConsistencyOptions& o, ConsistencyResult& r) {
  const int n = r.runs;
  r.lags = o.whiteness_lags;
  std::size_t inside = 0, total = 0;
  double rho1 = 0.0;
  for (const RunTrace& tr : traces) {
    if (tr.K == 0) continue;
    const double bound = 1.96 / std::sqrt(static_cast<double>(tr.K));
    if (r.whiteness_bound == 0.0) r.whiteness_bound = bound;
    for (const Eigen::Vector3d& rho : tr.rho)
      for (int i = 0; i < 3; ++i, ++total) inside += std::abs(rho[i]) <= bound;
    rho1 += tr.rho.front().mean() / n;
  }
  r.whiteness_inside = total ? static_cast<double>(inside) / static_cast<double>(total) : 0.0;
  r.mean_rho1 = rho1;
}

}  // namespace

ConsistencyResult reduce_consistency(const SimulationSetup& setup, const ConsistencyOptions& o,
                                     const std::vector<RunTrace>& traces) {
  if (traces.size() != static_cast<std::size_t>(o.runs) || traces.empty())
    throw std::invalid_argument("consistency: " + std::to_string(traces.size()) + " traces for " +
                                std::to_string(o.runs) + " runs");
  // reduce in run order: independent of the number of threads and processes
  ConsistencyResult r;
  r.layout = setup.filter.layout;
  r.checks = nees_check_count(r.layout);
  r.runs = o.runs;
  r.confidence = o.confidence;
  r.final_confidence = o.final_confidence;
  r.t = traces.front().t;
  for (int c = 0; c < r.checks; ++c) r.test[static_cast<std::size_t>(c)] = nees_check_test(c, setup.filter);
  reduce_nees(traces, o, r);
  for (const RunTrace& tr : traces) {
    r.health_failures += tr.health_failures;
    r.max_nis_mismatch = std::max(r.max_nis_mismatch, tr.max_nis_mismatch);
  }
  reduce_nis(traces, o, r);
  reduce_whiteness(traces, o, r);
  const auto size = static_cast<std::size_t>(nees_check_dof(r.layout, 0));
  r.final_rms_error.assign(size, 0.0);
  r.final_rms_sigma.assign(size, 0.0);
  for (const RunTrace& tr : traces)
    for (std::size_t i = 0; i < r.final_rms_error.size() && i < tr.final_error.size(); ++i) {
      r.final_rms_error[i] += tr.final_error[i] * tr.final_error[i] / o.runs;
      r.final_rms_sigma[i] += tr.final_sigma[i] * tr.final_sigma[i] / o.runs;
    }
  for (double& v : r.final_rms_error) v = std::sqrt(v);
  for (double& v : r.final_rms_sigma) v = std::sqrt(v);
  return r;
}

ConsistencyResult run_consistency(const SimulationSetup& setup, const ConsistencyOptions& o,
                                  const std::function<void(double)>& progress) {
  check_consistency_options(setup, o);
  const auto start = std::chrono::steady_clock::now();
  std::vector<int> all(static_cast<std::size_t>(o.runs));
  for (int j = 0; j < o.runs; ++j) all[static_cast<std::size_t>(j)] = j;
  ConsistencyResult r = reduce_consistency(setup, o, trace_runs(setup, o, all, progress));
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

// ---- traces as bytes -------------------------------------------------------------------------

namespace {

constexpr std::uint64_t kTraceMagic = 0x72696e7374726331ull;  // "rinstrc1"

class ByteWriter {
 public:
  template <typename T>
  void put(const T& v) {
    const char* p = reinterpret_cast<const char*>(&v);
    out.insert(out.end(), p, p + sizeof(T));
  }
  template <typename T>
  void put_vector(const std::vector<T>& v) {
    put(static_cast<std::uint64_t>(v.size()));
    const char* p = reinterpret_cast<const char*>(v.data());
    out.insert(out.end(), p, p + v.size() * sizeof(T));
  }
  std::vector<char> out;
};

class ByteReader {
 public:
  ByteReader(const char* data, std::size_t size) : p_(data), end_(data + size) {}
  template <typename T>
  T get() {
    T v;
    take(&v, sizeof(T));
    return v;
  }
  template <typename T>
  std::vector<T> get_vector() {
    const std::uint64_t n = get<std::uint64_t>();
    if (n > static_cast<std::uint64_t>(end_ - p_) / sizeof(T)) fail();
    std::vector<T> v(static_cast<std::size_t>(n));
    take(v.data(), v.size() * sizeof(T));
    return v;
  }
  bool done() const { return p_ == end_; }
  [[noreturn]] static void fail() { throw std::invalid_argument("consistency: a run trace buffer is cut or corrupt"); }

 private:
  void take(void* dst, std::size_t n) {
    if (n > static_cast<std::size_t>(end_ - p_)) fail();
    std::memcpy(dst, p_, n);
    p_ += n;
  }
  const char* p_;
  const char* end_;
};

}  // namespace

std::vector<char> pack_trace(const RunTrace& tr) {
  ByteWriter w;
  w.put(kTraceMagic);
  w.put(static_cast<std::uint64_t>(kMaxNeesChecks));
  for (const auto& v : tr.nees) w.put_vector(v);
  w.put_vector(tr.t);
  w.put_vector(tr.nis_t);
  w.put_vector(tr.nis);
  w.put_vector(tr.nis_accepted);
  std::vector<double> rho;
  for (const Eigen::Vector3d& r : tr.rho) rho.insert(rho.end(), r.data(), r.data() + 3);
  w.put_vector(rho);
  w.put(static_cast<std::uint64_t>(tr.K));
  w.put(tr.max_nis_mismatch);
  w.put(tr.health_failures);
  w.put_vector(tr.final_error);
  w.put_vector(tr.final_sigma);
  return std::move(w.out);
}

RunTrace unpack_trace(const char* data, std::size_t size) {
  ByteReader r(data, size);
  if (r.get<std::uint64_t>() != kTraceMagic || r.get<std::uint64_t>() != static_cast<std::uint64_t>(kMaxNeesChecks))
    ByteReader::fail();
  RunTrace tr;
  for (auto& v : tr.nees) v = r.get_vector<std::array<double, kMaxNeesChecks>>();
  tr.t = r.get_vector<double>();
  tr.nis_t = r.get_vector<double>();
  tr.nis = r.get_vector<double>();
  tr.nis_accepted = r.get_vector<char>();
  const std::vector<double> rho = r.get_vector<double>();
  if (rho.size() % 3 != 0) ByteReader::fail();
  for (std::size_t i = 0; i < rho.size(); i += 3) tr.rho.emplace_back(rho[i], rho[i + 1], rho[i + 2]);
  tr.K = static_cast<std::size_t>(r.get<std::uint64_t>());
  tr.max_nis_mismatch = r.get<double>();
  tr.health_failures = r.get<std::uint64_t>();
  tr.final_error = r.get_vector<double>();
  tr.final_sigma = r.get_vector<double>();
  if (!r.done()) ByteReader::fail();
  return tr;
}

}  // namespace rins::filter
