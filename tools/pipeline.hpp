#pragma once
// The work behind the `rins` commands, independent of the command line: simulate a scenario to
// files, navigate a log file or a simulation, stream the samples of a run with their truth.
// Every run writes the resolved scenario beside its outputs. (The calibration: calibrate.hpp.)

#include <Eigen/Core>
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "config/scenario.hpp"
#include "filter/gap_noise.hpp"
#include "models/simulator.hpp"
#include "nav/navigator.hpp"
#include "nav/strapdown.hpp"
#include "tools/csv.hpp"
#include "tools/log_io.hpp"
#include "tools/output_folder.hpp"

namespace rins::tools {

/// Called now and then with the fraction of the work done, in [0, 1].
using ProgressFn = std::function<void(double fraction)>;

/// Measures wall time from construction.
class WallClock {
 public:
  double seconds() const;

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

/// Name of the resolved scenario written beside every output.
inline constexpr const char* kResolvedScenarioFile = "scenario.resolved.yaml";

struct SimulateSummary {
  std::size_t samples = 0;  ///< intervals simulated (the log has one row more: t0)
  double duration_s = 0.0;
  double rate_hz = 0.0;
  double wall_s = 0.0;
  std::filesystem::path imu_path, truth_path, resolved_path;
};

/// Runs models::Simulator over the scenario and writes imu.csv, truth.csv and the resolved
/// scenario into `out` (committed by the caller).
SimulateSummary simulate_to_files(const config::Scenario& scenario, OutputFolder& out, const ProgressFn& progress = {});
/// The same into `dir`, committed at the end.
SimulateSummary simulate_to_files(const config::Scenario& scenario, const std::filesystem::path& dir,
                                  const ProgressFn& progress = {});

/// The initial navigation state at the first log row: attitude C_b^n(site) · C_s^b(enc_x, enc_z)
/// perturbed by nav.initial.attitude_error, velocity = nav.initial.velocity_error, position =
/// site + nav.initial.position_error (ENU m).
nav::NavState initial_nav_state(const config::Scenario& scenario, const models::ImuSample& first);

/// Where the samples of a run come from: a log file (with, optionally, a truth file at the same
/// times), or the truth simulator of a scenario, run sample by sample (nothing written).
struct SampleSource {
  std::string log_path;                ///< empty: simulate `simulation`
  std::string truth_path;              ///< with a log; empty: no truth
  CsvReaderOptions reader;
  LogFormatSpec log_format;            ///< the log's format (--log-format; csv-map: the scenario's log:)
  models::SimulatorConfig simulation;  ///< without a log

