#pragma once
// Offline counterparts of the online filter (docs/DESIGN.md §3.3), on the filter's own linear
// model, for any error-state layout L (state_layout.hpp; explicit instances for the three):
//   - the run is recorded as the open-loop error-state model of the navigation with a fixed
//     compensation: steps x_k = Φ_k x_{k−1} + w_k (filter/propagation.hpp) and the accepted
//     ZUPTs z_k = H x_k + v_k, H selecting the velocity error;
//   - an RTS smoother over the recorded model;
//   - the batch smoother: the whole run as one sparse least-squares problem in the error states
//     — block-tridiagonal in time (navigation and bias states y_k), with the constant
//     calibration parameters c (every calibration block after the biases) as one block coupled
//     to all epochs and ordered last — solved by a sparse Cholesky factorization (SuiteSparse
//     CHOLMOD through Eigen's CholmodSupport), the pattern analysed once and factorized per
//     iteration;
//   - the fixed-point smoother: the forward filter of the same model with its state augmented
//     by the initial y_0 (the constants c are the same in x_0 and x_k), run while the model is
//     recorded, so that nothing per epoch is kept: its y_0 part and the covariance of the
//     augmented state at the end are the smoothed start, its x_K part the smoothed end — the
//     same estimate as the batch and RTS smoothers (a linear Gaussian model) in O(1) memory;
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

template <class L>
using CalMatrixT = Eigen::Matrix<double, L::kCal, L::kCal>;
using CalVector = CalibrationVectorT<DefaultLayout>;
using CalMatrix = CalMatrixT<DefaultLayout>;

/// The linear model of one recorded run.
template <class L>
struct LinearRunT {
  StateMatrix<L> P0;                            ///< prior covariance of x_0
  StateVector<L> x0_mean = StateVector<L>::Zero();  ///< prior mean of x_0 (non-zero once the start was corrected)
  std::deque<ErrorStepT<L>> steps;  ///< step k (0-based) ends at steps[k].t (a deque: no 2× peak while growing)
  struct Zupt {
    std::size_t after_step;       ///< the ZUPT is at the end of steps[after_step]
    Eigen::Vector3d z;            ///< computed velocity of O (m/s)
    double sigma;                 ///< m/s
  };
  std::vector<Zupt> zupts;        ///< accepted ZUPTs only
  std::size_t rejected_zupts = 0;
};
using LinearRun = LinearRunT<DefaultLayout>;

/// Replays every sample of the run, in order, into `sink` (the first, initial epoch excluded).
using SampleReplay = std::function<void(const std::function<void(const models::ImuSample&)>& sink)>;

/// Where the run starts and what it compensates.
struct RunStart {
  nav::NavState state;            ///< navigation state at the initial epoch
  models::ImuSample first;        ///< the initial epoch
  models::ImuParameters calibration;
  models::Geodetic site;
};

/// Navigate the run open loop (the filter of layout L with feedback off; cfg.layout must be
/// L::kind) and record its linear model.
template <class L = DefaultLayout>
LinearRunT<L> record_run(const FilterConfig& cfg, const RunStart& start, const SampleReplay& replay);

/// Smoothed error state at the initial epoch, with its covariance, and at the last epoch.
template <class L>
struct SmoothedStartT {
  StateVector<L> x0 = StateVector<L>::Zero();
  StateMatrix<L> P0 = StateMatrix<L>::Zero();  ///< RTS, fixed point: full; batch: the calibration block (bias states and constants)
  StateVector<L> xK = StateVector<L>::Zero();  ///< at the last epoch (= the forward filter's there)
  StateMatrix<L> PK = StateMatrix<L>::Zero();  ///< RTS, fixed point: full; batch: the calibration block
};
using SmoothedStart = SmoothedStartT<DefaultLayout>;

/// Rauch–Tung–Striebel smoother: forward filter (Joseph updates, as online) and backward pass.
template <class L>
SmoothedStartT<L> rts_smooth(const LinearRunT<L>& run);

