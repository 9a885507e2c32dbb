#pragma once
// The tuning tests' data: one simulated run of a scenario held in memory, optionally with a white
// base velocity that gives the ZUPT noise a truth.

#include <vector>

#include "filter/analysis/tuning.hpp"
#include "support/run_support.hpp"

namespace rins::test {

inline filter::TuningRun simulate_run(const config::Scenario& s, double base_velocity_sigma = 0.0,
                                      std::uint64_t jitter_seed = 99) {
  models::Simulator sim(s.sim);
  filter::TuningRun run{initial_state(s, sim), sim.initial_sample(), s.prior, s.sim.site.position, {}};
  run.samples.reserve(sim.num_samples());
  std::vector<Eigen::Quaterniond> q;
  q.reserve(sim.num_samples());
  models::ImuSample sample;
  models::TruthState truth;
  while (sim.next(sample, truth)) {
    run.samples.push_back(sample);
    q.push_back(truth.q_s_n);
  }
  if (base_velocity_sigma > 0.0) filter::add_base_velocity_noise(run.samples, q, base_velocity_sigma, jitter_seed);
  return run;
}

}  // namespace rins::test
