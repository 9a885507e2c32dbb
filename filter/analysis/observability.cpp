#include "filter/analysis/observability.hpp"

#include <cmath>

#include "nav/navigator.hpp"

namespace rins::filter {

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

namespace {
template <class L>
ObservabilityResult analyze(const SimulationSetup& setup) {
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
  CalibrationFilterT<L> f(setup.filter, x0, sim.initial_sample(), setup.prior, sc.site.position);
  const StateVector<L> sigma0 = f.covariance().diagonal().cwiseSqrt();
  models::ImuSample sample;
  models::TruthState truth;
  while (sim.next(sample, truth)) push_or_throw(f, sample);

  ObservabilityResult r;
  r.duration_s = sample.t - sim.initial_sample().t;
  r.layout = L::kind;
  const StateMatrix<L>& P = f.covariance();
  for (int i = 0; i < L::kCal; ++i) {
    const int k = L::kNav + i;
    r.states.push_back({L::state_names[static_cast<std::size_t>(k)], L::cal_states[static_cast<std::size_t>(i)],
                        sigma0[k], std::sqrt(P(k, k))});
  }
  auto corr = [&](int a, int b) { return P(a, b) / std::sqrt(P(a, a) * P(b, b)); };
  // Δβ_ax, Δβ_ay: the first two states after the six biases in every layout
  static_assert(L::cal_states[6].q == Quantity::InstallAngle && L::cal_states[6].i == 0 &&
                L::cal_states[7].q == Quantity::InstallAngle && L::cal_states[7].i == 1);
  r.corr_dbeta_ax_accel_x = corr(L::kNav + 6, L::accel_bias.idx);
  r.corr_dbeta_ay_accel_y = corr(L::kNav + 7, L::accel_bias.idx + 1);
  r.health_failures = f.stats().health_failures;
  return r;
}
}  // namespace

ObservabilityResult analyze_observability(const SimulationSetup& setup) {
  return with_layout(setup.filter.layout, [&]<class L>(L) { return analyze<L>(setup); });
}

}  // namespace rins::filter
