// The 7-day run of issue 13 (tests/support/week_run.hpp) as a benchmark of the time per sample
// over a long run: the simulator makes one hour of samples into a reused buffer, then the
// engine's push() is timed over that hour, hour after hour, so only the filter is timed and
// memory stays flat. Counters (per sample, ns): the first and the last hour and their ratio, in
// wall time and in the thread's CPU time (less disturbed by other work on a shared machine), and
// the fastest and the slowest hour in CPU time; the peak RSS after hour 1 and at the end (kB).
// Since one hour's time on a shared machine says as much about the other work on it as about the
// filter, the engine after hour 1 and after the last hour are also timed against each other,
// interleaved (ab_*: see the code).
//
//   ./build/tests/bench/rins_bench --benchmark_filter=BM_SevenDays
//
// The argument is the length in hours (168 = 7 days, 12.1 M samples at 20 Hz).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <chrono>
#include <cmath>
#include <ctime>
#include <vector>

#include "support/week_run.hpp"

namespace {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// Pushes `n` samples from `x` and returns the thread's CPU time taken (s); `ok` &= every push Ok.
double timed_push(rins::filter::Engine& engine, const rins::models::ImuSample* x, std::size_t n, bool& ok) {
  const double c0 = thread_cpu_s();
  for (std::size_t i = 0; i < n; ++i) ok &= engine.push(x[i]) == rins::filter::PushStatus::Ok;
  return thread_cpu_s() - c0;
}

void BM_SevenDays(benchmark::State& state) {
  using rins::models::ImuSample;
  using rins::test::kHourS;
  const auto n_hours = static_cast<std::size_t>(state.range(0));
  // one hour more than the run: the data of the A/B comparison below
  const rins::config::Scenario s = rins::test::week_scenario(static_cast<double>(n_hours + 1) * kHourS);
  const rins::filter::EngineConfig cfg = rins::test::week_engine_config(s);
  const auto per_hour = static_cast<std::size_t>(std::lround(kHourS * s.sim.rate_hz));
  std::vector<double> wall_ns, cpu_ns;  // per sample, per hour
  long rss_1h = 0, rss_end = 0;
  double ab_early_ns = 0.0, ab_late_ns = 0.0;
  bool ok = true;
  for (auto _ : state) {
    wall_ns.clear();
    cpu_ns.clear();
    rins::models::Simulator sim(s.sim);
    rins::filter::Engine engine(cfg, sim.initial_sample());
    std::vector<ImuSample> hour;
    hour.reserve(per_hour);
    rins::models::TruthState truth;
    ImuSample x;
    auto next_hour = [&](rins::models::Simulator& from, std::vector<ImuSample>& into) {
      into.clear();
      while (into.size() < per_hour && from.next(x, truth)) into.push_back(x);
    };
    std::vector<std::uint8_t> after_first_hour;
    double filter_s = 0.0;
    for (std::size_t h = 0; h < n_hours; ++h) {
      next_hour(sim, hour);
      const auto w0 = std::chrono::steady_clock::now();
      const double c = timed_push(engine, hour.data(), hour.size(), ok);
      const double w = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      filter_s += w;
      const double n = static_cast<double>(hour.size());
      wall_ns.push_back(1e9 * w / n);
      cpu_ns.push_back(1e9 * c / n);
      if (h == 0) {
        rss_1h = rins::test::peak_rss_kb();
        after_first_hour = engine.save();
      }
    }
    rss_end = rins::test::peak_rss_kb();
    state.SetIterationTime(filter_s);

    // A/B on a shared machine: the engine as it was after hour 1 and as it is after the last
    // hour (both restored from snapshots) each push the hour that followed, alternating in blocks
    // of 5 min so that both see the same load; the fastest of three passes of each.
    std::vector<ImuSample> late, early;
    next_hour(sim, late);
    rins::models::Simulator again(s.sim);
    next_hour(again, early);
    next_hour(again, early);  // hour 2
    const std::vector<std::uint8_t> after_last_hour = engine.save();
    const std::size_t block = per_hour / 12;
    double best_early = 1e300, best_late = 1e300;
    for (int pass = 0; pass < 3; ++pass) {
      rins::filter::Engine a = rins::filter::Engine::restore(cfg, after_first_hour);
      rins::filter::Engine b = rins::filter::Engine::restore(cfg, after_last_hour);
      double ta = 0.0, tb = 0.0;
      for (std::size_t i = 0; i < per_hour; i += block) {
        const std::size_t n = std::min(block, per_hour - i);
        ta += timed_push(a, early.data() + i, n, ok);
        tb += timed_push(b, late.data() + i, n, ok);
      }
      best_early = std::min(best_early, ta);
      best_late = std::min(best_late, tb);
    }
    ab_early_ns = 1e9 * best_early / static_cast<double>(per_hour);
    ab_late_ns = 1e9 * best_late / static_cast<double>(per_hour);
    benchmark::DoNotOptimize(engine.covariance());
    if (!ok || engine.stats().health_failures != 0) {
      state.SkipWithError("a push was not Ok");
      return;
    }
  }
  auto set = [&](const char* name, double v) { state.counters[name] = benchmark::Counter(v); };
  set("first_h_ns", wall_ns.front());
  set("last_h_ns", wall_ns.back());
  set("last/first", wall_ns.back() / wall_ns.front());
  set("first_h_cpu_ns", cpu_ns.front());
  set("last_h_cpu_ns", cpu_ns.back());
  set("cpu_last/first", cpu_ns.back() / cpu_ns.front());
  set("min_h_cpu_ns", *std::min_element(cpu_ns.begin(), cpu_ns.end()));
  set("max_h_cpu_ns", *std::max_element(cpu_ns.begin(), cpu_ns.end()));
  set("ab_early_cpu_ns", ab_early_ns);
  set("ab_late_cpu_ns", ab_late_ns);
  set("ab_late/early", ab_late_ns / ab_early_ns);
  set("rss_1h_kB", static_cast<double>(rss_1h));
  set("rss_end_kB", static_cast<double>(rss_end));
}
BENCHMARK(BM_SevenDays)->Arg(168)->Iterations(1)->UseManualTime()->Unit(benchmark::kSecond);

}  // namespace