  bool simulated() const { return log_path.empty(); }
  bool has_truth() const { return simulated() || !truth_path.empty(); }
};

/// Samples in the source: the simulation's count, or a log's size over the mean length of its
/// first rows (an estimate, for resource checks; 0 when unknown).
double estimated_samples(const SampleSource& source);
/// Memory the system can still give (MemAvailable of /proc/meminfo), bytes; 0 where unknown.
double available_memory_bytes();
/// The resource estimate before a command allocates: throws InputError "<what> would need about
/// X GB; Y GB are available: <advice>" when `need_bytes` exceeds 80 % of the available memory.
void check_memory(double need_bytes, const std::string& what, const std::string& advice);

/// A gap of a log bridged under GapPolicy::Bridge (tools/csv.hpp).
struct GapRecord {
  double t_before = 0.0, t_after = 0.0;  ///< times of the rows around the gap, s
  std::uint32_t missing = 0;             ///< samples lost
  std::string where;                     ///< "<log>:<line>" (rins-bin: offset) of the row after the gap
};

/// The gap policy of a run and the gaps it bridged.
struct GapReport {
  GapPolicy policy = GapPolicy::Reject;
  std::uint32_t max_gap = 0;
  bool log = false;  ///< a log was read (a simulation has no gaps)
  std::vector<GapRecord> gaps;
  std::uint64_t missing() const;   ///< samples lost in all
  std::uint32_t longest() const;   ///< the most samples lost in one gap
};
/// One line naming the policy and, bridging, the count, the samples lost and the longest gap:
/// "gaps: reject (a gap refuses the log)", "gaps: bridge (--max-gap 10): 3 gaps bridged, 4
/// samples missing, longest 2 (gaps.csv)". Empty for a simulation.
std::string gap_summary_line(const GapReport& report);
/// Bridging: writes gaps.csv (t_before_s, t_after_s, missing, where; one row a gap) into `out`.
/// Returns its final path (empty when not bridging).
std::filesystem::path write_gaps_csv(const GapReport& report, OutputFolder& out);
/// Throws InputError "<command> cannot bridge gaps: <why>; ..." when `source` asks for
/// --gaps bridge: for the commands that need every sample (or copy rows).
void refuse_bridge(const SampleSource& source, const std::string& command, const std::string& why);
/// The bounds of the motion a gap may hide, from the scenario: the rotation scheme's largest
/// angular acceleration, the prior lever arms plus 3 initial σ, the encoder resolution.
filter::GapBounds gap_bounds(const config::Scenario& scenario);

/// The current sample of a pass over a SampleSource, with what the passes over it read: its
/// truth, the samples bridged before it, and where it is (for their error messages). A
/// SampleStream is one; a copy of it is a snapshot of its current sample that another thread
/// can replay (calibrate's passes beside the filter) while the stream reads on: its messages
/// name the same log place, and it reads nothing of the stream but the log's path.
class StreamSample {
 public:
  const models::ImuSample& sample() const { return sample_; }
  /// The truth at sample().t; nullptr without a truth.
  const models::TruthState* truth() const { return has_truth_ ? &truth_ : nullptr; }
  /// Samples read, t0 included (bridged ones not counted).
  std::size_t count() const { return count_; }
  /// The estimates of the samples lost just before sample() (GapPolicy::Bridge, nav::bridge_gap),
  /// to be pushed before it; empty when no gap preceded it.
  std::span<const models::ImuSample> bridge() const { return bridge_; }
  /// Throws for the current sample: LogError at its log line, or (simulated) std::runtime_error.
  [[noreturn]] void fail(const std::string& reason) const;
  /// Where the current sample is: "<log>:<line>" or "the simulation".
  std::string where() const;
  /// Throws NumericalError "<who> at t = <t> s: <problem> (the last sample: <where()>; ...)": the
  /// computation over the samples so far failed at the current one, which passed its checks.
  [[noreturn]] void fail_numerical(const std::string& who, const std::string& problem) const;
  /// Runs `step` on the current sample, turning its std::invalid_argument into fail().
  template <class F>
  void guard(F&& step) const {
    try {
      step();
    } catch (const std::invalid_argument& e) {
      fail(e.what());
    }
  }

 protected:
  models::ImuSample sample_;
  models::TruthState truth_;
  bool has_truth_ = false;
  std::size_t count_ = 0;
  std::vector<models::ImuSample> bridge_;
  const ImuLogReader* log_ = nullptr;  // the log read (nullptr: simulated); only its path is read
  LogPlace place_;                     // of sample_ in the log
};

/// One pass over a SampleSource with one sample in memory. Construction reads the initial epoch
/// t0 (the first row); next() moves to the following sample. The truth rows must have the log's
/// times exactly. Throws LogError `<file>:<line>: <reason>` on bad input.
class SampleStream : public StreamSample {
 public:
  explicit SampleStream(const SampleSource& source);
  ~SampleStream();
  SampleStream(const SampleStream&) = delete;
  SampleStream& operator=(const SampleStream&) = delete;

  /// The next sample; false at the end (where a truth file must end too), and then sample()
  /// and truth() still hold the last one. bridge() is valid until the next next().
  bool next();
  /// The policy and the gaps bridged so far.
  const GapReport& gap_report() const { return gaps_; }
  /// The log's extra columns (temp_c, ...) and their values at sample(); none when simulated.
  std::span<const std::string> extra_columns() const;
  std::span<const double> extra_values() const;
  /// Fraction of the run read, for progress.
  double fraction() const;

