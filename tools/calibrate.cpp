#include "tools/calibrate.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <future>
#include <optional>
#include <sstream>
#include <utility>
#include <vector>

#include "filter/ekf.hpp"
#include "tools/finite.hpp"
#include "tools/log_io.hpp"
#include "tools/sample_relay.hpp"

namespace rins::tools {
namespace {

/// DIR/states.csv: the filter's state history, decimated to a rate (the last sample always).
template <class L>
class StatesWriter {
  using Filter = filter::CalibrationFilterT<L>;

 public:
  /// The extra columns of the log in `stream` (temp_c, ...) follow the states, their values those
  /// of the sample of the row.
  StatesWriter(const std::string& path, bool with_truth, double rate_hz, const models::ImuParameters& prior,
               const SampleStream& stream)
      : csv_(path, with_extra(states_columns(with_truth, L::kind), stream.extra_columns())),
        stream_(stream),
        with_truth_(with_truth),
        grid_(rate_hz),
        prior_(prior),
        row_(csv_.num_columns()) {}

  /// Writes a row for the filter's current sample if one is due.
  void offer(const Filter& f, const filter::CalibrationTruth* truth,
             const models::TruthState* state) {
    if (!grid_.keep(f.nav_state().t)) {
      pending_ = true;
      return;
    }
    write(f, truth, state);
  }
  /// Writes the last sample if it was passed over, and closes the file.
  void finish(const Filter& f, const filter::CalibrationTruth* truth,
              const models::TruthState* state) {
    if (pending_) write(f, truth, state);
    csv_.close();
  }

 private:
  void write(const Filter& f, const filter::CalibrationTruth* truth,
             const models::TruthState* state) {
    const filter::EstimateT<L> e = f.estimate();
    filter::StateVector<L> nav_error = filter::StateVector<L>::Zero();  // of the filter's best navigation estimate
    if (state != nullptr) {
      const NavErrors n = nav_errors(f.nav_state(), *state);
      filter::seg<L::att>(nav_error) = n.phi_n;
      filter::seg<L::vel>(nav_error) = n.dv_n;
      filter::seg<L::pos>(nav_error) = n.dp_n;
      nav_error -= e.error_state;  // open loop: the solution corrected by δx
    }
    const filter::CalibrationVectorT<L> est = filter::estimated_residual(e, prior_);
    const filter::CalibrationVectorT<L> tru =
        truth != nullptr ? filter::true_residual<L>(*truth, prior_) : filter::CalibrationVectorT<L>::Zero();
    std::size_t k = 0;
    row_[k++] = e.t;
    for (int i = 0; i < L::kSize; ++i) {
      const bool nav = i < L::kNav;
      if (nav && with_truth_) row_[k++] = nav_error[i] + 0.0;
      if (!nav) row_[k++] = est[i - L::kNav];
      row_[k++] = e.sigma[i];
      if (!nav && with_truth_) row_[k++] = tru[i - L::kNav];
    }
    for (const double v : stream_.extra_values()) row_[k++] = v;
    csv_.write_row(row_);
    pending_ = false;
  }

  static std::vector<std::string> with_extra(std::vector<std::string> columns, std::span<const std::string> extra) {
    for (const std::string& c : extra) {
      if (std::find(columns.begin(), columns.end(), c) != columns.end())
        throw InputError("the log's extra column '" + c + "' has the name of a states.csv column; rename it");
      columns.push_back(c);
    }
    return columns;
  }

