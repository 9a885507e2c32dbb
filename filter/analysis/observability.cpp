#include "filter/analysis/observability.hpp"

#include <cmath>

#include "nav/navigator.hpp"

namespace rins::filter {

using L = DefaultLayout;

const char* to_string(Observability o) {
  switch (o) {
    case Observability::Observable:
      return "observable";
    case Observability::Weak:
      return "weak";
    case Observability::Unobservable:
      return "unobservable";
  }
  return "?";
}

Observability classify(double r) {
  return r < kObservableRatio      ? Observability::Observable
         : r <= kUnobservableRatio ? Observability::Weak
                                   : Observability::Unobservable;
}

ObservabilityResult analyze_observability(const SimulationSetup& setup) {
  models::SimulatorConfig sc = setup.sim;
  sc.noise = models::ImuNoise{};
  sc.bump = models::BaseMotion{};
  sc.truth = setup.prior;
  models::Simulator sim(sc);
  nav::NavState x0;
  x0.t = sim.initial_sample().t;
  x0.q_s_n = sim.initial_truth().q_s_n;
  x0.v_n = sim.initial_truth().v_n;
  x0.position = sim.initial_truth().position;
  CalibrationFilter f(setup.filter, x0, sim.initial_sample(), setup.prior, sc.site.position);
  const Vector sigma0 = f.covariance().diagonal().cwiseSqrt();
  models::ImuSample sample;
  models::TruthState truth;
  while (sim.next(sample, truth)) push_or_throw(f, sample);

  ObservabilityResult r;
  r.duration_s = sample.t - sim.initial_sample().t;
  const Matrix& P = f.covariance();
  for (int i = 0; i < L::kCal; ++i) {
    const int k = L::kNav + i;
    r.states[static_cast<std::size_t>(i)] = {L::state_names[static_cast<std::size_t>(k)], sigma0[k],
                                             std::sqrt(P(k, k))};
  }
  auto corr = [&](int a, int b) { return P(a, b) / std::sqrt(P(a, a) * P(b, b)); };
  r.corr_dbeta_ax_accel_x = corr(L::dbeta.idx, L::accel_bias.idx);
  r.corr_dbeta_ay_accel_y = corr(L::dbeta.idx + 1, L::accel_bias.idx + 1);
  r.health_failures = f.stats().health_failures;
  return r;
}

}  // namespace rins::filter
