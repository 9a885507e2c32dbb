// The 7-day run of issue 13 (tests/support/week_run.hpp) as a benchmark of the time per sample
// over a long run: the simulator makes one hour of samples into a reused buffer, then the
// engine's push() is timed over that hour, hour after hour, so only the filter is timed and
// memory stays flat. Counters (per sample, ns): the first and the last hour and their ratio, in
// wall time and in the thread's CPU time (less disturbed by other work on a shared machine), and
// the fastest and the slowest hour in CPU time; the peak RSS after hour 1 and at the end (kB).
//
//   ./build/tests/bench/rins_bench --benchmark_filter=BM_SevenDays
//
// The argument is the length in hours (168 = 7 days, 12.1 M samples at 20 Hz).

#include <benchmark/benchmark.h>

#include <algorithm>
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

void BM_SevenDays(benchmark::State& state) {
  using rins::test::kHourS;
  const auto n_hours = static_cast<std::size_t>(state.range(0));
  const rins::config::Scenario s = rins::test::week_scenario(static_cast<double>(n_hours) * kHourS);
  const auto per_hour = static_cast<std::size_t>(std::lround(kHourS * s.sim.rate_hz));
  std::vector<double> wall_ns, cpu_ns;  // per sample, per hour
  long rss_1h = 0, rss_end = 0;
  for (auto _ : state) {
    wall_ns.clear();
    cpu_ns.clear();
    rins::models::Simulator sim(s.sim);
    rins::filter::Engine engine(rins::test::week_engine_config(s), sim.initial_sample());
    std::vector<rins::models::ImuSample> hour;
    hour.reserve(per_hour);
    rins::models::TruthState truth;
    rins::models::ImuSample x;
    double filter_s = 0.0;
    bool ok = true;
    for (std::size_t h = 0; h < n_hours; ++h) {
      hour.clear();
      while (hour.size() < per_hour && sim.next(x, truth)) hour.push_back(x);
      const double c0 = thread_cpu_s();
      const auto w0 = std::chrono::steady_clock::now();
      for (const auto& sample : hour) ok &= engine.push(sample) == rins::filter::PushStatus::Ok;
      const double w = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      const double c = thread_cpu_s() - c0;
      filter_s += w;
      const double n = static_cast<double>(hour.size());
      wall_ns.push_back(1e9 * w / n);
      cpu_ns.push_back(1e9 * c / n);
      if (h == 0) rss_1h = rins::test::peak_rss_kb();
    }
    rss_end = rins::test::peak_rss_kb();
    benchmark::DoNotOptimize(engine.covariance());
    state.SetIterationTime(filter_s);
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
  set("rss_1h_kB", static_cast<double>(rss_1h));
  set("rss_end_kB", static_cast<double>(rss_end));
}
BENCHMARK(BM_SevenDays)->Arg(168)->Iterations(1)->UseManualTime()->Unit(benchmark::kSecond);

}  // namespace