  CsvWriter csv_;
  const SampleStream& stream_;
  bool with_truth_;
  RowGrid grid_;
  const models::ImuParameters& prior_;
  std::vector<double> row_;
  bool pending_ = false;  // the last sample offered was not written
};

/// Ends the run (NumericalError at the current sample) when the filter lost its numerical health
/// with this sample: a covariance check failed (an entry not finite or a variance not > 0: P is
/// no longer positive definite), or the estimate or the navigation solution is not finite (or
/// the solution has diverged, tools/finite.hpp). The embedded engine keeps running and counts
/// such failures (FilterStats::health_failures); a calibration run stops at the first one, since
/// nothing after it can be trusted.
template <class Filter>
void check_filter_health(const Filter& f, filter::PushStatus status, const SampleStream& stream) {
  const char* who = "calibration filter";
  if (status == filter::PushStatus::CovarianceUnhealthy)
    stream.fail_numerical(who, f.health_message() + ": the covariance is no longer positive definite; look at the "
                               "filter's initial_sigma and noise values in the scenario and at this sample");
  check_navigation(f.nav_state(), stream, who);
  if (!f.error_state().allFinite()) stream.fail_numerical(who, "the error state is not finite");
  try {
    check_finite(f.calibration(), "the calibration estimate");
  } catch (const NumericalError& x) {
    stream.fail_numerical(who, x.what());
  }
}

/// A pass run beside the filter over the same read of the source (calibrate's navigation with
/// the prior, the paper fit's free-inertial pass). A failure stops the pass and is held: get()
/// rethrows it where the pass used to run on its own read (after the filter), so that the
/// filter's own errors come first and the outcome is that of the separate passes.
template <class Pass>
class HeldPass {
 public:
  template <class... A>
  void start(A&&... args) {
    run([&] { pass_.emplace(std::forward<A>(args)...); });
  }
  void push(const StreamSample& stream) {
    if (pass_) run([&] { pass_->push(stream); });
  }
  /// The pass while it has not failed (nullptr before start() and after a failure).
  Pass* alive() { return pass_ ? &*pass_ : nullptr; }
  /// The pass; rethrows its failure.
  Pass& get() {
    if (error_) std::rethrow_exception(error_);
    return *pass_;
  }

