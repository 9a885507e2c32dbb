#include "filter/analysis/tuning.hpp"

#include <nlopt.hpp>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>

namespace rins::filter {

const char* name(TuneParam p) {
  switch (p) {
    case TuneParam::gyro_arw: return "arw";
    case TuneParam::accel_vrw: return "vrw";
    case TuneParam::gyro_bias_rw: return "gyro_bias_rw";
    case TuneParam::accel_bias_rw: return "accel_bias_rw";
    case TuneParam::zupt_sigma: return "zupt";
    case TuneParam::dbeta_rw: return "dbeta_rw";
    case TuneParam::lever_arm_rw: return "lever_arm_rw";
  }
  return "?";
}

std::optional<TuneParam> parse_tune_param(std::string_view s) {
  for (const TuneParam p : kAllTuneParams)
    if (s == name(p)) return p;
  return std::nullopt;
}

double& value(FilterConfig& c, TuneParam p) {
  switch (p) {
    case TuneParam::gyro_arw: return c.noise.gyro_arw;
    case TuneParam::accel_vrw: return c.noise.accel_vrw;
    case TuneParam::gyro_bias_rw: return c.noise.gyro_bias_rw;
    case TuneParam::accel_bias_rw: return c.noise.accel_bias_rw;
    case TuneParam::zupt_sigma: return c.zupt_sigma_m_s;
    case TuneParam::dbeta_rw: return c.noise.dbeta_rw;
    case TuneParam::lever_arm_rw: return c.noise.lever_arm_rw;
  }
  throw std::invalid_argument("tune: unknown parameter");
}

double value(const FilterConfig& c, TuneParam p) { return value(const_cast<FilterConfig&>(c), p); }

double truth_equivalent(const models::ImuNoise& n, TuneParam p, double base_velocity_sigma) {
  // random walk with the short-term increment variance of a Gauss–Markov process: 2σ²/τ
  auto rw = [](double sigma, double tau, double walk) { return std::sqrt(2.0 * sigma * sigma / tau + walk * walk); };
  switch (p) {
    case TuneParam::gyro_arw: return n.gyro_arw;
    case TuneParam::accel_vrw: return n.accel_vrw;
    case TuneParam::gyro_bias_rw: return rw(n.gyro_bias_instability, n.gyro_bias_corr_time_s, n.gyro_rate_random_walk);
    case TuneParam::accel_bias_rw: return rw(n.accel_bias_instability, n.accel_bias_corr_time_s, n.accel_random_walk);
    case TuneParam::zupt_sigma: return base_velocity_sigma;
    case TuneParam::dbeta_rw:
    case TuneParam::lever_arm_rw: return 0.0;
  }
  return 0.0;
}

double log_likelihood(const TuningRun& run, FilterConfig cfg) {
  cfg.gate_chi2 = 0.0;  // smooth objective: every ZUPT counts
  return with_layout(cfg.layout, [&]<class L>(L) {
    CalibrationFilterT<L> f(cfg, run.initial, run.first, run.prior, run.site);
    for (const models::ImuSample& s : run.samples) push_or_throw(f, s);
    const double ll = f.stats().log_likelihood;
    return f.stats().health_failures == 0 && std::isfinite(ll) ? ll : -std::numeric_limits<double>::infinity();
  });
}

void add_base_velocity_noise(std::vector<models::ImuSample>& samples, const std::vector<Eigen::Quaterniond>& q_s_n,
                             double sigma_m_s, std::uint64_t seed) {
  if (q_s_n.size() != samples.size()) throw std::invalid_argument("add_base_velocity_noise: one attitude per sample");
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, sigma_m_s);
  Eigen::Vector3d u_prev = Eigen::Vector3d::Zero();  // the base is still at the initial epoch
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const Eigen::Vector3d u(normal(rng), normal(rng), normal(rng));
    samples[k].dvel += q_s_n[k].conjugate() * (u - u_prev);
    u_prev = u;
  }
}

