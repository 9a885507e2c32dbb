// Observability of the calibration states under three rotation schemes (issue: `rins observability`).

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "filter/analysis/observability.hpp"
#include "filter/layout_ops.hpp"
#include "support/run_support.hpp"

namespace rins::test {
namespace {

using filter::Observability;
using L = filter::DefaultLayout;

filter::ObservabilityResult analyze(const std::string& name) {
  const config::Scenario s = load_shipped(name);
  const filter::ObservabilityResult r = filter::analyze_observability({s.sim, s.prior, s.filter});
  std::printf("[measured] %s:", name.c_str());
  for (const auto& st : r.states)
    std::printf(" %s %.3f (%s);", st.name.data(), st.ratio(), filter::to_string(st.klass()));
  std::printf(" corr(dbeta_ax, accel_x) %+.3f, corr(dbeta_ay, accel_y) %+.3f\n", r.corr_dbeta_ax_accel_x,
              r.corr_dbeta_ay_accel_y);
  EXPECT_EQ(r.health_failures, 0u);
  return r;
}

const filter::StateObservability& state(const filter::ObservabilityResult& r, int layout_index) {
  return r.states[static_cast<std::size_t>(layout_index - L::kNav)];
}

TEST(Observability, Classification) {
  EXPECT_EQ(filter::classify(0.05), Observability::Observable);
  EXPECT_EQ(filter::classify(0.3), Observability::Weak);
  EXPECT_EQ(filter::classify(0.8), Observability::Unobservable);
}

// Δβ needs Z up and Z down: without the X flips it is indistinguishable from the accelerometer bias.
TEST(Observability, DbetaUnobservableWhenXIsLockedObservableWithFlips) {
  const filter::ObservabilityResult locked = analyze("zhang2015-x-locked");
  const filter::ObservabilityResult paper = analyze("zhang2015");
  const filter::ObservabilityResult sixteen = analyze("sixteen-position");
  for (int i = L::dbeta.idx; i < L::dbeta.end(); ++i) {
    EXPECT_EQ(state(locked, i).klass(), Observability::Unobservable) << state(locked, i).name;
    EXPECT_EQ(state(paper, i).klass(), Observability::Observable) << state(paper, i).name;
    EXPECT_EQ(state(sixteen, i).klass(), Observability::Observable) << state(sixteen, i).name;
  }
  EXPECT_GT(std::abs(locked.corr_dbeta_ax_accel_x), 0.99);
  EXPECT_GT(std::abs(locked.corr_dbeta_ay_accel_y), 0.99);
  EXPECT_LT(std::abs(paper.corr_dbeta_ax_accel_x), 0.5);
  // the lever arms about X need turns about X, except r_y·e_y, which the Z turns' centripetal term excites
  for (int i = L::lever_y.idx; i < L::lever_z.end(); ++i) {
    EXPECT_EQ(state(paper, i).klass(), Observability::Observable) << state(paper, i).name;
    EXPECT_EQ(state(sixteen, i).klass(), Observability::Observable) << state(sixteen, i).name;
    if (i != L::lever_y.idx) {
      EXPECT_EQ(state(locked, i).klass(), Observability::Unobservable) << state(locked, i).name;
    }
  }
}

// The accelerometer scale factors (layout full_scale) under the paper's and the 16-position scheme
// (docs/DESIGN.md §3.2, Dynamics). At rest k_i adds k_i g (u_i·up) along u_i: the z axis is
// vertical at every rest and flips, k_z g keeps its sign in n while ∇_z reverses, so k_z is
// observable; the x axis stays horizontal (the flips about X come at θ_z = 0° or 180°) and never
// sees g, so k_x is not observable; the y axis sweeps through the vertical in every flip about X
// (k_y g ∫ sin²θ dt upwards, ≈ 3 s·g·k_y per 30°/s flip, 9 s·g·k_y per 10°/s one, against ZUPTs of
// 0.1 mm/s), so k_y is observable too.
TEST(Observability, AccelerometerScaleFactorsSeenWhereTheAxisMeetsGravity) {
  using F = filter::FullScaleLayout;
  for (const char* name : {"zhang2015", "sixteen-position"}) {
    config::Scenario s = load_shipped(name);
    s.filter.layout = filter::LayoutKind::FullScale;
    const filter::ObservabilityResult r = filter::analyze_observability({s.sim, s.prior, s.filter});
    EXPECT_EQ(r.health_failures, 0u);
    ASSERT_EQ(r.states.size(), static_cast<std::size_t>(F::kCal));
    const auto k = [&](int i) -> const filter::StateObservability& {
      return r.states[static_cast<std::size_t>(filter::cal_index<F>(filter::Quantity::AccelScale, i))];
    };
    std::printf("[measured] %s, layout full_scale: sigma_T/sigma_0 of k_x %.3f (%s), k_y %.3f (%s), k_z %.3f (%s)\n",
                name, k(0).ratio(), filter::to_string(k(0).klass()), k(1).ratio(), filter::to_string(k(1).klass()),
                k(2).ratio(), filter::to_string(k(2).klass()));
    EXPECT_EQ(k(0).klass(), Observability::Unobservable) << name;
    EXPECT_EQ(k(1).klass(), Observability::Observable) << name;
    EXPECT_EQ(k(2).klass(), Observability::Observable) << name;
  }
}

}  // namespace
}  // namespace rins::test