 private:
  template <class F>
  void run(F&& f) {
    try {
      f();
    } catch (...) {
      error_ = std::current_exception();
      pass_.reset();
    }
  }
  std::optional<Pass> pass_;
  std::exception_ptr error_;
};

/// Thrown into the smoother run early (calibrate) to stop it when the run has failed.
struct SmootherStopped {};
/// Sets the flag when it goes out of scope.
struct StopOnExit {
  std::atomic<bool>& flag;
  ~StopOnExit() { flag = true; }
};

/// The stages of the work and their share of the progress bar.
ProgressFn stage(const ProgressFn& progress, double begin, double end) {
  if (!progress) return {};
  return [=](double f) { progress(std::min(end, begin + f * (end - begin))); };
}

/// The filter pass of `calibrate` with layout L: states.csv, and the final estimate, stats,
/// verdict and table in `out`.
template <class L, class TruthNow, class Save>
void online_pass(const config::Scenario& scenario, const CalibrateInputs& in, SampleStream& stream, OutputFolder& folder,
                 const TruthNow& truth_now, const Save& save, const ProgressFn& filter_progress, CalibrateSummary& out) {
  const auto make_filter = [&] {
    if (in.align_s > 0.0) {  // the fine alignment's filter, continued from the end of the window
      std::optional<filter::AlignerT<L>> aligner;
      try {
        aligner.emplace(scenario.filter, scenario.prior, scenario.sim.site.position, alignment_config(in.align_s),
                        stream.sample());
      } catch (const std::invalid_argument& e) {
        throw InputError("--align " + format_double(in.align_s) + ": " + e.what());
      }
      out.alignment = run_alignment(*aligner, stream, save);
      return std::move(*aligner).release();
    }
    const nav::NavState initial = initial_nav_state(scenario, stream.sample());
    check_navigation(initial, stream, "calibration filter: the initial navigation state (nav.initial)");
    return filter::CalibrationFilterT<L>(scenario.filter, initial, stream.sample(), scenario.prior,
                                         scenario.sim.site.position);
  };
  filter::CalibrationFilterT<L> f = make_filter();
  // (a variance that underflows to 0 is a state known exactly: the first propagation adds noise)
  if (!filter::check_health<L::kSize>(f.covariance()).finite)
    stream.fail_numerical("calibration filter: the initial covariance (filter.initial_sigma)",
                          "an entry is not finite (a sigma whose square overflows)");
  out.t0 = out.alignment ? out.alignment->result.t_coarse : stream.sample().t;  // where the filter started
  out.states_path = folder.final_path("states.csv");
  StatesWriter<L> states(folder.temp("states.csv").string(), out.have_truth, in.states_rate_hz, scenario.prior, stream);
  states.offer(f, truth_now(), stream.truth());
  const filter::GapBounds bounds = gap_bounds(scenario);
  while (stream.next()) {
    if (!stream.bridge().empty()) {  // a bridged gap before this sample (--gaps bridge)
      const filter::PushStatus gst = f.push_bridged(stream.bridge(), bounds);
      if (!filter::consumed(gst)) stream.fail("bridging the gap before this row: " + f.refusal_message(gst, stream.bridge().front()));
      check_filter_health(f, gst, stream);
    }
    const filter::PushStatus st = f.push(stream.sample());
    if (!filter::consumed(st)) stream.fail(f.refusal_message(st, stream.sample()));
    check_filter_health(f, st, stream);
    save();
    states.offer(f, truth_now(), stream.truth());
    if (filter_progress && stream.count() % kProgressEvery == 0) filter_progress(stream.fraction());
  }
  states.finish(f, truth_now(), stream.truth());
  out.gaps = stream.gap_report();
  out.gaps_path = write_gaps_csv(out.gaps, folder);
  out.samples = f.stats().samples;
  out.t1 = stream.sample().t;
  const filter::EstimateT<L> e = f.estimate();
  out.estimate = FinalEstimate{L::kind, e.t, e.calibration, e.sigma};
  out.stats = f.stats();
  out.model = filter::model_verdict(out.stats, scenario.filter.gate_chi2);
  out.health_message = f.health_message();
  out.table = filter::calibration_table<L>(e, f.covariance(), scenario.prior,
                                        out.have_truth ? std::optional(*truth_now()) : std::nullopt,
                                        &scenario.filter.initial);
  check_table(out.table, "calibration filter: the calibration table at t = " + format_double(out.t1) + " s");

}

}  // namespace

std::vector<std::string> states_columns(bool with_truth, filter::LayoutKind layout) {
  return filter::with_layout(layout, [&]<class L>(L) {
    std::vector<std::string> c{"t"};
    for (int i = 0; i < L::kSize; ++i) {
      const std::string name(L::state_names[static_cast<std::size_t>(i)]);
      const bool nav = i < L::kNav;
      if (!nav || with_truth) c.push_back(name);
      c.push_back(name + "_sigma");
      if (!nav && with_truth) c.push_back(name + "_true");
    }
    return c;
  });
}

std::string calibration_yaml(const models::ImuParameters& calibration, const std::string& comment) {
  config::Scenario s;  // the scenario schema writes the section, in its units
  s.prior = calibration;
  const YAML::Node doc = YAML::Load(config::to_yaml(s));
  YAML::Emitter e;
  e << YAML::BeginMap << YAML::Key << "prior" << YAML::Value << doc["prior"] << YAML::EndMap;
  std::ostringstream out;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) out << "# " << line << '\n';
  out << e.c_str() << '\n';
  return out.str();
}

void write_calibration_yaml(const std::filesystem::path& path, const models::ImuParameters& calibration,
                            const std::string& comment) {
  const std::string shown = shown_path(path.string());
  check_finite(calibration, shown);
  write_yaml_file(path.string(), calibration_yaml(calibration, comment), shown);
}

CalibrateSummary calibrate(const config::Scenario& scenario, const CalibrateInputs& in, const ProgressFn& progress) {
  OutputFolder folder(in.out_dir, "calibrate");
  CalibrateSummary out = calibrate(scenario, in, folder, progress);
  folder.commit();
  return out;
}