 private:
  struct Files;
  std::unique_ptr<Files> files_;           // log (+ truth) readers
  std::unique_ptr<models::Simulator> sim_;  // or the simulator
  models::ImuSample prev_;  // the sample (read or bridged) before sample_
  GapReport gaps_;
};

/// Where free navigation starts when it does not start at the first sample with the site
/// attitude: after an alignment (tools/align.hpp), at the sample of time `t` with `state`.
struct NavStart {
  double t = 0.0;
  nav::NavState state;
  models::ImuParameters calibration;  ///< the compensation handed on with the state (navigate_log)
};

struct NavigateInputs {
  std::string log_path;
  std::string truth_path;  ///< empty: no truth, no errors
  std::filesystem::path out_dir;
  CsvReaderOptions reader;
  LogFormatSpec log_format;  ///< csv-map: the scenario's log: section is used
  /// Set (--align): navigate from start->t with start->state and start->calibration instead of
  /// from t0 with the site attitude and the prior.
  std::optional<NavStart> start;
  double rows_rate_hz = 0.0;  ///< rows of nav.csv per second (RowGrid; the last always); 0: every sample
};

struct NavigateSummary {
  std::size_t rows = 0;  ///< samples navigated, t0 included
  std::size_t rows_written = 0;  ///< rows of the navigation file (rows unless decimated)
  double rows_rate_hz = 0.0;     ///< its decimation (RowGrid), 0: every sample
  double t0 = 0.0, t1 = 0.0;
  nav::NavState initial_state, final_state;
  bool have_truth = false;
  double max_horizontal_speed_m_s = 0.0;  ///< of the solution (the base is at rest: its error without a truth)
  // with a truth (computed − true):
  double max_horizontal_velocity_error_m_s = 0.0;
  double final_horizontal_velocity_error_m_s = 0.0;
  Eigen::Vector3d max_abs_attitude_error_rad = Eigen::Vector3d::Zero();  ///< per ENU axis
  Eigen::Vector3d final_attitude_error_rad = Eigen::Vector3d::Zero();
  double final_horizontal_position_error_m = 0.0;
  double wall_s = 0.0;
  GapReport gaps;
  std::filesystem::path nav_path, resolved_path, gaps_path;
};

/// Throws NumericalError (SampleStream::fail_numerical) if the navigation state `x` after the
/// current sample of `stream` is not finite or its speed beyond kMaxSpeedAtRestMs
/// (tools/finite.hpp): `who` names the computation ("navigation with the prior calibration").
void check_navigation(const nav::NavState& x, const StreamSample& stream, const std::string& who);

/// Navigates the stream's current sample, the samples bridged before it first (their rows are
/// not written: a navigation file holds the log's rows only); a failure of the navigation is the
/// sample's (StreamSample::guard).
void navigate_sample(nav::Navigator& navigator, const StreamSample& stream);

/// The log that `inputs` names, read with the scenario's `log:` mapping.
SampleSource log_source(const config::Scenario& scenario, const NavigateInputs& inputs);

/// Free-inertial navigation of a log with the scenario's prior calibration and nav settings;
/// writes nav.csv (with the error columns when a truth is given; its rows must have the log's
/// times exactly) and the resolved scenario into `out` (committed by the caller; inputs.out_dir
/// is not used). Throws LogError on bad input, NumericalError when the solution diverges
/// (check_navigation) or its errors against the truth are not finite.
NavigateSummary navigate_log(const config::Scenario& scenario, const NavigateInputs& inputs, OutputFolder& out,
                             const ProgressFn& progress = {});
/// The same into inputs.out_dir, committed at the end.
NavigateSummary navigate_log(const config::Scenario& scenario, const NavigateInputs& inputs,
                             const ProgressFn& progress = {});

/// The free-inertial navigation of navigate_source one sample at a time, so that it can run
/// beside other work over the same SampleStream (calibrate: beside the filter, one read of the
/// log). Construct it with the stream at its first sample (the row t0 is written then), call
/// push() after every stream.next(), finish() at the end. Throws as navigate_source.
///
/// With `rows_on_second_thread`, the navigation and its checks stay on the calling thread and
/// the rows (formatting, the errors against the truth, the file) are written on a second thread,
/// in order (BlockRelay, tools/sample_relay.hpp): not for a pass that already runs on a relay's
/// thread (calibrate's nav_prior). A failure of the writing is then known at a later push() or at
/// finish(); a caller whose own work fails during the pass calls settle() before rethrowing, so
/// that a failure of an earlier row comes first, as it did without the thread.
class NavigatePass {
 public:
  /// `start`: after an alignment, its state at the stream's current sample (nullptr: the site's).
  /// `rows_rate_hz`: the file's rows (RowGrid: the first, one on each grid time, the last), the
  /// figures of the summary over every sample all the same; 0: a row every sample.
  NavigatePass(const config::Scenario& scenario, const StreamSample& stream, bool have_truth,
               const models::ImuParameters& calibration, OutputFolder& out, const std::string& name,
               const NavStart* start = nullptr, bool rows_on_second_thread = false, double rows_rate_hz = 0.0);
  NavigatePass(const NavigatePass&) = delete;
  NavigatePass& operator=(const NavigatePass&) = delete;
  ~NavigatePass();
  /// Navigates the stream's current sample and writes its row (or hands it to the writing thread).
  void push(const StreamSample& stream);
  /// Waits until the rows handed over so far are written; rethrows the writing's failure.
  void settle();
  /// Closes the file; the summary (wall_s: since construction).
  NavigateSummary finish();
  /// The navigation, after the last push() (FitPass takes it instead of navigating again).
  nav::Navigator& navigator() { return navigator_; }

