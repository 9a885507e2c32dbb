#include "tools/monte_carlo.hpp"

#include <chrono>
#include <cstring>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "tools/cli_common.hpp"
#include "tools/processes.hpp"

namespace rins::tools::cli {

filter::ConsistencyResult run_monte_carlo(const filter::SimulationSetup& setup, const filter::ConsistencyOptions& mc) {
  const Processes& procs = processes();
  Progress progress("consistency");
  std::mutex m;
  auto report = [&](double f) {
    const std::lock_guard lock(m);
    progress.update(f);
  };
  if (!procs.distributed()) return filter::run_consistency(setup, mc, report);
  filter::check_consistency_options(setup, mc);
  const auto start = std::chrono::steady_clock::now();
  const std::vector<int> mine = runs_of_rank(mc.runs, procs.rank(), procs.size());
  // this rank's traces, run after run, or 'E' and the error message
  std::vector<char> bytes{'T'};
  try {
    const std::function<void(double)> none;
    for (const filter::RunTrace& tr : filter::trace_runs(setup, mc, mine, procs.root() ? report : none)) {
      const std::vector<char> one = filter::pack_trace(tr);
      const std::uint64_t n = one.size();
      const char* p = reinterpret_cast<const char*>(&n);
      bytes.insert(bytes.end(), p, p + sizeof n);
      bytes.insert(bytes.end(), one.begin(), one.end());
    }
  } catch (const std::exception& e) {
    const std::string what = "rank " + std::to_string(procs.rank()) + ": " + e.what();
    bytes.assign(1, 'E');
    bytes.insert(bytes.end(), what.begin(), what.end());
  }
  const std::vector<std::vector<char>> all = procs.gather(bytes);
  if (bytes.front() == 'E') throw std::runtime_error(std::string(bytes.begin() + 1, bytes.end()));
  if (!procs.root()) return {};
  std::vector<filter::RunTrace> traces(static_cast<std::size_t>(mc.runs));
  for (int rank = 0; rank < procs.size(); ++rank) {
    const std::vector<char>& b = all[static_cast<std::size_t>(rank)];
    if (b.front() == 'E') throw std::runtime_error(std::string(b.begin() + 1, b.end()));
    std::size_t at = 1;
    for (int j : runs_of_rank(mc.runs, rank, procs.size())) {
      std::uint64_t n = 0;
      if (b.size() < at + sizeof n) throw std::logic_error("consistency: a rank sent fewer traces than runs");
      std::memcpy(&n, b.data() + at, sizeof n);
      at += sizeof n;
      if (b.size() - at < n) throw std::logic_error("consistency: a rank's trace is cut");
      traces[static_cast<std::size_t>(j)] = filter::unpack_trace(b.data() + at, static_cast<std::size_t>(n));
      at += static_cast<std::size_t>(n);
    }
  }
  filter::ConsistencyResult r = filter::reduce_consistency(setup, mc, traces);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace rins::tools::cli
