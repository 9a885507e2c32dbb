// The smoothers' results pinned: the iterated batch (CHOLMOD) and RTS smoothers on 700 s of the
// shipped paper scenario (Z turns and the first flip), 3 iterations, against reference values
// printed by the smoother code as it was before it was made layout-generic and fast (@ 8ed8e7a,
// the untouched filter/offline/smoother.cpp; see the commit that added this file). Any later
// change of the algorithms must reproduce them to 1e-9 relative.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <cstdlib>

#include "filter/layout_ops.hpp"
#include "filter/offline/smoother.hpp"
#include "support/run_support.hpp"

namespace rins::test {
namespace {

using L = filter::PaperLayout;

struct Reference {
  double residual_end[L::kCal];  ///< calibration_end − prior, SI, layout order
  double sigma_end[L::kCal];     ///< σ of the calibration states at the last epoch
  double residual_t0[L::kCal];   ///< calibration (t0) − prior
  double sigma_t0[L::kCal];
};

config::Scenario scenario() {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.duration_s = 700.0;
  return s;
}

filter::IteratedSmoothing smooth(const config::Scenario& s, filter::SmootherKind kind) {
  const filter::SampleReplay replay = [s](const std::function<void(const models::ImuSample&)>& sink) {
    models::Simulator sim(s.sim);
    models::ImuSample x;
    models::TruthState t;
    while (sim.next(x, t)) sink(x);
  };
  models::Simulator sim(s.sim);
  const filter::RunStart start{initial_state(s, sim), sim.initial_sample(), s.prior, s.sim.site.position};
  return filter::iterated_smooth(s.filter, start, replay, 3, kind);
}

Reference measured(const config::Scenario& s, const filter::IteratedSmoothing& r) {
  Reference m{};
  const filter::CalibrationVectorT<L> e = filter::calibration_residual<L>(r.calibration_end, s.prior);
  const filter::CalibrationVectorT<L> b = filter::calibration_residual<L>(r.calibration, s.prior);
  for (int i = 0; i < L::kCal; ++i) {
    m.residual_end[i] = e[i];
    m.sigma_end[i] = r.sigma_end[L::kNav + i];
    m.residual_t0[i] = b[i];
    m.sigma_t0[i] = r.sigma[L::kNav + i];
  }
  return m;
}

// Printed by print() below from the untouched code @ 8ed8e7a (`rins smooth`'s default batch
// smoother and --method rts).
const Reference kBatch{
    {1.4524953956035007e-07, -1.3068452295850033e-07, -3.8510568443941576e-08, 0.00049009884124022354, -0.00048158302215110137, 0.00050604554421889553, -2.532776089712456e-05, 5.9619342078409693e-05, 0.01510456056416716, -0.0099144339617358249, -0.0120131928084537, 0.022024443604022625},
    {3.6120470391886086e-08, 3.6275725931297295e-08, 2.2917869644796632e-07, 7.9427588660084297e-06, 8.1360603141279932e-06, 6.4452324336963322e-06, 7.3291196517247136e-07, 7.4660310726314817e-07, 0.00013264850198445595, 0.00010971036057580708, 0.00010699817012114742, 0.00013174775277677295},
    {1.455842888498857e-07, -1.3106097927787132e-07, -3.8465319761288503e-08, 0.00048465961901745738, -0.00049073767360140316, 0.00049953769067580115, -2.532776089712456e-05, 5.9619342078409693e-05, 0.01510456056416716, -0.0099144339617358249, -0.0120131928084537, 0.022024443604022625},
    {3.6016361853939471e-08, 3.6164298597340897e-08, 2.2902684105318388e-07, 9.6879597976337221e-06, 9.9862342302885198e-06, 6.7974382193318982e-06, 7.3291196517247136e-07, 7.4660310726314817e-07, 0.00013264850198445595, 0.00010971036057580708, 0.00010699817012114742, 0.00013174775277677295},
};
const Reference kRts{
    {1.4524953955570984e-07, -1.3068452295751539e-07, -3.8510568563450725e-08, 0.00049009884123975939, -0.00048158302215021303, 0.00050604554422037709, -2.5327760896822962e-05, 5.96193420778986e-05, 0.015104560564158633, -0.009914433961733117, -0.012013192808452323, 0.022024443604048361},
    {3.612047156197726e-08, 3.6275726948607939e-08, 2.2917918599955817e-07, 7.9427588917574741e-06, 8.1360603267941851e-06, 6.4452324345327103e-06, 7.3291197253363194e-07, 7.4660310886368712e-07, 0.00013264850199056334, 0.00010971036057900985, 0.00010699817012114466, 0.00013174775277892238},
    {1.4558428884516392e-07, -1.3106097927700552e-07, -3.8465319880690112e-08, 0.00048465961900955832, -0.00049073767361412877, 0.00049953769067652616, -2.5327760896820293e-05, 5.9619342077374822e-05, 0.015104560564158567, -0.0099144339617334987, -0.012013192808452323, 0.022024443604048361},
    {3.6016363018022607e-08, 3.616429961621918e-08, 2.2902733011686962e-07, 9.6879598373984275e-06, 9.9862342388905917e-06, 6.7974382197946594e-06, 7.3291197254705318e-07, 7.4660310897579977e-07, 0.000132648501990566, 0.00010971036057901805, 0.0001069981701211471, 0.00013174775277892235},
};

void print(const char* name, const Reference& m) {
  std::printf("const Reference %s{\n", name);
  for (const double* v : {m.residual_end, m.sigma_end, m.residual_t0, m.sigma_t0}) {
    std::printf("    {");
    for (int i = 0; i < L::kCal; ++i) std::printf("%s%.17g", i ? ", " : "", v[i]);
    std::printf("},\n");
  }
  std::printf("};\n");
}

void expect_same(const Reference& got, const Reference& ref) {
  constexpr double kRel = 1e-9;
  const double* g[] = {got.residual_end, got.sigma_end, got.residual_t0, got.sigma_t0};
  const double* r[] = {ref.residual_end, ref.sigma_end, ref.residual_t0, ref.sigma_t0};
  const char* what[] = {"residual at the end", "sigma at the end", "residual at t0", "sigma at t0"};
  double worst = 0.0;
  for (int k = 0; k < 4; ++k)
    for (int i = 0; i < L::kCal; ++i) {
      const double rel = std::abs(g[k][i] - r[k][i]) / std::abs(r[k][i]);
      worst = std::max(worst, rel);
      EXPECT_LE(rel, kRel) << what[k] << ", " << L::state_names[static_cast<std::size_t>(L::kNav + i)] << ": "
                           << g[k][i] << " against " << r[k][i];
    }
  std::printf("[measured] largest relative difference to the reference: %.2e\n", worst);
}

TEST(SmootherReference, BatchReproducesTheReference) {
  const config::Scenario s = scenario();
  const Reference got = measured(s, smooth(s, filter::SmootherKind::Batch));
  if (std::getenv("RINS_PRINT_REFERENCE") != nullptr) print("kBatch", got);
  expect_same(got, kBatch);
}

TEST(SmootherReference, RtsReproducesTheReference) {
  const config::Scenario s = scenario();
  const Reference got = measured(s, smooth(s, filter::SmootherKind::Rts));
  if (std::getenv("RINS_PRINT_REFERENCE") != nullptr) print("kRts", got);
  expect_same(got, kRts);
}

// The fixed-point smoother (the default of rins smooth since it was added) is the RTS smoother's
// forward filter with the initial states carried along: it reproduces today's RTS reference. The
// batch reference differs from both by up to 2e-6 relative in σ (the batch's covariance columns
// come from solves without refinement of an ill-conditioned J), so against it the difference is
// printed, not asserted at 1e-9.
TEST(SmootherReference, FixedPointReproducesTheRtsReference) {
  const config::Scenario s = scenario();
  const Reference got = measured(s, smooth(s, filter::SmootherKind::FixedPoint));
  if (std::getenv("RINS_PRINT_REFERENCE") != nullptr) print("fixed point", got);
  expect_same(got, kRts);
  const double* g[] = {got.residual_end, got.sigma_end, got.residual_t0, got.sigma_t0};
  const double* r[] = {kBatch.residual_end, kBatch.sigma_end, kBatch.residual_t0, kBatch.sigma_t0};
  double worst = 0.0;
  for (int k = 0; k < 4; ++k)
    for (int i = 0; i < L::kCal; ++i) worst = std::max(worst, std::abs(g[k][i] - r[k][i]) / std::abs(r[k][i]));
  std::printf("[measured] fixed point against the batch reference: largest relative difference %.2e\n", worst);
}

}  // namespace
}  // namespace rins::test
