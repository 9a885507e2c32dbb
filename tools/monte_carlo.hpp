#pragma once
// The Monte Carlo of `rins consistency` and `rins study` (docs/DESIGN.md §3.4): the runs on this
// process's threads, or spread over the ranks under mpirun.

#include "filter/analysis/consistency.hpp"

namespace rins::tools::cli {

/// The Monte Carlo runs of the setup: on threads in this process, or, under mpirun, run j on
/// rank j mod size (each on its threads), the traces gathered and reduced in run order on rank 0 —
/// the same numbers as one process. Every rank must call it (a collective); only rank 0's result
/// is meaningful (the others get an empty one). A run's failure on any rank is thrown on every rank.
filter::ConsistencyResult run_monte_carlo(const filter::SimulationSetup& setup, const filter::ConsistencyOptions& mc);

}  // namespace rins::tools::cli