namespace {

nlopt::algorithm nlopt_algorithm(TuneAlgorithm a) {
  switch (a) {
    case TuneAlgorithm::bobyqa: return nlopt::LN_BOBYQA;
    case TuneAlgorithm::sbplx: return nlopt::LN_SBPLX;
    case TuneAlgorithm::neldermead: return nlopt::LN_NELDERMEAD;
  }
  return nlopt::LN_BOBYQA;
}

std::string describe(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "stopval reached";
    case nlopt::FTOL_REACHED: return "ftol reached";
    case nlopt::XTOL_REACHED: return "xtol reached";
    case nlopt::MAXEVAL_REACHED: return "max evaluations reached";
    case nlopt::MAXTIME_REACHED: return "max time reached";
    default: return "nlopt result " + std::to_string(static_cast<int>(r));
  }
}

/// The objective over ln p, with its evaluation count and the best point of the searches.
class Objective {
 public:
  Objective(const TuningRun& run, const FilterConfig& start, const TuneOptions& o,
            const std::function<void(const TuneEvaluation&)>& on_evaluation)
      : run_(run), start_(start), o_(o), on_evaluation_(on_evaluation) {}

  FilterConfig config(const std::vector<double>& x) const {
    FilterConfig c = start_;
    for (std::size_t i = 0; i < x.size(); ++i) value(c, o_.params[i]) = std::exp(x[i]);
    return c;
  }
  double log_prior(const std::vector<double>& x) const {
    double lp = 0.0;
    for (const LogPrior& p : o_.priors)
      for (std::size_t i = 0; i < x.size(); ++i)
        if (o_.params[i] == p.param) lp -= 0.5 * std::pow((x[i] - std::log(p.centre)) / p.sigma_ln, 2);
    return lp;
  }
  /// "name = value, ..." of a point, SI.
  std::string point(const std::vector<double>& x) const {
    std::string s;
    for (std::size_t i = 0; i < x.size(); ++i)
      s += (i ? ", " : "") + std::string(name(o_.params[i])) + " = " + std::to_string(std::exp(x[i]));
    return s;
  }
  /// Evaluates the points (o.threads at a time), reports them in order; returns the objectives.
  std::vector<double> evaluate(const std::vector<std::vector<double>>& xs, const char* stage) {
    std::vector<double> ll(xs.size());
    const std::size_t procs = o_.share ? static_cast<std::size_t>(std::max(1, o_.processes)) : 1;
    const std::size_t me = procs > 1 ? static_cast<std::size_t>(o_.process) : 0;
    std::vector<std::size_t> mine;  // this process's points
    for (std::size_t k = me; k < xs.size(); k += procs) mine.push_back(k);
    const std::size_t workers = std::min<std::size_t>(std::max(1, o_.threads), std::max<std::size_t>(1, mine.size()));
    std::vector<std::exception_ptr> errors(workers);
    auto work = [&](std::size_t w) {
      std::size_t i = w;
      try {
        for (; i < mine.size(); i += workers) ll[mine[i]] = log_likelihood(run_, config(xs[mine[i]]));
      } catch (const std::exception& e) {  // a failure of the tuning, not of its input
        errors[w] = std::make_exception_ptr(
            std::runtime_error(std::string("tune: a filter run failed in the ") + stage + " stage at " +
                               point(xs[mine[i]]) + ": " + e.what()));
      } catch (...) {
        errors[w] = std::current_exception();
      }
    };
    std::vector<std::thread> pool;
    for (std::size_t w = 1; w < workers; ++w) pool.emplace_back(work, w);
    work(0);
    for (std::thread& t : pool) t.join();
    std::exception_ptr error;
    for (const std::exception_ptr& e : errors)
      if (e && !error) error = e;
    if (procs > 1) {  // every process's values, so that all take the same path
      std::vector<double> out;
      for (const std::size_t k : mine) out.push_back(ll[k]);
      out.push_back(error ? 1.0 : 0.0);
      const std::vector<std::vector<double>> all = o_.share(out);
      if (error) std::rethrow_exception(error);
      if (all.size() != procs) throw std::logic_error("tune: share returned the values of another number of processes");
      for (std::size_t p = 0; p < procs; ++p) {
        const std::vector<double>& v = all[p];
        const std::size_t n = xs.size() > p ? (xs.size() - p + procs - 1) / procs : 0;
        if (v.size() != n + 1) throw std::logic_error("tune: a process shared a batch of another size");
        if (v.back() != 0.0)
          throw std::runtime_error(std::string("tune: a filter run failed in the ") + stage + " stage on process " +
                                   std::to_string(p));
        for (std::size_t i = 0; i < n; ++i) ll[p + i * procs] = v[i];
      }
    }
    if (error) std::rethrow_exception(error);
    std::vector<double> f(xs.size());
    for (std::size_t k = 0; k < xs.size(); ++k) {
      f[k] = ll[k] + log_prior(xs[k]);
      TuneEvaluation e{++count_, stage, {}, ll[k], f[k]};
      for (const double v : xs[k]) e.values.push_back(std::exp(v));
      if (f[k] > best_f_) best_f_ = f[k], best_ll_ = ll[k], best_x_ = xs[k];
      if (on_evaluation_) on_evaluation_(e);
    }
    return f;
  }

