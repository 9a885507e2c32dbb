#include "tools/offline.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "models/geodesy.hpp"
#include "nav/navigator.hpp"
#include "rotation/kinematics.hpp"
#include "tools/finite.hpp"

namespace rins::tools {
namespace {

/// The smoother's result is finite: its calibration, σ and covariance at the last epoch, and the
/// size of every iteration's correction; else NumericalError naming the first that is not.
void check_smoothing(const filter::IteratedSmoothing& r) {
  for (std::size_t i = 0; i < r.correction_norms.size(); ++i)
    if (!std::isfinite(r.correction_norms[i]))
      throw NumericalError("smoother: the correction of iteration " + std::to_string(i + 1) +
                           " is not finite (the linearized problem is degenerate for this run)");
  check_finite(r.calibration_end, "smoother: the smoothed calibration");
  if (!r.sigma_end.allFinite() || !r.cal_covariance_end.allFinite())
    throw NumericalError("smoother: the covariance of the smoothed calibration is not finite");
}

}  // namespace

FitPass::FitPass(const config::Scenario& scenario, const SampleSource& source, const filter::FitOptions& options,
                 const StreamSample& stream, nav::Navigator* shared)
    : scenario_(scenario),
      source_(source),
      options_(options),
      own_(shared != nullptr ? std::nullopt
                             : std::optional<nav::Navigator>(std::in_place, initial_nav_state(scenario, stream.sample()),
                                                             stream.sample(), scenario.prior, scenario.nav.vertical)),
      navigator_(shared != nullptr ? *shared : *own_),
      fit_(options_),
      feed_(scenario.sim.site.position),
      // the IMU axes against the site attitude: at rest the specific force over the first second,
      // taken to n with C_b^n(site) C_s^b(encoders), points up; an FRD log read as FLU points down
      C_b_n_(models::C_b_to_n(scenario.sim.site)) {
  out_.t0 = stream.sample().t;
  fit_.push(feed_.start(navigator_, stream.sample(), v_true(stream)));
}

Eigen::Vector3d FitPass::v_true(const StreamSample& stream) {  // the base is at rest without a truth
  const models::TruthState* truth = stream.truth();
  if (!truth) return Eigen::Vector3d::Zero();
  bias_sum_ += truth->accel_bias_s;
  return truth->v_n;
}

void FitPass::check_axes() {
  if (axes_checked_ || !(elapsed_ > 0.0)) return;
  axes_checked_ = true;
  const double f_up = f_sum_.z() / elapsed_;
  if (f_up < 0.5 * options_.g) {
    char msg[320];
    std::snprintf(msg, sizeof msg,
                  "fit: at rest the specific force over the first %.2f s points %s in the site's frame (f_U = %.3f "
                  "m/s^2): the IMU axes disagree with the site attitude (an FRD log needs site roll_deg 180 and its "
                  "heading, or its axes converted; docs/DESIGN.md 3.3)",
                  elapsed_, f_up < 0.0 ? "down" : "sideways", f_up);
    throw InputError(msg);
  }
}

void FitPass::push(const StreamSample& stream) {
  if (!axes_checked_) {
    if (stream.sample().t - out_.t0 <= 1.0) {
      f_sum_ += C_b_n_ * rotation::C_s_to_b(stream.sample().enc_x, stream.sample().enc_z) * stream.sample().dvel;
      elapsed_ = stream.sample().t - out_.t0;
    } else {
      check_axes();
    }
  }
  if (own_) {
    navigate_sample(navigator_, stream);  // the fit sees the log's rows only
    check_navigation(navigator_.state(), stream, "paper fit: navigation with the prior");
  }
  fit_.push(feed_.next(navigator_, v_true(stream)));
  ++out_.samples;
}

FitRun FitPass::finish(const SampleStream& stream) {
  check_axes();
  out_.gaps = stream.gap_report();
  out_.t1 = stream.sample().t;
  out_.result = fit_.solve();
  out_.wall_s = clock_.seconds();
  out_.have_truth = source_.has_truth();
  std::optional<filter::CalibrationTruth> truth;
  if (out_.have_truth)  // parameters from the simulation or the scenario; the mean bias over the run
    truth = filter::CalibrationTruth{source_.simulated() ? source_.simulation.truth : scenario_.sim.truth, std::nullopt,
                                     bias_sum_ / static_cast<double>(stream.count())};
  out_.table = filter::fit_table(out_.result, scenario_.prior, truth);
  check_table(out_.table, "paper fit");
  return std::move(out_);  // (finish ends the pass: no copy of the result beside the store)
}

FitRun fit_source(const config::Scenario& scenario, const SampleSource& source, const filter::FitOptions& options,
                  const ProgressFn& progress) {
  SampleStream stream(source);
  FitPass pass(scenario, source, options, stream);
  while (stream.next()) {
    pass.push(stream);
    if (progress && stream.count() % kProgressEvery == 1) progress(stream.fraction());
  }
  FitRun out = pass.finish(stream);
  if (progress) progress(1.0);
  return out;
}

namespace {

/// The resource estimate before the smoother allocates: the batch and RTS smoothers keep every
/// epoch (the batch smoother about five N×N matrices an epoch — transition, noise, information,
/// factor fill — the RTS smoother three; N: the layout's states); the fixed-point smoother keeps
/// none. A run that cannot fit is refused as too large an input (exit 2), instead of ending in
/// std::bad_alloc after the work.
void check_smoother_memory(const config::Scenario& scenario, const SampleSource& source,
                           const SmoothOptions& options) {
  if (options.kind == filter::SmootherKind::FixedPoint) return;
  const double samples = estimated_samples(source);
  const double rate = source.simulated() ? source.simulation.rate_hz : scenario.sim.rate_hz;
  const double epoch_hz = scenario.filter.propagation_rate_hz > 0.0 ? scenario.filter.propagation_rate_hz : rate;
  const double epochs = samples * std::min(1.0, epoch_hz / rate);
  const double kN = filter::with_layout(scenario.filter.layout, []<class L>(L) { return double(L::kSize); });
  const double per_epoch = (options.kind == filter::SmootherKind::Batch ? 5.0 : 3.0) * kN * kN * sizeof(double);
  const double need = epochs * per_epoch;
  char what[160];
  std::snprintf(what, sizeof what, "the %s smoother, keeping %.0f epochs of %.1f kB,",
                options.kind == filter::SmootherKind::Batch ? "batch" : "RTS", epochs, per_epoch / 1e3);
  check_memory(need, what, "use a shorter log (or calibrate --no-smooth)");
}

}  // namespace

SmoothRun smooth_source(const config::Scenario& scenario, const SampleSource& source, const SmoothOptions& options,
                        const ProgressFn& progress) {
  refuse_bridge(source, "the smoother", "it replays the samples through its own filter, which does not bridge yet");
  check_smoother_memory(scenario, source, options);
  const WallClock clock;
  SmoothRun out;
  filter::RunStart start;
  {
    SampleStream stream(source);
    start = {initial_nav_state(scenario, stream.sample()), stream.sample(), scenario.prior,
             scenario.sim.site.position};
    out.t0 = stream.sample().t;
  }
  std::optional<models::TruthState> last_truth;
  int pass = 0;
  const double passes = std::max(1, options.iterations);
  // The first pass reads (or simulates) the source and, when the samples fit in kCacheBytes, keeps
  // them: the later passes replay them from memory (the same samples: a refusal would have come
  // in the first pass, with its row).
  constexpr double kCacheBytes = 1e9;
  const double estimate = estimated_samples(source);
  bool cache = options.iterations > 1 && estimate > 0.0 && estimate * sizeof(models::ImuSample) <= kCacheBytes;
  std::vector<models::ImuSample> cached;
  const filter::SampleReplay replay = [&](const std::function<void(const models::ImuSample&)>& sink) {
    if (pass > 0 && cache) {
      std::size_t n = 0;
      for (const models::ImuSample& x : cached) {
        sink(x);
        if (++n % kProgressEvery == 0 && progress)
          progress(std::min(1.0, (pass + static_cast<double>(n) / static_cast<double>(cached.size())) / passes));
      }
      ++pass;
      return;
    }
    SampleStream stream(source);
    std::size_t n = 0;
    while (stream.next()) {
      stream.guard([&] { sink(stream.sample()); });
      if (cache) cached.push_back(stream.sample());
      if (cache && static_cast<double>(cached.size() * sizeof(models::ImuSample)) > kCacheBytes) {
        cache = false;  // the estimate was short: replay from the source instead
        std::vector<models::ImuSample>().swap(cached);
      }
      if (++n % kProgressEvery == 0 && progress) progress(std::min(1.0, (pass + stream.fraction()) / passes));
    }
    out.samples = n;
    out.t1 = stream.sample().t;
    if (stream.truth()) last_truth = *stream.truth();
    ++pass;
  };
  out.result = filter::iterated_smooth(scenario.filter, start, replay, options.iterations, options.kind,
                                       options.method);
  check_smoothing(out.result);
  out.wall_s = clock.seconds();
  out.have_truth = source.has_truth() && last_truth.has_value();
  std::optional<filter::CalibrationTruth> truth;
  if (out.have_truth)
    truth = filter::CalibrationTruth{source.simulated() ? source.simulation.truth : scenario.sim.truth,
                                     last_truth->gyro_bias_s, last_truth->accel_bias_s};
  out.table = filter::with_layout(scenario.filter.layout, [&]<class L>(L) {
    filter::EstimateT<L> e;
    e.t = out.result.t_end;
    e.calibration = out.result.calibration_end;
    e.sigma = out.result.sigma_end;
    e.error_state = filter::StateVector<L>::Zero();
    filter::StateMatrix<L> P = filter::StateMatrix<L>::Zero();
    P.template bottomRightCorner<L::kCal, L::kCal>() = out.result.cal_covariance_end;
    return filter::calibration_table<L>(e, P, scenario.prior, truth);
  });
  check_table(out.table, "smoother");
  if (progress) progress(1.0);
  return out;
}

void check_table(const std::vector<filter::CalibrationRow>& table, const std::string& what) {
  for (const filter::CalibrationRow& r : table)
    for (const auto& [name, v] : {std::pair{"estimate", r.estimate}, std::pair{"sigma", r.sigma},
                                  std::pair{"truth", r.truth.value_or(0.0)}})
      if (!std::isfinite(v))
        throw NumericalError(what + ": the " + name + " of " + r.name + " is " + (std::isnan(v) ? "nan" : "infinite"));
}

double peak_rss_bytes() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return 0.0;
  return static_cast<double>(u.ru_maxrss) * 1024.0;  // Linux: kilobytes
}

}  // namespace rins::tools