/// The fixed-point smoother of a recorded run (the recursion that fixed_point_smooth runs while
/// recording, here over a stored run: the same arithmetic).
template <class L>
SmoothedStartT<L> fixed_point_smooth(const LinearRunT<L>& run);

/// The CHOLMOD factorization of the batch smoother.
enum class BatchMethod { Supernodal, Simplicial };
/// Sizes and timings of one batch solve.
struct BatchStats {
  std::size_t unknowns = 0, nnz_matrix = 0;  ///< of the lower triangle
  double nnz_factor = 0.0;                   ///< non-zeros of L (fill-in)
  double assemble_s = 0.0, analyse_s = 0.0, factorize_s = 0.0, solve_s = 0.0;
  bool analysed_now = false;
};

/// Sparse batch least squares of the same model (CHOLMOD). The solver keeps its symbolic
/// analysis: later solves with the same pattern (same steps and ZUPT epochs) only factorize.
template <class L>
class BatchSmootherT {
 public:
  using Method = BatchMethod;
  using Stats = BatchStats;
  explicit BatchSmootherT(Method method = Method::Supernodal);
  ~BatchSmootherT();
  BatchSmootherT(const BatchSmootherT&) = delete;
  BatchSmootherT& operator=(const BatchSmootherT&) = delete;

  /// x_0 (all states) and the covariance of the calibration states (bias states at t_0 and the
  /// constants c) from selected columns of the inverse. Requires zero process noise on the
  /// constants and non-zero on every other state (throws std::invalid_argument).
  SmoothedStartT<L> solve(const LinearRunT<L>& run);

  const Stats& stats() const { return stats_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Stats stats_;
};
using BatchSmoother = BatchSmootherT<DefaultLayout>;

/// Iterated smoothing: record, smooth, correct the compensation and the initial state with the
/// smoothed solution, and record again about it. Sized by the layout that ran (`layout`).
struct IteratedSmoothing {
  LayoutKind layout = LayoutKind::Paper;
  models::ImuParameters calibration;  ///< compensation after the last iteration (smoothed estimate, biases at t_0)
  nav::NavState initial;              ///< corrected initial state
  Eigen::VectorXd sigma;              ///< √diag of the covariance of the last solve (t_0; kSize; batch: calibration states only)
  Eigen::MatrixXd cal_covariance;     ///< covariance of the calibration states (t_0; kCal × kCal)
  /// The same at the last epoch: the smoothed biases there, the constants as above.
  double t_end = 0.0;
  models::ImuParameters calibration_end;
  Eigen::VectorXd sigma_end;
  Eigen::MatrixXd cal_covariance_end;
  int iterations = 0;
  std::vector<double> correction_norms;  ///< scaled size of each iteration's correction
  std::vector<BatchStats> solver_stats;  ///< batch only
  std::size_t steps = 0, zupts = 0;
};
/// Batch: BatchSmootherT (CHOLMOD); Rts: rts_smooth; FixedPoint: the fixed-point smoother run
/// while recording (nothing stored per epoch).
enum class SmootherKind { Batch, Rts, FixedPoint };
/// Stops after `max_iterations` or once a correction is below 1e-4 prior σ. cfg.layout must be
/// L::kind.
template <class L>
IteratedSmoothing iterated_smooth(const FilterConfig& cfg, RunStart start, const SampleReplay& replay,
                                  int max_iterations = 3, SmootherKind kind = SmootherKind::Batch,
                                  BatchMethod method = BatchMethod::Supernodal);
/// The same in the layout cfg.layout.
IteratedSmoothing iterated_smooth(const FilterConfig& cfg, RunStart start, const SampleReplay& replay,
                                  int max_iterations = 3, SmootherKind kind = SmootherKind::Batch,
                                  BatchMethod method = BatchMethod::Supernodal);

}  // namespace rins::filter
