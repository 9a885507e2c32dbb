// Speed of the Allan deviation and of the full IEEE 952 fit (filter::fit_ieee952) on a record
// the size of PSINS's static RLG record: 31 min at 100 Hz (186 000 samples), one sensor, white
// noise of a quantized angle (0.1″ in deg/h·s) with a residual 2 Hz dither (a bump to flag).

#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "filter/analysis/allan.hpp"

namespace {

constexpr double kTau0 = 0.01;

const std::vector<double>& phase() {
  static const std::vector<double> x = [] {
    const std::size_t M = 186000;
    std::mt19937_64 rng(1);
    std::normal_distribution<double> gauss(0.0, 1.0);
    std::uniform_real_distribution<double> jitter(0.8, 1.2);
    const double q = 0.1, N = 0.12, w = 2.0 * std::numbers::pi * 2.0;
    std::vector<double> out(M + 1);
    double theta = 0.0;
    for (std::size_t k = 0; k <= M; ++k) {
      const double t = static_cast<double>(k) * kTau0;
      const double d = 1000.0 * q * jitter(rng) * std::sin(2.0 * std::numbers::pi * 461.8 * t);
      out[k] = q * std::round((theta + d) / q) - d;
      theta += 15.0 * kTau0 + N * std::sqrt(kTau0) * gauss(rng) + (std::cos(w * t) - std::cos(w * (t + kTau0))) / w;
    }
    return out;
  }();
  return x;
}

void BM_AllanCurve(benchmark::State& state) {
  const rins::filter::AllanOptions options{rins::filter::AllanKind::Overlapping, static_cast<int>(state.range(0))};
  for (auto _ : state) benchmark::DoNotOptimize(rins::filter::allan_deviation_phase(phase(), kTau0, options));
  state.counters["samples"] = static_cast<double>(phase().size() - 1);
}
BENCHMARK(BM_AllanCurve)->Arg(0)->Arg(10)->Unit(benchmark::kMillisecond);  // octaves, 10 per decade

void BM_FitIeee952(benchmark::State& state) {
  const rins::filter::AllanOptions options{rins::filter::AllanKind::Overlapping, static_cast<int>(state.range(0))};
  const rins::filter::AllanCurve curve = rins::filter::allan_deviation_phase(phase(), kTau0, options);
  std::size_t bumps = 0;
  for (auto _ : state) {
    const rins::filter::Ieee952Fit fit = rins::filter::fit_ieee952(curve);
    bumps = fit.bumps.size();
    benchmark::DoNotOptimize(fit.model.coef);
  }
  state.counters["points"] = static_cast<double>(curve.size());
  state.counters["bumps"] = static_cast<double>(bumps);
}
BENCHMARK(BM_FitIeee952)->Arg(0)->Arg(10)->Unit(benchmark::kMillisecond);

}  // namespace
