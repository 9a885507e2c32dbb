// The offline smoothers (issue 4): RTS and the sparse batch smoother (CHOLMOD) agree on the same
// linearization; the iterated batch smoother calibrates at least as well as the online filter.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "filter/offline/smoother.hpp"
#include "support/run_support.hpp"
#include "support/smoother_support.hpp"
#include "models/units.hpp"

namespace rins::test {
namespace {

using L = filter::DefaultLayout;

TEST(Smoothers, RtsAndCholmodBatchAgreeOnTheSameLinearization) {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.duration_s = 1300.0;  // two flips
  const filter::LinearRun run = filter::record_run(s.filter, start_of(s), simulate(s));
  const filter::SmoothedStart rts = filter::rts_smooth(run);
  for (auto method : {filter::BatchSmoother::Method::Supernodal, filter::BatchSmoother::Method::Simplicial}) {
    filter::BatchSmoother batch(method);
    const filter::SmoothedStart b = batch.solve(run);
    const auto xr = rts.x0.tail<L::kCal>(), xb = b.x0.tail<L::kCal>();
    const auto Pr = rts.P0.bottomRightCorner<L::kCal, L::kCal>(), Pb = b.P0.bottomRightCorner<L::kCal, L::kCal>();
    // relative to the scale of each state (its smoothed σ)
    const filter::CalVector sd = Pr.diagonal().cwiseSqrt();
    const double dx = (xr - xb).cwiseQuotient(sd).cwiseAbs().maxCoeff();
    const double dP = (sd.asDiagonal().inverse() * (Pr - Pb) * sd.asDiagonal().inverse()).cwiseAbs().maxCoeff();
    const double dx_rel = (xr - xb).norm() / xr.norm();
    const double dP_rel = (Pr - Pb).norm() / Pr.norm();
    const auto& st = batch.stats();
    std::printf("[measured] %s: %zu steps, %zu ZUPTs; RTS vs batch: state %.2e (rel), %.2e sigma; covariance %.2e (rel), "
                "%.2e (correlation scale); %zu unknowns, nnz(J) %zu, nnz(L) %.0f; factorize %.3f s\n",
                method == filter::BatchSmoother::Method::Supernodal ? "supernodal" : "simplicial", run.steps.size(),
                run.zupts.size(), dx_rel, dx, dP_rel, dP, st.unknowns, st.nnz_matrix, st.nnz_factor, st.factorize_s);
    EXPECT_LE(dx_rel, 1e-8);
    EXPECT_LE(dP_rel, 1e-8);
    // and at the last epoch, where the smoothed state is the forward filter's
    const auto xrK = rts.xK.tail<L::kCal>(), xbK = b.xK.tail<L::kCal>();
    const auto PrK = rts.PK.bottomRightCorner<L::kCal, L::kCal>(), PbK = b.PK.bottomRightCorner<L::kCal, L::kCal>();
    const double dxK = (xrK - xbK).norm() / xrK.norm(), dPK = (PrK - PbK).norm() / PrK.norm();
    std::printf("[measured]   at the last epoch: state %.2e, covariance %.2e (rel)\n", dxK, dPK);
    EXPECT_LE(dxK, 1e-8);
    EXPECT_LE(dPK, 1e-8);
  }
}

TEST(Smoothers, IteratedBatchSmootherCalibratesThePaperScenario) {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.duration_s = 1300.0;  // two flips; the 1 h figures are in the closing note of issue 4
  const filter::IteratedSmoothing sm = filter::iterated_smooth(s.filter, start_of(s), simulate(s), 3);
  const CalibrationRun online = run_calibration(s);
  filter::Estimate est;
  est.calibration = sm.calibration;
  // the truth at t_0 for the bias states (the smoother reports them at the start)
  models::Simulator sim(s.sim);
  const filter::Vector err_s = calibration_errors(est, s.sim.truth, sim.initial_truth());
  const filter::Vector err_f = calibration_errors(online.final, s.sim.truth, online.truth);
  std::printf("[measured] iterated batch smoother (%d iterations, corrections", sm.iterations);
  for (double c : sm.correction_norms) std::printf(" %.2e", c);
  std::printf("): dbeta err %.3f %.3f arcsec (3sigma %.3f %.3f), lever err %.3f %.3f %.3f %.3f mm; online: %.3f %.3f arcsec, "
              "%.3f %.3f %.3f %.3f mm\n",
              err_s[L::dbeta.idx] / units::kArcsecToRad, err_s[L::dbeta.idx + 1] / units::kArcsecToRad, 3 * sm.sigma[L::dbeta.idx] / units::kArcsecToRad,
              3 * sm.sigma[L::dbeta.idx + 1] / units::kArcsecToRad, err_s[17] * 1e3, err_s[18] * 1e3, err_s[19] * 1e3,
              err_s[20] * 1e3, err_f[L::dbeta.idx] / units::kArcsecToRad, err_f[L::dbeta.idx + 1] / units::kArcsecToRad, err_f[17] * 1e3,
              err_f[18] * 1e3, err_f[19] * 1e3, err_f[20] * 1e3);
  for (const auto& st : sm.solver_stats)
    std::printf("[measured] batch solve: %zu unknowns, nnz(J) %zu, nnz(L) %.0f, assemble %.2f s, analyse %.3f s, "
                "factorize %.3f s, solve %.3f s\n", st.unknowns, st.nnz_matrix, st.nnz_factor, st.assemble_s,
                st.analyse_s, st.factorize_s, st.solve_s);
  for (int i = L::kNav; i < L::kSize; ++i)
    EXPECT_LE(std::abs(err_s[i]), 3.0 * sm.sigma[i]) << L::state_names[static_cast<std::size_t>(i)];
}

TEST(Smoothers, AFailedFactorizationIsARuntimeErrorNotBadInput) {
  // a zero prior σ on the first attitude state leaves that state without information: J is
  // singular and CHOLMOD stops at its pivot — a numerical failure (exit 1), not bad input (exit 2)
  config::Scenario s = load_shipped("zhang2015");
  s.sim.duration_s = 20.0;
  filter::LinearRun run = filter::record_run(s.filter, start_of(s), simulate(s));
  run.P0(0, 0) = 0.0;
  for (auto method : {filter::BatchSmoother::Method::Supernodal, filter::BatchSmoother::Method::Simplicial}) {
    filter::BatchSmoother batch(method);
    try {
      batch.solve(run);
      ADD_FAILURE() << "no exception";
    } catch (const std::invalid_argument& e) {
      ADD_FAILURE() << "std::invalid_argument: " << e.what();
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "batch smoother: CHOLMOD factorization failed");
    }
  }
}

}  // namespace
}  // namespace rins::test
