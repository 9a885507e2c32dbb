// Time of the iterated smoothers (filter/offline/smoother.hpp) on 1 h and 6 h of the shipped
// paper scenario at 20 Hz with 10 Hz epochs, 3 iterations at most, the samples replayed from
// memory (the simulation is made once, outside the timing): the fixed-point smoother (the
// default of rins smooth) and, for 1 h, the CHOLMOD batch smoother.

#include <benchmark/benchmark.h>

#include <map>
#include <string>
#include <vector>

#include "config/scenario.hpp"
#include "filter/offline/smoother.hpp"
#include "models/simulator.hpp"
#include "nav/alignment.hpp"

namespace {

struct Run {
  rins::config::Scenario scenario;
  rins::filter::RunStart start;
  std::vector<rins::models::ImuSample> samples;
};

const Run& run_of(double hours) {
  static std::map<double, Run> cache;
  auto it = cache.find(hours);
  if (it != cache.end()) return it->second;
  Run r;
  r.scenario = rins::config::load_scenario(std::string(RINS_SOURCE_DIR) + "/config/zhang2015.yaml");
  r.scenario.sim.duration_s = hours * 3600.0;
  rins::models::Simulator sim(r.scenario.sim);
  rins::nav::NavState x0;
  x0.q_s_n = rins::nav::perturb_attitude(sim.initial_truth().q_s_n, r.scenario.nav.initial.attitude_error_rad);
  x0.v_n = sim.initial_truth().v_n;
  x0.position = r.scenario.sim.site.position;
  r.start = {x0, sim.initial_sample(), r.scenario.prior, r.scenario.sim.site.position};
  rins::models::ImuSample s;
  rins::models::TruthState t;
  while (sim.next(s, t)) r.samples.push_back(s);
  return cache.emplace(hours, std::move(r)).first->second;
}

void BM_IteratedSmoother(benchmark::State& state, rins::filter::SmootherKind kind) {
  const Run& r = run_of(static_cast<double>(state.range(0)));
  const rins::filter::SampleReplay replay = [&](const std::function<void(const rins::models::ImuSample&)>& sink) {
    for (const auto& s : r.samples) sink(s);
  };
  int iterations = 0;
  for (auto _ : state) {
    const rins::filter::IteratedSmoothing sm = rins::filter::iterated_smooth(r.scenario.filter, r.start, replay, 3, kind);
    benchmark::DoNotOptimize(sm.sigma_end.data());
    iterations = sm.iterations;
  }
  state.counters["iterations"] = iterations;
  state.counters["samples"] = static_cast<double>(r.samples.size());
}

BENCHMARK_CAPTURE(BM_IteratedSmoother, fixed_point, rins::filter::SmootherKind::FixedPoint)
    ->Arg(1)->Arg(6)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_IteratedSmoother, batch, rins::filter::SmootherKind::Batch)
    ->Arg(1)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
