#pragma once
// Offline counterparts of the online filter (docs/DESIGN.md §3.3), on the filter's own linear
// model:
//   - the run is recorded as the open-loop error-state model of the navigation with a fixed
//     compensation: steps x_k = Φ_k x_{k−1} + w_k (filter/propagation.hpp) and the accepted
//     ZUPTs z_k = H x_k + v_k, H selecting the velocity error;
//   - an RTS smoother over the recorded model;
//   - the batch smoother: the whole run as one sparse least-squares problem in the error states
//     — block-tridiagonal in time (navigation and bias states y_k), with the constant
//     calibration parameters c (Δβ, lever arms) as one block coupled to all epochs and ordered
//     last — solved by a sparse Cholesky factorization (SuiteSparse CHOLMOD through Eigen's
//     CholmodSupport), the pattern analysed once and factorized per iteration;
//   - iterations: the compensation and the initial state are corrected with the smoothed
//     solution and the run is re-linearized about it.
// Nothing here reads files: the caller replays the samples.

#include <cstddef>
#include <deque>
#include <functional>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "filter/calibration_filter.hpp"
#include "filter/propagation.hpp"
#include "models/imu_model.hpp"
#include "models/geodesy.hpp"
#include "models/imu_sample.hpp"
#include "nav/strapdown.hpp"

namespace rins::filter {

using CalVector = Eigen::Matrix<double, DefaultLayout::kCal, 1>;
using CalMatrix = Eigen::Matrix<double, DefaultLayout::kCal, DefaultLayout::kCal>;

/// The linear model of one recorded run.
struct LinearRun {
  Matrix P0;                      ///< prior covariance of x_0
  Vector x0_mean = Vector::Zero();  ///< prior mean of x_0 (non-zero once the start was corrected)
  std::deque<ErrorStep> steps;    ///< step k (0-based) ends at steps[k].t (a deque: no 2× peak while growing)
  struct Zupt {
    std::size_t after_step;       ///< the ZUPT is at the end of steps[after_step]
    Eigen::Vector3d z;            ///< computed velocity of O (m/s)
    double sigma;                 ///< m/s
  };
  std::vector<Zupt> zupts;        ///< accepted ZUPTs only
  std::size_t rejected_zupts = 0;
};

/// Replays every sample of the run, in order, into `sink` (the first, initial epoch excluded).
using SampleReplay = std::function<void(const std::function<void(const models::ImuSample&)>& sink)>;

/// Where the run starts and what it compensates.
struct RunStart {
  nav::NavState state;            ///< navigation state at the initial epoch
  models::ImuSample first;        ///< the initial epoch
  models::ImuParameters calibration;
  models::Geodetic site;
};

/// Navigate the run open loop (the filter with feedback off) and record its linear model.
LinearRun record_run(const FilterConfig& cfg, const RunStart& start, const SampleReplay& replay);

/// Smoothed error state at the initial epoch, with its covariance, and at the last epoch.
struct SmoothedStart {
  Vector x0 = Vector::Zero();
  Matrix P0 = Matrix::Zero();  ///< RTS: full; batch: the calibration block (bias states and constants)
  Vector xK = Vector::Zero();  ///< at the last epoch (= the forward filter's there)
  Matrix PK = Matrix::Zero();  ///< RTS: full; batch: the calibration block
};

/// Rauch–Tung–Striebel smoother: forward filter (Joseph updates, as online) and backward pass.
SmoothedStart rts_smooth(const LinearRun& run);

/// Sparse batch least squares of the same model (CHOLMOD). The solver keeps its symbolic
/// analysis: later solves with the same pattern (same steps and ZUPT epochs) only factorize.
class BatchSmoother {
 public:
  enum class Method { Supernodal, Simplicial };
  explicit BatchSmoother(Method method = Method::Supernodal);
  ~BatchSmoother();
  BatchSmoother(const BatchSmoother&) = delete;
  BatchSmoother& operator=(const BatchSmoother&) = delete;

  /// x_0 (all states) and the covariance of the calibration states (bias states at t_0 and the
  /// constants c) from selected columns of the inverse. Requires zero process noise on Δβ and
  /// the lever arms (constants) and non-zero on every other state (throws std::invalid_argument).
  SmoothedStart solve(const LinearRun& run);

  struct Stats {
    std::size_t unknowns = 0, nnz_matrix = 0;  ///< of the lower triangle
    double nnz_factor = 0.0;                   ///< non-zeros of L (fill-in)
    double assemble_s = 0.0, analyse_s = 0.0, factorize_s = 0.0, solve_s = 0.0;
    bool analysed_now = false;
  };
  const Stats& stats() const { return stats_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Stats stats_;
};

/// Iterated smoothing: record, smooth, correct the compensation and the initial state with the
/// smoothed solution, and record again about it.
struct IteratedSmoothing {
  models::ImuParameters calibration;  ///< compensation after the last iteration (smoothed estimate, biases at t_0)
  nav::NavState initial;              ///< corrected initial state
  Vector sigma;                       ///< √diag of the covariance of the last solve (t_0; calibration states)
  CalMatrix cal_covariance;           ///< covariance of the calibration states (t_0)
  /// The same at the last epoch: the smoothed biases there, the constants as above.
  double t_end = 0.0;
  models::ImuParameters calibration_end;
  Vector sigma_end;
  CalMatrix cal_covariance_end;
  int iterations = 0;
  std::vector<double> correction_norms;  ///< scaled size of each iteration's correction
  std::vector<BatchSmoother::Stats> solver_stats;
  std::size_t steps = 0, zupts = 0;
};
enum class SmootherKind { Batch, Rts };
IteratedSmoothing iterated_smooth(const FilterConfig& cfg, RunStart start, const SampleReplay& replay,
                                  int max_iterations = 3, SmootherKind kind = SmootherKind::Batch,
                                  BatchSmoother::Method method = BatchSmoother::Method::Supernodal);

}  // namespace rins::filter
