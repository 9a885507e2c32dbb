#pragma once
// The work behind `rins calibrate`: run the online calibration filter over a log or a
// simulation, sample by sample, and write its state history, the final calibration, and the
// navigation of the same data with the prior and with the final calibration.

#include <exception>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "config/scenario.hpp"
#include "filter/calibration_filter.hpp"
#include "filter/engine.hpp"
#include "filter/offline/report.hpp"
#include "tools/align.hpp"
#include "tools/offline.hpp"
#include "tools/pipeline.hpp"

namespace rins::tools {

struct CalibrateInputs {
  SampleSource source;            ///< a log (scenario from its side) or the scenario's simulation
  std::filesystem::path out_dir;
  double states_rate_hz = 10.0;   ///< rows of states.csv per second; 0 = every sample (the last always)
  double nav_rate_hz = 0.0;       ///< rows of nav_prior.csv and nav_final.csv per second; 0 = every sample (the last always)
  bool save_log = false;          ///< simulated: also write imu.csv and truth.csv
  bool smooth = true;             ///< also run the iterated smoother (offline columns of the table)
  SmoothOptions smoother;
  bool fit = true;                ///< also run the paper's fit
  /// --align S (> 0): the site attitude is not known. Align over the first S seconds
  /// (tools/align.hpp); the online filter is the fine alignment's filter continued from t0 + S
  /// (states.csv starts there), the navigation passes start there with the aligned state, and the
  /// smoother and the fit start from the aligned base attitude. 0: the site attitude.
  double align_s = 0.0;
};

/// An offline stage of `rins calibrate` that failed; the online result stands without it.
struct StageFailure {
  std::string stage;         ///< "smoother", "paper fit"
  std::string message;       ///< what() of the failure
  std::exception_ptr error;  ///< the failure itself (its type gives the exit status)
};

/// The online filter's final estimate, of whichever layout ran.
struct FinalEstimate {
  filter::LayoutKind layout = filter::LayoutKind::Paper;
  double t = 0.0;
  models::ImuParameters calibration;  ///< total compensated values (prior + estimated residuals)
  Eigen::VectorXd sigma;              ///< √diag(P), SI, in the layout's order
};

struct CalibrateSummary {
  std::vector<filter::CalibrationRow> table;  ///< at the end of the run
  bool have_truth = false;
  bool truth_from_scenario = false;  ///< parameters from the scenario, states from a truth file
  FinalEstimate estimate;            ///< final
  filter::FilterStats stats;
  filter::ModelVerdict model;        ///< whether the error model fits the ZUPTs of the run
  std::string health_message;        ///< the last failed covariance check
  std::size_t samples = 0;           ///< pushed into the filter (t0 not counted)
  double t0 = 0.0, t1 = 0.0;
  double wall_s = 0.0;               ///< of the filter pass (with the passes run beside it)
  /// What the filter pass (and wall_s) contains, for the summary: "the simulation, the filter and
  /// states.csv; beside it on a second thread: the navigation with the prior (nav_prior.csv), ...".
  std::string pass_contents;
  NavigateSummary nav_prior, nav_final;
  std::optional<SmoothRun> smooth;   ///< with inputs.smooth
  std::optional<FitRun> fit;         ///< with inputs.fit
  std::optional<AlignmentSummary> alignment;  ///< with inputs.align_s > 0
  std::vector<StageFailure> failures;  ///< offline stages that failed (their column is then empty)
  std::string smoother_skipped;        ///< why the smoother did not run although asked (empty: it ran)
  GapReport gaps;                      ///< the gap policy and the gaps bridged
  std::filesystem::path states_path, calibration_path, resolved_path, imu_path, truth_path, smoothed_path, gaps_path;
};

/// Column names of states.csv: t, then per state of the layout's state_names — navigation
/// states `<name>` (true error, with a truth) and `<name>_sigma`; calibration states `<name>`
/// (estimated residual, SI), `<name>_sigma` and `<name>_true` (with a truth).
std::vector<std::string> states_columns(bool with_truth, filter::LayoutKind layout = filter::LayoutKind::Paper);

/// The calibration as a `prior:` section of the scenario schema (its units), to paste into a scenario.
std::string calibration_yaml(const models::ImuParameters& calibration, const std::string& comment);
/// Writes calibration_yaml to `path` (a temporary of an OutputFolder); throws std::runtime_error if it cannot.
void write_calibration_yaml(const std::filesystem::path& path, const models::ImuParameters& calibration,
                            const std::string& comment);

/// Runs the filter over the source and, beside it on the same read, the navigation with the prior
/// and (with inputs.fit) the paper fit's free-inertial pass; then reads the source again to
/// navigate it with the final calibration. Writes states.csv, calibration.yaml, nav_prior.csv, nav_final.csv,
/// scenario.resolved.yaml (and imu.csv, truth.csv with save_log) into `out` (committed by the
/// caller; inputs.out_dir is not used). Throws LogError on bad input. Then, as asked, the
/// iterated smoother (smoothed_calibration.yaml beside the rest, its own reads) and the paper's
/// fit (solved from the first read); the failure of one of these is recorded in `failures`, not thrown (the online
/// result stands; an earlier smoothed_calibration.yaml is then removed at commit).
CalibrateSummary calibrate(const config::Scenario& scenario, const CalibrateInputs& inputs, OutputFolder& out,
                           const ProgressFn& progress = {});
/// The same into inputs.out_dir, committed at the end (also when an offline stage failed).
CalibrateSummary calibrate(const config::Scenario& scenario, const CalibrateInputs& inputs,
                           const ProgressFn& progress = {});

}  // namespace rins::tools