  /// One NLopt search from the best point so far, with per-parameter steps and tolerances.
  std::string search(const std::vector<double>& lo, const std::vector<double>& hi, const std::vector<double>& step,
                     const std::vector<double>& xtol, int budget, const char* stage) {
    stage_ = stage;
    nlopt::opt opt(nlopt_algorithm(o_.algorithm), static_cast<unsigned>(lo.size()));
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_max_objective(
        [](const std::vector<double>& x, std::vector<double>&, void* self) {
          Objective& f = *static_cast<Objective*>(self);
          double v = 0.0;
          try {
            v = f.evaluate({x}, f.stage_)[0];
          } catch (...) {  // NLopt would turn it into its own error: keep it, stop the search
            f.failure_ = std::current_exception();
            throw nlopt::forced_stop();
          }
          return std::isfinite(v) ? v : -1e30;  // model-based methods need a finite value: a very bad point
        },
        this);
    opt.set_xtol_abs(xtol);
    opt.set_ftol_abs(o_.ftol_abs);
    opt.set_maxeval(budget);
    opt.set_initial_step(step);
    std::vector<double> x = best_x_;
    double fx = 0.0;
    try {
      return describe(opt.optimize(x, fx));
    } catch (const nlopt::roundoff_limited&) {
      return "roundoff limited";
    } catch (const nlopt::forced_stop&) {
      if (failure_) std::rethrow_exception(failure_);
      throw std::runtime_error(std::string("tune: the ") + stage + " search was stopped");
    } catch (const std::invalid_argument& e) {  // our bounds, steps or tolerances: not the user's input
      throw std::runtime_error(std::string("tune: the optimizer failed in the ") + stage + " search: " + e.what());
    } catch (const std::runtime_error& e) {
      return std::string("nlopt failure: ") + e.what();
    }
  }

  int count_ = 0;
  double best_f_ = -std::numeric_limits<double>::infinity(), best_ll_ = best_f_;
  std::vector<double> best_x_;

 private:
  const TuningRun& run_;
  const FilterConfig& start_;
  const TuneOptions& o_;
  const std::function<void(const TuneEvaluation&)>& on_evaluation_;
  const char* stage_ = "";
  std::exception_ptr failure_;  ///< what stopped the search from inside the objective
};

