// Throughput of the full online calibration filter (mechanization + integrated Jacobian blocks +
// covariance propagation + ZUPT at 10 Hz) per input sample, at 20 Hz and 200 Hz input, with the
// covariance propagated every sample (rate 0) and at 10 Hz, for each error-state layout (paper:
// 21 states, full: 28, full_gyro_scale: 37, full_scale: 40) on the same recorded paper scenario.

#include <benchmark/benchmark.h>

#include "filter/calibration_filter.hpp"
#include "recorded.hpp"

namespace {

template <class L>
void BM_CalibrationFilter(benchmark::State& state) {
  const rins::bench::Recorded& r = rins::bench::recorded(static_cast<double>(state.range(0)));
  rins::filter::FilterConfig cfg = r.scenario.filter;
  cfg.propagation_rate_hz = static_cast<double>(state.range(1));
  cfg.layout = L::kind;
  std::size_t processed = 0;
  for (auto _ : state) {
    rins::filter::CalibrationFilterT<L> f(cfg, r.x0, r.first, r.scenario.prior, r.scenario.sim.site.position);
    bool ok = true;
    for (const auto& s : r.samples) ok &= rins::filter::consumed(f.push(s));
    if (!ok) {
      state.SkipWithError("the filter refused a sample");
      break;
    }
    benchmark::DoNotOptimize(f.covariance());
    processed += r.samples.size();
  }
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(processed), benchmark::Counter::kIsRate);
}
// {input rate Hz, covariance rate Hz (0 = every sample)}
BENCHMARK(BM_CalibrationFilter<rins::filter::PaperLayout>)->Args({20, 10})->Args({20, 0})->Args({200, 10})->Args({200, 0})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CalibrationFilter<rins::filter::FullLayout>)->Args({20, 10})->Args({20, 0})->Args({200, 10})->Args({200, 0})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CalibrationFilter<rins::filter::FullGyroScaleLayout>)->Args({20, 10})->Args({20, 0})->Args({200, 10})->Args({200, 0})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CalibrationFilter<rins::filter::FullScaleLayout>)->Args({20, 10})->Args({20, 0})->Args({200, 10})->Args({200, 0})->Unit(benchmark::kMillisecond);

}  // namespace