CalibrateSummary calibrate(const config::Scenario& scenario, const CalibrateInputs& in, OutputFolder& folder,
                           const ProgressFn& progress) {
  if (!std::isfinite(in.states_rate_hz) || in.states_rate_hz < 0.0)
    throw InputError("the states rate must be a number >= 0 (0: every sample)");
  if (!std::isfinite(in.nav_rate_hz) || in.nav_rate_hz < 0.0)
    throw InputError("the navigation files' rate must be a number >= 0 (0: every sample)");
  const WallClock clock;
  const SampleSource& src = in.source;
  SampleStream stream(src);

  CalibrateSummary out;
  out.have_truth = src.has_truth();
  out.truth_from_scenario = out.have_truth && !src.simulated();
  const models::ImuParameters& true_parameters = src.simulated() ? src.simulation.truth : scenario.sim.truth;
  std::optional<filter::CalibrationTruth> truth;
  const auto truth_now = [&]() -> const filter::CalibrationTruth* {
    if (!out.have_truth) return nullptr;
    truth = filter::CalibrationTruth{true_parameters, stream.truth()->gyro_bias_s, stream.truth()->accel_bias_s};
    return &*truth;
  };

  std::optional<ImuLogWriter> imu_log;
  std::optional<TruthWriter> truth_log;
  const auto save = [&](const StreamSample& s) {
    if (!imu_log) return;
    imu_log->write(s.sample());
    truth_log->write(*s.truth());
  };
  if (in.save_log && src.simulated()) {
    out.imu_path = folder.final_path("imu.csv");
    out.truth_path = folder.final_path("truth.csv");
    imu_log.emplace(folder.temp("imu.csv").string());
    truth_log.emplace(folder.temp("truth.csv").string());
    save(stream);
  }

  // One read of the source for the filter, the navigation with the prior and the paper fit's
  // free-inertial pass (run beside it); the navigation with the final calibration reads it again.
  // After an alignment (--align) the navigation starts at t0 + S from the aligned state and the
  // fit from the aligned site, which only the filter pass finds: then both read the source again.
  const bool one_pass = !(in.align_s > 0.0);
  HeldPass<NavigatePass> nav_prior;
  HeldPass<FitPass> fit_pass;
  if (one_pass)
    nav_prior.start(scenario, stream, src.has_truth(), scenario.prior, folder, "nav_prior.csv", nullptr,
                    /*rows_on_second_thread=*/false, in.nav_rate_hz);
  const filter::FitOptions fit_options = filter::fit_options_for(scenario.sim.site);
  // The fit's free-inertial navigation is nav_prior's (the same prior, initial state and vertical
  // channel): the fit takes its states. When nav_prior fails, its failure is the run's (rethrown
  // after the filter), so the fit, without its navigation, stops there too.
  if (in.fit && one_pass && nav_prior.alive())
    fit_pass.start(scenario, src, fit_options, stream, &nav_prior.alive()->navigator());
  // The work beside the filter runs on a second thread, in the order of the samples; a failure
  // of the log writes ends the run (at the next push, at the latest when the filter's pass is
  // over: it came before whatever the filter did afterwards), the passes' failures are held.
  const auto beside_one = [&](const StreamSample& s) {
    save(s);
    nav_prior.push(s);
    if (nav_prior.alive()) fit_pass.push(s);
  };
  std::vector<std::string> beside_names;
  if (imu_log) beside_names.emplace_back("writing imu.csv and truth.csv (--save-log)");
  if (nav_prior.alive()) beside_names.emplace_back("the navigation with the prior (nav_prior.csv)");
  if (fit_pass.alive()) beside_names.emplace_back("the paper fit's accumulation");
  out.pass_contents = std::string(src.simulated() ? "the simulation" : "reading the log") +
                      (one_pass ? "" : ", the alignment") + ", the filter and states.csv";
  for (std::size_t i = 0; i < beside_names.size(); ++i)
    out.pass_contents += (i == 0 ? "; beside it on a second thread: " : ", ") + beside_names[i];
  std::optional<SampleRelay> relay;
  if (!beside_names.empty()) relay.emplace(beside_one);
  const auto beside = [&] {
    if (relay) relay->push(stream);
  };

  // progress: the filter pass (with the passes beside it), the final navigation, the smoother
  const double f_end = in.smooth ? 0.3 : 0.7, n_end = in.smooth ? 0.4 : in.fit ? 0.95 : 1.0;
  const double s_end = in.fit ? 0.95 : 1.0;
  const bool smoother_skipped = in.smooth && !src.simulated() && src.reader.gaps == GapPolicy::Bridge;
  // Without an alignment the smoother needs nothing the filter finds, and it reads the source
  // itself: it runs on a thread of its own from the start. Its result, failure and progress are
  // taken where it used to run (after the final navigation), so the outcome is the same. When
  // the run fails before that, it is stopped (at its next progress report) and its result dropped.
  std::atomic<bool> stop_smoother = false;
  std::atomic<double> smoother_done = 0.0;  // its fraction of its work
  std::future<SmoothRun> early_smooth;
  if (in.smooth && !smoother_skipped && one_pass)
    early_smooth = std::async(std::launch::async, [&] {
      return smooth_source(scenario, src, in.smoother, [&](double f) {
        if (stop_smoother) throw SmootherStopped{};
        smoother_done = f;
      });
    });
  const StopOnExit stop_early_smooth{stop_smoother};  // before early_smooth's destructor waits
  try {
    filter::with_layout(scenario.filter.layout, [&]<class L>(L) {
      online_pass<L>(scenario, in, stream, folder, truth_now, beside, stage(progress, 0.0, f_end), out);
    });
  } catch (...) {
    if (relay) relay->finish();  // the work's failure on the samples before the filter's, if any, is the first
    throw;
  }
  if (relay) relay->finish();
  if (imu_log) {
    imu_log->close();
    truth_log->close();
  }
  out.wall_s = clock.seconds();

  out.calibration_path = folder.final_path("calibration.yaml");
  write_calibration_yaml(folder.temp("calibration.yaml"), out.estimate.calibration,
                         "rins calibrate: the final online calibration at t = " + format_double(out.t1) +
                             " s, as the prior: section of a scenario (paste it there)");
  out.resolved_path = write_resolved_beside(scenario, folder);

  std::optional<NavStart> start;
  if (out.alignment) start = navigation_start(*out.alignment);
  const NavStart* from = start ? &*start : nullptr;
  if (one_pass) {
    out.nav_prior = nav_prior.get().finish();
    out.nav_final = navigate_source(scenario, src, out.estimate.calibration, folder, "nav_final.csv",
                                    stage(progress, f_end, n_end), nullptr, in.nav_rate_hz);
  } else {
    const double n_mid = 0.5 * (f_end + n_end);
    out.nav_prior = navigate_source(scenario, src, scenario.prior, folder, "nav_prior.csv",
                                    stage(progress, f_end, n_mid), from, in.nav_rate_hz);
    out.nav_final = navigate_source(scenario, src, out.estimate.calibration, folder, "nav_final.csv",
                                    stage(progress, n_mid, n_end), from, in.nav_rate_hz);
  }
  // the offline stages start from the site attitude: the aligned one when the site's is not known
  const config::Scenario aligned = out.alignment ? with_aligned_site(scenario, *out.alignment) : config::Scenario{};
  const config::Scenario& offline_scenario = out.alignment ? aligned : scenario;
  // the offline stages: a failure leaves its column empty, the online result stands
  const auto offline = [&](const char* name, const auto& work) {
    try {
      work();
    } catch (const std::exception& e) {
      out.failures.push_back({name, e.what(), std::current_exception()});
    }
  };
  if (smoother_skipped)
    out.smoother_skipped = "smoother skipped: it does not bridge gaps (--gaps bridge) yet";
  else if (in.smooth)
    offline("smoother", [&] {
      const ProgressFn smoother_progress = stage(progress, n_end, s_end);
      SmoothRun run = early_smooth.valid() ? [&] {
        while (early_smooth.wait_for(std::chrono::milliseconds(100)) != std::future_status::ready)
          if (smoother_progress) smoother_progress(smoother_done);
        return early_smooth.get();
      }()
                                           : smooth_source(offline_scenario, src, in.smoother, smoother_progress);
      write_calibration_yaml(folder.temp("smoothed_calibration.yaml"), run.result.calibration_end,
                             "rins calibrate: the smoothed calibration (biases at t = " + format_double(out.t1) +
                                 " s), as the prior: section of a scenario");
      out.smooth = std::move(run);
      out.smoothed_path = folder.final_path("smoothed_calibration.yaml");
    });
  if (in.smooth && !out.smooth) folder.drop("smoothed_calibration.yaml");  // none, nor an earlier one
  if (in.fit)
    offline("paper fit", [&] {
      if (one_pass) {
        out.fit = fit_pass.get().finish(stream);
        if (progress) progress(1.0);
      } else {
        out.fit = fit_source(offline_scenario, src, filter::fit_options_for(offline_scenario.sim.site),
                             stage(progress, s_end, 1.0));
      }
    });
  return out;
}

}  // namespace rins::tools