/// Central-difference stencil of the Hessian over `idx` at x with steps h: f(x ± h_a e_a) for
/// each a, then f(x ± h_a e_a ± h_b e_b) for each a < b.
std::vector<std::vector<double>> stencil(const std::vector<double>& x, const std::vector<std::size_t>& idx,
                                         const std::vector<double>& h, bool diagonal_only) {
  std::vector<std::vector<double>> pts;
  auto at = [&](std::size_t a, double sa, std::size_t b, double sb) {
    std::vector<double> p = x;
    p[idx[a]] += sa * h[idx[a]];
    p[idx[b]] += sb * h[idx[b]];
    return p;
  };
  for (std::size_t a = 0; a < idx.size(); ++a) {
    pts.push_back(at(a, 1, a, 0));
    pts.push_back(at(a, -1, a, 0));
    if (!diagonal_only)
      for (std::size_t b = a + 1; b < idx.size(); ++b)
        for (const double sa : {1.0, -1.0})
          for (const double sb : {1.0, -1.0}) pts.push_back(at(a, sa, b, sb));
  }
  return pts;
}

/// Throws std::invalid_argument on options the search cannot take.
void check_options(const TuneOptions& o) {
  if (o.params.empty()) throw std::invalid_argument("tune: no parameter to tune");
  if (!(o.bound_decades > 0.0) || !(o.initial_step_ln > 0.0) || !(o.xtol_sigma > 0.0) || !(o.ftol_abs >= 0.0) ||
      o.max_evals < 1 || o.coarse_evals < 0)
    throw std::invalid_argument(
        "tune: bound_decades, initial_step_ln, xtol_sigma must be > 0, ftol_abs >= 0, max_evals >= 1");
  for (const LogPrior& p : o.priors)
    if (!(p.centre > 0.0) || !(p.sigma_ln > 0.0))
      throw std::invalid_argument(std::string("tune: the prior on ") + name(p.param) + " needs centre > 0, sigma > 0");
}

/// The search over ln p: the start and the bounds ln p_start ± bound_decades decades.
struct SearchSpace {
  std::vector<double> x, lo, hi;
};

/// The search space of the parameters (each once, its start > 0); their start and bounds (SI) into `r`.
SearchSpace search_space(const FilterConfig& start, const TuneOptions& o, TuneResult& r) {
  const std::size_t n = o.params.size();
  SearchSpace s{std::vector<double>(n), std::vector<double>(n), std::vector<double>(n)};
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < i; ++j)
      if (o.params[j] == o.params[i]) throw std::invalid_argument(std::string("tune: ") + name(o.params[i]) + " twice");
    const double v = value(start, o.params[i]);
    if (!(v > 0.0) || !std::isfinite(v))
      throw std::invalid_argument(std::string("tune: the start value of ") + name(o.params[i]) +
                                  " must be > 0 (the search is over its logarithm)");
    s.x[i] = std::log(v);
    s.lo[i] = s.x[i] - o.bound_decades * std::log(10.0);
    s.hi[i] = s.x[i] + o.bound_decades * std::log(10.0);
    r.start.push_back(v);
    r.lower.push_back(std::exp(s.lo[i]));
    r.upper.push_back(std::exp(s.hi[i]));
  }
  return s;
}

/// The coarse search, then, with the conditional σ of each ln p at the coarse optimum (from a
/// curvature probe) as steps and tolerances, the rescaled one. Returns those σ: the scales of the
/// Hessian (0.1 where the budget left no probe).
std::vector<double> two_stage_search(Objective& f, const SearchSpace& s, const TuneOptions& o, std::string& stop_reason) {
  const std::size_t n = s.x.size();
  std::vector<std::size_t> all(n);
  for (std::size_t i = 0; i < n; ++i) all[i] = i;
  const std::vector<double> step(n, o.initial_step_ln), coarse_xtol(n, 0.01 * o.initial_step_ln);
  const int coarse = std::min(o.max_evals, o.coarse_evals > 0 ? o.coarse_evals : 8 * static_cast<int>(n + 1));
  stop_reason = "coarse: " + f.search(s.lo, s.hi, step, coarse_xtol, coarse, "coarse");

  std::vector<double> scale(n, 0.1);
  if (f.count_ + static_cast<int>(2 * n) < o.max_evals) {
    const double f1 = f.best_f_;
    const std::vector<double> fv = f.evaluate(stencil(f.best_x_, all, scale, true), "probe");
    for (std::size_t i = 0; i < n; ++i) {
      const double c = (fv[2 * i] - 2.0 * f1 + fv[2 * i + 1]) / (scale[i] * scale[i]);
      scale[i] = std::clamp(c < 0.0 ? 1.0 / std::sqrt(-c) : 1.0, 0.002, 0.5);
    }
    std::vector<double> xtol(n);
    for (std::size_t i = 0; i < n; ++i) xtol[i] = o.xtol_sigma * scale[i];
    if (f.count_ < o.max_evals)
      stop_reason += "; rescaled: " + f.search(s.lo, s.hi, scale, xtol, o.max_evals - f.count_, "rescaled");
  }
  return scale;
}

