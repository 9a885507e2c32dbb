#pragma once
// The work behind `rins fit` and `rins smooth` (and the offline columns of `rins calibrate`):
// the paper's batch fit and the iterated smoothers over a SampleSource, with their calibration
// tables. Nothing here parses the command line.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "config/scenario.hpp"
#include "filter/offline/paper_fit.hpp"
#include "filter/offline/report.hpp"
#include "filter/offline/smoother.hpp"
#include "tools/pipeline.hpp"

namespace rins::tools {

/// What an offline estimate over a source reports.
struct OfflineRun {
  std::vector<filter::CalibrationRow> table;  ///< residuals to the prior, report units
  bool have_truth = false;
  std::size_t samples = 0;                    ///< after the initial epoch
  double t0 = 0.0, t1 = 0.0, wall_s = 0.0;
  GapReport gaps;                             ///< the gap policy and the gaps bridged (fit)
};

/// The paper's fit over a source (free-inertial navigation with the prior).
struct FitRun : OfflineRun {
  filter::FitResult result;
  std::filesystem::path periods_path, final_path, resolved_path;
};

/// Free-inertial navigation of the source with the prior, fed to the fit sample by sample.
/// Throws LogError on bad input.
FitRun fit_source(const config::Scenario& scenario, const SampleSource& source, const filter::FitOptions& options,
                  const ProgressFn& progress = {});

/// The work of fit_source one sample at a time, so that it can run beside other work over the
/// same SampleStream (calibrate: beside the filter, one read of the log). Construct it with the
/// stream at its first sample, call push() after every stream.next(), finish() at the end.
/// Throws as fit_source (push: InputError when the IMU axes disagree with the site, LogError,
/// NumericalError).
class FitPass {
 public:
  /// `shared`: the free-inertial navigation the fit needs, run by its owner (calibrate: the
  /// NavigatePass of nav_prior.csv): the same prior, initial state (initial_nav_state) and
  /// vertical channel, at the stream's first sample now and pushed with the stream's samples
  /// (bridged ones first) and checked (check_navigation) before each push(). nullptr: the fit
  /// navigates itself.
  FitPass(const config::Scenario& scenario, const SampleSource& source, const filter::FitOptions& options,
          const StreamSample& stream, nav::Navigator* shared = nullptr);
  FitPass(const FitPass&) = delete;
  FitPass& operator=(const FitPass&) = delete;
  void push(const StreamSample& stream);
  /// Solves the fit; its table (wall_s: since construction). Call it once: it ends the pass.
  FitRun finish(const SampleStream& stream);

 private:
  Eigen::Vector3d v_true(const StreamSample& stream);
  void check_axes();

  const config::Scenario& scenario_;
  const SampleSource& source_;
  filter::FitOptions options_;
  WallClock clock_;
  std::optional<nav::Navigator> own_;  // without a shared navigator
  nav::Navigator& navigator_;
  filter::PaperFit fit_;
  filter::FitFeed feed_;
  Eigen::Vector3d bias_sum_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d C_b_n_;
  Eigen::Vector3d f_sum_ = Eigen::Vector3d::Zero();
  double elapsed_ = 0.0;
  bool axes_checked_ = false;
  FitRun out_;
};

struct SmoothOptions {
  filter::SmootherKind kind = filter::SmootherKind::FixedPoint;
  filter::BatchMethod method = filter::BatchMethod::Supernodal;
  int iterations = 3;  ///< at most; stops when a re-linearization no longer moves the solution
};

/// The iterated smoother over a source: the samples are replayed once per iteration.
/// Its table is at the last epoch (the biases smoothed there; Δβ and lever arms are constants),
/// in the layout of the online filter's table, so the two compare row by row.
struct SmoothRun : OfflineRun {
  filter::IteratedSmoothing result;
};

/// Throws LogError on bad input, std::invalid_argument on a filter configuration the smoother
/// cannot use (e.g. a random walk on a constant).
SmoothRun smooth_source(const config::Scenario& scenario, const SampleSource& source, const SmoothOptions& options,
                        const ProgressFn& progress = {});

/// Every estimate, σ and truth of a calibration table finite; else NumericalError "<what>: the
/// <row> <estimate|sigma|truth> is <value>".
void check_table(const std::vector<filter::CalibrationRow>& table, const std::string& what);

/// Peak resident memory of this process so far (bytes; 0 where unknown).
double peak_rss_bytes();

}  // namespace rins::tools
