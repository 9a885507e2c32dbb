#pragma once
// The smoother tests' view of a simulated run: its samples replayed and its start (what
// filter::record_run and filter::iterated_smooth take).

#include <functional>

#include "config/scenario.hpp"
#include "filter/offline/smoother.hpp"
#include "models/simulator.hpp"
#include "support/run_support.hpp"

namespace rins::test {

/// Replays the scenario's simulation, every sample after the initial epoch.
inline filter::SampleReplay simulate(const config::Scenario& s) {
  return [s](const std::function<void(const models::ImuSample&)>& sink) {
    models::Simulator sim(s.sim);
    models::ImuSample x;
    models::TruthState t;
    while (sim.next(x, t)) sink(x);
  };
}

/// The run's initial state (the scenario's initial navigation errors), first sample, prior and site.
inline filter::RunStart start_of(const config::Scenario& s) {
  models::Simulator sim(s.sim);
  return {initial_state(s, sim), sim.initial_sample(), s.prior, s.sim.site.position};
}

}  // namespace rins::test
