#pragma once
// Discrete error-state propagation (docs/DESIGN.md §3.2), shared by the online filter and the
// offline smoothers so that both use one linearization.
//
// Discretization: over a covariance step of length T the rotating blocks of F are integrated
// sample by sample (A = ∫F dt, exact for the IMU's rotation within the step) and
//   Φ  = I + A + A²/2,
//   Qd = Q T + (A Q T + Q T Aᵀ)/2 + A Q T Aᵀ/3,
// the second-order Taylor expansions of exp(∫F) and ∫Φ Q Φᵀ; Qd is positive semi-definite by
// construction. Φ keeps the layout's structure: identity on the calibration states.

#include <Eigen/Core>

#include "filter/error_model.hpp"
#include "filter/state_layout.hpp"

namespace rins::filter {

/// One covariance step x_k = Φ x_{k−1} + w, w ~ N(0, Qd), ending at time t.
template <class L>
struct ErrorStepT {
  using Vector = StateVector<L>;
  using Matrix = StateMatrix<L>;
  using NavMatrix = Eigen::Matrix<double, L::kNav, L::kNav>;
  double t = 0.0, dt = 0.0;
  NavRowsT<L> Phi_top;  ///< the navigation rows of Φ (the calibration rows are those of I)
  Vector q;             ///< diag(Q)·T
  NavRowsT<L> AQ_top;   ///< A diag(q)
  NavMatrix AQA;        ///< A diag(q) Aᵀ (non-zero in the navigation block only)

  /// The full Qd.
  Matrix Qd() const;
  /// P ← Φ P Φᵀ + Qd, in O(Nn·N²).
  void propagate(Matrix& P, NavRowsT<L>& scratch) const;
  /// x ← Φ x.
  void propagate(Vector& x) const;
};

/// Accumulates the rotating blocks sample by sample and builds the step.
template <class L>
class ErrorStepBuilderT {
 public:
  explicit ErrorStepBuilderT(const StateVector<L>& q_continuous) : q_c_(q_continuous) { rot_.set_zero(); }
  void accumulate(const ErrorModelPoint& p, double dt) {
    rot_.accumulate(p, dt);
    elapsed_ += dt;
  }
  double elapsed() const { return elapsed_; }
  /// Builds the step ending at t from what was accumulated (at position e, velocity v_n), and
  /// starts the next one.
  void build(const models::earth::Local& e, const Eigen::Vector3d& v_n, double t, ErrorStepT<L>& out,
             double vertical_k1 = 0.0, double vertical_k2 = 0.0);

  /// What was accumulated since the last build (the continuous noise is configuration), to save
  /// and restore a builder exactly.
  struct Snapshot {
    RotatingBlocksT<L> rotating;
    double elapsed = 0.0;
  };
  Snapshot snapshot() const { return {rot_, elapsed_}; }
  void restore(const Snapshot& s) {
    rot_ = s.rotating;
    elapsed_ = s.elapsed;
  }

 private:
  StateVector<L> q_c_;
  RotatingBlocksT<L> rot_;
  double elapsed_ = 0.0;
};

// The paper layout's instances, for the code that is not layout-generic.
using Vector = StateVector<DefaultLayout>;
using Matrix = StateMatrix<DefaultLayout>;
using NavMatrix = Eigen::Matrix<double, DefaultLayout::kNav, DefaultLayout::kNav>;
using ErrorStep = ErrorStepT<DefaultLayout>;
using ErrorStepBuilder = ErrorStepBuilderT<DefaultLayout>;

}  // namespace rins::filter
