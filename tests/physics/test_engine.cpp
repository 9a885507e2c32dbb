// The public API of the real-time core (filter/engine.hpp): the engine is the calibration filter
// that `rins calibrate` runs, started from a plain configuration; its model verdict says "fits"
// on the paper's model and "does not fit" on hardware outside it; save/restore through it.

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <vector>

#include "filter/engine.hpp"
#include "support/run_support.hpp"
#include "tools/pipeline.hpp"

namespace rins::test {
namespace {

filter::EngineConfig engine_config(const config::Scenario& s) {
  filter::EngineConfig c;
  c.filter = s.filter;
  c.prior = s.prior;
  c.site = s.sim.site;
  c.initial_errors = s.nav.initial;
  return c;
}

std::vector<models::ImuSample> simulate(const config::Scenario& s, models::ImuSample& first) {
  models::Simulator sim(s.sim);
  first = sim.initial_sample();
  std::vector<models::ImuSample> out;
  models::ImuSample x;
  models::TruthState truth;
  while (sim.next(x, truth)) out.push_back(x);
  return out;
}

filter::ModelVerdict run_verdict(const config::Scenario& s, filter::FilterStats* stats = nullptr) {
  models::ImuSample first;
  const std::vector<models::ImuSample> samples = simulate(s, first);
  filter::Engine engine(engine_config(s), first);
  for (const auto& x : samples) EXPECT_TRUE(filter::consumed(engine.push(x)));
  if (stats) *stats = engine.stats();
  return engine.model();
}

// The engine from its plain configuration is the filter the CLI builds from the scenario: the
// same initial state (site attitude and encoders), the same estimates bit for bit.
TEST(Engine, IsTheFilterTheCommandLineRuns) {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.duration_s = 1300.0;
  models::ImuSample first;
  const std::vector<models::ImuSample> samples = simulate(s, first);
  filter::Engine engine(engine_config(s), first);
  filter::CalibrationFilter cli(s.filter, tools::initial_nav_state(s, first), first, s.prior, s.sim.site.position);
  for (const auto& x : samples) {
    ASSERT_EQ(engine.push(x), filter::PushStatus::Ok);
    ASSERT_EQ(cli.push(x), filter::PushStatus::Ok);
  }
  const filter::Estimate a = engine.estimate(), b = cli.estimate();
  EXPECT_EQ(std::memcmp(a.sigma.data(), b.sigma.data(), sizeof(double) * filter::DefaultLayout::kSize), 0);
  EXPECT_EQ(engine.calibration_residual(), filter::estimated_residual(b, s.prior));
  EXPECT_EQ(engine.covariance(), cli.covariance());
  EXPECT_EQ(engine.state_names().size(), static_cast<std::size_t>(filter::DefaultLayout::kSize));
  EXPECT_EQ(engine.state_names()[filter::DefaultLayout::dbeta.idx], "dbeta_ax");
}

TEST(Engine, SaveAndRestoreContinueBitIdentically) {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.duration_s = 1300.0;
  models::ImuSample first;
  const std::vector<models::ImuSample> samples = simulate(s, first);
  const filter::EngineConfig c = engine_config(s);
  filter::Engine whole(c, first), part(c, first);
  const std::size_t half = samples.size() / 2;
  for (std::size_t k = 0; k < half; ++k) {
    ASSERT_TRUE(filter::consumed(whole.push(samples[k])));
    ASSERT_TRUE(filter::consumed(part.push(samples[k])));
  }
  const std::vector<std::uint8_t> snapshot = part.save();
  filter::Engine resumed = filter::Engine::restore(c, snapshot);
  for (std::size_t k = half; k < samples.size(); ++k) {
    ASSERT_TRUE(filter::consumed(whole.push(samples[k])));
    ASSERT_TRUE(filter::consumed(resumed.push(samples[k])));
  }
  EXPECT_EQ(whole.save(), resumed.save());
  EXPECT_EQ(whole.calibration_residual(), resumed.calibration_residual());
  filter::EngineConfig other = c;
  other.filter.zupt_sigma_m_s *= 2.0;
  EXPECT_THROW(filter::Engine::restore(other, snapshot), std::invalid_argument);
}

// No false alarm: on the paper's model the verdict is "fits" on every seed.
TEST(Engine, ModelFitsThePapersModelOnEverySeed) {
  config::Scenario s = load_shipped("zhang2015");
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    s.sim.seed = seed;
    filter::FilterStats st;
    const filter::ModelVerdict v = run_verdict(s, &st);
    std::printf("[measured] zhang2015 seed %llu: model %s, NIS mean %.4f (band %.4f..%.4f), %.3f %% gated\n",
                static_cast<unsigned long long>(seed), filter::to_string(v.fit), v.nis_mean, v.nis_low, v.nis_high,
                100.0 * v.rejected_fraction);
    EXPECT_EQ(v.fit, filter::ModelVerdict::Fit::Fits) << "seed " << seed << ": " << v.reason;
  }
}

// Hardware outside the 21-state model (the full size effect: nine lever-arm components, six
// installation residuals): the filter runs, and the verdict says that its model does not fit.
TEST(Engine, ModelDoesNotFitTheFullSizeEffect) {
  config::Scenario s = load_shipped("zhang2015-full-size-effect");
  s.filter.layout = filter::LayoutKind::Paper;  // the paper layout on hardware outside it
  const filter::ModelVerdict v = run_verdict(s);
  std::printf("[measured] full size effect with the paper layout: model %s, NIS mean %.3f (band %.3f..%.3f), "
              "%.2f %% gated: %s\n",
              filter::to_string(v.fit), v.nis_mean, v.nis_low, v.nis_high, 100.0 * v.rejected_fraction, v.reason);
  EXPECT_EQ(v.fit, filter::ModelVerdict::Fit::DoesNotFit);
}

TEST(Engine, NoVerdictBeforeEnoughZupts) {
  filter::FilterStats st;
  st.zupt_accepted = 50;
  st.zupt_nis_sum = 50 * 30.0;
  EXPECT_EQ(filter::model_verdict(st, 16.27).fit, filter::ModelVerdict::Fit::TooEarly);
  st.zupt_accepted = 1000;
  st.zupt_nis_sum = 1000 * 3.0;
  EXPECT_EQ(filter::model_verdict(st, 16.27).fit, filter::ModelVerdict::Fit::Fits);
  st.zupt_rejected = 20;  // 2 % gated
  EXPECT_EQ(filter::model_verdict(st, 16.27).fit, filter::ModelVerdict::Fit::DoesNotFit);
  EXPECT_EQ(filter::model_verdict(st, 0.0).fit, filter::ModelVerdict::Fit::Fits);  // no gate: no rejection test
  // the band is centred on the mean of chi2(3) truncated at the gate: 2.984637 at 16.27 (numerical
  // integration of the density), 3 without a gate
  const filter::ModelVerdict v = filter::model_verdict(st, 16.27);
  EXPECT_NEAR(0.5 * (v.nis_low + v.nis_high), 2.984637, 1e-6);
  const filter::ModelVerdict w = filter::model_verdict(st, 0.0);
  EXPECT_NEAR(0.5 * (w.nis_low + w.nis_high), 3.0, 1e-12);
  st.zupt_rejected = 0;
  st.zupt_nis_sum = 1000 * 3.3;  // a covariance 10 % too small
  EXPECT_EQ(filter::model_verdict(st, 16.27).fit, filter::ModelVerdict::Fit::DoesNotFit);
}

}  // namespace
}  // namespace rins::test