 private:
  struct RowRelay;  // the writing thread (pipeline.cpp)
  /// A row handed to the writing thread: the state and, when the source has one, the part of its
  /// truth that the errors need (time, attitude, velocity, position), not the whole TruthState.
  struct NavRow {
    nav::NavState state, truth;
    bool has_truth = false;
    bool keep = true;  // written (else only its figures)
  };
  /// The figures of the errors against the truth, kept by write() on the thread that writes.
  struct TruthFigures {
    double max_horizontal_velocity_error_m_s = 0.0, final_horizontal_velocity_error_m_s = 0.0;
    double final_horizontal_position_error_m = 0.0;
    Eigen::Vector3d max_abs_attitude_error_rad = Eigen::Vector3d::Zero();
    Eigen::Vector3d final_attitude_error_rad = Eigen::Vector3d::Zero();
  };
  void record(const StreamSample& stream);
  /// The row of `x` when `keep` (else it is held as the last one passed over) and, with a truth,
  /// the figures of its errors.
  void write(const nav::NavState& x, const models::TruthState* truth, bool keep);

  std::string who_;
  WallClock clock_;
  NavigateSummary out_;
  NavWriter writer_;
  nav::Navigator navigator_;
  RowGrid grid_;
  alignas(64) TruthFigures figures_;  // the writing thread's (its own cache line)
  std::optional<NavRow> passed_over_;  // the writing thread's: the last row not kept
  std::unique_ptr<RowRelay> relay_;   // last: stopped and joined before the rest goes
};

/// Free-inertial navigation of `source` with `calibration` as the compensation, from
/// initial_nav_state (or, with `start`, from start->state at the sample of time start->t, the rows
/// before it not written) and with the scenario's vertical-channel settings; writes the file
/// `name` of `out` (with the error columns when the source has a truth), its rows on a second
/// thread (NavigatePass). Throws LogError on bad input, InputError when the source has no sample
/// at start->t.
NavigateSummary navigate_source(const config::Scenario& scenario, const SampleSource& source,
                                const models::ImuParameters& calibration, OutputFolder& out, const std::string& name,
                                const ProgressFn& progress = {}, const NavStart* start = nullptr,
                                double rows_rate_hz = 0.0);

/// Progress is reported every this many samples.
inline constexpr std::size_t kProgressEvery = 4096;

/// Writes the resolved scenario into `out`; returns its final path.
std::filesystem::path write_resolved_beside(const config::Scenario& scenario, OutputFolder& out);


}  // namespace rins::tools
