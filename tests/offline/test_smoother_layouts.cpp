// The smoothers on the full layout (filter.layout: full, 28 states): on the shipped
// full-size-effect scenario (all nine lever-arm components, six installation residuals) the
// iterated batch smoother's constants are within 3σ of the truth; on one linearization the batch
// smoother's σ of the constants is the forward filter's (for a constant the smoothed and the
// filtered estimate at the last epoch are one), and the RTS, fixed-point and batch smoothers agree.
//
// Against the online (closed-loop) filter the smoother's σ is not ≤ everywhere: on 1300 s the
// online σ of lever_y_y, lever_z_y, lever_z_z and delta_azx is up to 1.4 % lower, with the same
// ZUPTs accepted. The two are linearized differently — the online filter's Jacobians at its
// running estimate (the installation columns carry K r with the lever arms estimated so far),
// the smoother's at the smoothed calibration — so the linear-theory relation holds only on one
// linearization, which is what is asserted here; the online σ is printed beside.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "filter/calibration_filter.hpp"
#include "filter/layout_ops.hpp"
#include "filter/offline/smoother.hpp"
#include "support/run_support.hpp"
#include "support/smoother_support.hpp"

namespace rins::test {
namespace {

using L = filter::FullLayout;

config::Scenario full_size_effect(double duration_s) {
  config::Scenario s = load_shipped("zhang2015-full-size-effect");
  EXPECT_EQ(s.filter.layout, filter::LayoutKind::Full);
  s.sim.duration_s = duration_s;
  return s;
}

/// The online filter's σ at the end of the run.
filter::StateVector<L> online_sigma(const config::Scenario& s, filter::FilterStats* stats = nullptr) {
  models::Simulator sim(s.sim);
  filter::CalibrationFilterT<L> f(s.filter, initial_state(s, sim), sim.initial_sample(), s.prior, s.sim.site.position);
  models::ImuSample sample;
  models::TruthState truth;
  while (sim.next(sample, truth)) filter::push_or_throw(f, sample);
  if (stats != nullptr) *stats = f.stats();
  return f.estimate().sigma;
}

TEST(SmootherLayouts, IteratedBatchSmootherOnTheFullLayoutIsWithinThreeSigma) {
  const config::Scenario s = full_size_effect(1300.0);  // two flips
  const filter::IteratedSmoothing sm = filter::iterated_smooth(s.filter, start_of(s), simulate(s), 3);
  ASSERT_EQ(sm.layout, filter::LayoutKind::Full);
  ASSERT_EQ(sm.sigma_end.size(), L::kSize);
  filter::FilterStats online;
  const filter::StateVector<L> sigma_online = online_sigma(s, &online);
  std::printf("[measured] ZUPTs: smoother %zu of %zu steps; online %llu accepted, %llu rejected, %llu skipped\n", sm.zupts,
              sm.steps, static_cast<unsigned long long>(online.zupt_accepted),
              static_cast<unsigned long long>(online.zupt_rejected), static_cast<unsigned long long>(online.zupt_skipped));
  // the constants against the truth's (the smoother's calibration at t_0 and at the end share them)
  const filter::CalibrationVectorT<L> err =
      filter::parameters_of<L>(sm.calibration_end) - filter::parameters_of<L>(s.sim.truth);
  std::printf("[measured] full layout, 1300 s, iterated batch smoother (%d iterations): state, error, sigma, "
              "online sigma\n", sm.iterations);
  for (int k = 6; k < L::kCal; ++k) {  // the constants: every calibration state after the biases
    const int i = L::kNav + k;
    const std::string name(L::state_names[static_cast<std::size_t>(i)]);
    std::printf("  %-12s %+10.4g %10.4g %10.4g\n", name.c_str(), err[k], sm.sigma_end[i], sigma_online[i]);
    EXPECT_LE(std::abs(err[k]), 3.0 * sm.sigma_end[i]) << name;
  }
}

TEST(SmootherLayouts, OnOneLinearizationTheFullLayoutsSmoothersAgreeWithTheForwardFilter) {
  const config::Scenario s = full_size_effect(700.0);  // the Z turns and the first flip
  const filter::LinearRunT<L> run = filter::record_run<L>(s.filter, start_of(s), simulate(s));
  const filter::SmoothedStartT<L> rts = filter::rts_smooth(run);
  const filter::SmoothedStartT<L> fp = filter::fixed_point_smooth(run);
  filter::BatchSmootherT<L> batch;
  const filter::SmoothedStartT<L> b = batch.solve(run);
  // the forward filter of the same model: P_K of the RTS pass is its covariance at the end
  double worst_fwd = 0.0, worst_x = 0.0, worst_P = 0.0;
  for (int i = L::kNav; i < L::kSize; ++i) {
    const double fwd = std::sqrt(rts.PK(i, i));
    const double rel = std::abs(std::sqrt(b.PK(i, i)) - fwd) / fwd;
    worst_fwd = std::max(worst_fwd, rel);
    if (i >= L::accel_bias.end()) {
      EXPECT_LE(rel, 1e-6) << L::state_names[static_cast<std::size_t>(i)];
    }
  }
  const auto cal = [](const filter::StateMatrix<L>& P) { return P.template bottomRightCorner<L::kCal, L::kCal>(); };
  for (const filter::SmoothedStartT<L>* o : {&fp, &b}) {
    const double dx = (o->x0.template tail<L::kCal>() - rts.x0.template tail<L::kCal>()).norm() /
                      rts.x0.template tail<L::kCal>().norm();
    const double dP = (cal(o->P0) - cal(rts.P0)).norm() / cal(rts.P0).norm();
    worst_x = std::max(worst_x, dx);
    worst_P = std::max(worst_P, dP);
    EXPECT_LE(dx, 1e-8);
    EXPECT_LE(dP, 1e-8);
  }
  std::printf("[measured] full layout, 700 s, one linearization: batch sigma of the calibration states against the "
              "forward filter's at the end %.2e (rel); fixed point and batch against RTS at t0: state %.2e, covariance "
              "%.2e (rel)\n", worst_fwd, worst_x, worst_P);
}

}  // namespace
}  // namespace rins::test
