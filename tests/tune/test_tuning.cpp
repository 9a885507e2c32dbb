// The objective of the tuner (filter/analysis/tuning.hpp): the innovation log-likelihood prefers the true
// white-noise densities, the ZUPT noise has no truth on a still base, the options are checked.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "tune/tune_support.hpp"

namespace rins::test {
namespace {

using filter::TuneParam;

/// 20 min of the shipped scenario, its filter noise at the simulator's values.
struct Short {
  config::Scenario s = [] {
    config::Scenario s = load_shipped("zhang2015");
    s.sim.duration_s = 1200.0;
    return s;
  }();
  filter::FilterConfig truth = [this] {
    filter::FilterConfig c = s.filter;
    for (const TuneParam p : {TuneParam::gyro_arw, TuneParam::accel_vrw, TuneParam::gyro_bias_rw, TuneParam::accel_bias_rw})
      filter::value(c, p) = filter::truth_equivalent(s.sim.noise, p);
    c.zupt_sigma_m_s = 1e-4;  // the white base velocity simulate_run(s, 1e-4) adds: the ZUPT noise's truth
    return c;
  }();
};

TEST(TuneObjective, PrefersTheTrueWhiteNoiseDensities) {
  const Short d;
  const filter::TuningRun run = simulate_run(d.s, 1e-4);  // d.truth's ZUPT σ is then the truth
  const double at_truth = filter::log_likelihood(run, d.truth);
  for (const TuneParam p : {TuneParam::gyro_arw, TuneParam::accel_vrw, TuneParam::zupt_sigma})
    for (const double k : {3.0, 1.0 / 3.0}) {
      filter::FilterConfig c = d.truth;
      filter::value(c, p) *= k;
      const double ll = filter::log_likelihood(run, c);
      std::printf("[measured] %s x%.3f: log-likelihood %+.2f relative to the truth\n", filter::name(p), k, ll - at_truth);
      EXPECT_LT(ll, at_truth - 5.0) << filter::name(p) << " x" << k;
    }
}

TEST(TuneObjective, ZuptNoiseHasNoTruthOnAStillBase) {
  // ZUPTs of a perfectly still base measure without noise: below the velocity uncertainty the
  // filter predicts (~10 µm/s) the ZUPT σ no longer matters; above it the likelihood falls.
  const Short d;
  const filter::TuningRun run = simulate_run(d.s);
  auto ll = [&](double sigma) {
    filter::FilterConfig c = d.truth;
    c.zupt_sigma_m_s = sigma;
    return filter::log_likelihood(run, c);
  };
  const double tiny = ll(1e-7), small = ll(1e-6), scenario = ll(1e-4);
  std::printf("[measured] still base: log-likelihood at ZUPT σ 0.1 µm/s %.2f, 1 µm/s %+.2f, 100 µm/s %+.2f\n", tiny,
              small - tiny, scenario - tiny);
  EXPECT_NEAR(small, tiny, 2.0);
  EXPECT_LT(scenario, tiny - 1000.0);
}

TEST(TuneObjective, GateIsOffWhileTuning) {
  const Short d;
  filter::TuningRun run = simulate_run(d.s);
  filter::FilterConfig c = d.truth;
  c.zupt_sigma_m_s = 1e-6;  // with the gate on, this σ rejects ZUPTs
  c.gate_chi2 = 1.0;
  const double gated = filter::log_likelihood(run, c);
  c.gate_chi2 = 0.0;
  EXPECT_EQ(gated, filter::log_likelihood(run, c));
}

TEST(TuneOptions, NamesTruthAndErrors) {
  for (const TuneParam p : filter::kAllTuneParams) EXPECT_EQ(filter::parse_tune_param(filter::name(p)), p);
  EXPECT_FALSE(filter::parse_tune_param("bogus"));
  models::ImuNoise n;
  n.gyro_bias_instability = 3.0;
  n.gyro_bias_corr_time_s = 2.0;
  n.gyro_rate_random_walk = 4.0;
  EXPECT_DOUBLE_EQ(filter::truth_equivalent(n, TuneParam::gyro_bias_rw), std::sqrt(2.0 * 9.0 / 2.0 + 16.0));
  EXPECT_EQ(filter::truth_equivalent(n, TuneParam::zupt_sigma, 0.5), 0.5);

  Short d;
  d.s.sim.duration_s = 5.0;
  const filter::TuningRun run = simulate_run(d.s);
  filter::TuneOptions o;
  o.params = {TuneParam::dbeta_rw};  // 0 in the scenario: no logarithm
  EXPECT_THROW(filter::tune(run, d.truth, o), std::invalid_argument);
  o.params = {TuneParam::gyro_arw, TuneParam::gyro_arw};
  EXPECT_THROW(filter::tune(run, d.truth, o), std::invalid_argument);
  o.params = {TuneParam::gyro_arw};
  o.priors = {{TuneParam::gyro_arw, -1.0, 0.1}};
  EXPECT_THROW(filter::tune(run, d.truth, o), std::invalid_argument);
}

TEST(TuneSearch, AFilterFailureInTheSearchIsARuntimeErrorNotBadInput) {
  // a first step of 800 in ln p: the search's second point is arw = e^785 = inf, which the filter
  // refuses (std::invalid_argument); NLopt used to pass that on as its own invalid_argument (bad
  // input, exit 2) — it is a failure of the search (std::runtime_error, exit 1)
  Short d;
  d.s.sim.duration_s = 5.0;
  const filter::TuningRun run = simulate_run(d.s);
  filter::TuneOptions o;
  o.params = {TuneParam::gyro_arw};
  o.bound_decades = 400.0;
  o.initial_step_ln = 800.0;
  o.hessian = false;
  try {
    filter::tune(run, d.truth, o);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    ADD_FAILURE() << "std::invalid_argument: " << e.what();
  } catch (const std::runtime_error& e) {
    std::printf("[measured] %s\n", e.what());
    EXPECT_EQ(std::string(e.what()).rfind("tune: a filter run failed in the coarse stage at arw = inf: filter: ", 0), 0u)
        << e.what();
  }
}

TEST(TuneSearch, OneParameterAndThePrior) {
  // VRW alone from x5 off converges; a tight prior centred elsewhere pulls it to the prior.
  Short d;
  d.s.sim.duration_s = 600.0;
  const filter::TuningRun run = simulate_run(d.s, 1e-4);
  filter::FilterConfig start = d.truth;
  start.zupt_sigma_m_s = 1e-4;
  start.noise.accel_vrw *= 5.0;
  filter::TuneOptions o;
  o.params = {TuneParam::accel_vrw};
  o.threads = 2;
  int seen = 0;
  const filter::TuneResult r = filter::tune(run, start, o, [&](const filter::TuneEvaluation&) { ++seen; });
  const double vrw = d.s.sim.noise.accel_vrw;
  std::printf("[measured] VRW alone: ratio %.4f, σ(ln) %.4f, %d + %d evaluations\n", r.values[0] / vrw, r.sigma_ln[0],
              r.evaluations, r.hessian_evaluations);
  EXPECT_NEAR(r.values[0] / vrw, 1.0, 0.1);
  EXPECT_EQ(seen, r.evaluations + r.hessian_evaluations);
  EXPECT_GT(r.log_likelihood, r.start_log_likelihood);
  EXPECT_GT(r.sigma_ln[0], 0.0);
  EXPECT_LT(r.sigma_ln[0], 0.1);
  EXPECT_EQ(r.config.gate_chi2, start.gate_chi2);

  o.priors = {{TuneParam::accel_vrw, 2.0 * vrw, 1e-3}};
  const filter::TuneResult p = filter::tune(run, start, o);
  std::printf("[measured] VRW with a prior at x2 (σ 0.001): ratio %.4f\n", p.values[0] / vrw);
  EXPECT_NEAR(p.values[0] / vrw, 2.0, 0.02);
  EXPECT_LT(p.log_likelihood, r.log_likelihood);
}

}  // namespace
}  // namespace rins::test