/// r.sigma_ln from the central-difference Hessian of the objective at the optimum x (steps h) over
/// the parameters not at a bound.
void hessian_sigmas(Objective& f, const std::vector<double>& x, const std::vector<double>& h, TuneResult& r) {
  std::vector<std::size_t> free;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!r.at_bound[i]) free.push_back(i);
  const std::size_t m = free.size();
  if (m == 0) return;
  const std::vector<double> fv = f.evaluate(stencil(x, free, h, false), "hessian");
  r.hessian_evaluations = static_cast<int>(fv.size());
  Eigen::MatrixXd H(m, m);
  std::size_t k = 0;
  for (std::size_t a = 0; a < m; ++a) {
    const double ha = h[free[a]];
    H(a, a) = (fv[k] - 2.0 * r.objective + fv[k + 1]) / (ha * ha);
    k += 2;
    for (std::size_t b = a + 1; b < m; ++b, k += 4)
      H(a, b) = H(b, a) = (fv[k] - fv[k + 1] - fv[k + 2] + fv[k + 3]) / (4.0 * ha * h[free[b]]);
  }
  if (!H.allFinite()) return;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(-H);
  if (eig.eigenvalues().minCoeff() > 0.0) {
    const Eigen::MatrixXd C =
        eig.eigenvectors() * eig.eigenvalues().cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
    for (std::size_t a = 0; a < m; ++a) r.sigma_ln[free[a]] = std::sqrt(C(a, a));
  } else {
    for (std::size_t a = 0; a < m; ++a)
      if (H(a, a) < 0.0) r.sigma_ln[free[a]] = 1.0 / std::sqrt(-H(a, a));
  }
}

}  // namespace

TuneResult tune(const TuningRun& run, const FilterConfig& start, const TuneOptions& o,
                const std::function<void(const TuneEvaluation&)>& on_evaluation) {
  check_options(o);
  validate(start);
  TuneResult r;
  r.params = o.params;
  const std::size_t n = o.params.size();
  const SearchSpace s = search_space(start, o, r);
  Objective f(run, start, o, on_evaluation);
  r.start_log_likelihood = f.evaluate({s.x}, "coarse")[0] - f.log_prior(s.x);
  if (!std::isfinite(r.start_log_likelihood)) throw std::runtime_error("tune: the filter fails at the start values");
  const std::vector<double> scale = two_stage_search(f, s, o, r.stop_reason);
  r.evaluations = f.count_;
  const std::vector<double> x = f.best_x_;
  r.objective = f.best_f_;
  r.log_likelihood = f.best_ll_;
  r.config = f.config(x);
  r.config.gate_chi2 = start.gate_chi2;
  for (std::size_t i = 0; i < n; ++i) {
    r.values.push_back(std::exp(x[i]));
    r.at_bound.push_back(x[i] - s.lo[i] < 0.01 || s.hi[i] - x[i] < 0.01);
  }
  r.sigma_ln.assign(n, std::numeric_limits<double>::quiet_NaN());
  if (o.hessian) hessian_sigmas(f, x, scale, r);
  return r;
}

}  // namespace rins::filter
