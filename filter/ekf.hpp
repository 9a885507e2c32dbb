#pragma once
// EKF machinery, fixed-size and allocation-free: structured covariance propagation, the update
// in Joseph form with an LDLT solve for a selector H, chi-square gating, covariance health checks.

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace rins::filter {

/// Propagate P over one step whose transition is Φ = [[Φ_nn, Φ_nc], [0, I]], the navigation
/// states first (rows 0..Nn−1) and constant (or random-walk) states after them. `Phi_top` is the
/// first Nn rows of Φ (Nn × N). The calibration block of P is left as it is (Φ is the identity
/// there); the rows of Φ P that change are computed column by column as fixed-size sums (no
/// general matrix-product machinery: at these sizes its packing costs more than the arithmetic),
/// and Φ_top P Φ_topᵀ from them. Cost Nn·N² + Nn²·N multiply-adds instead of O(N³); P stays
/// exactly symmetric if it was. The caller adds the process noise.
template <int Nn, int N>
void propagate_structured(Eigen::Matrix<double, N, N>& P, const Eigen::Matrix<double, Nn, N>& Phi_top,
                          Eigen::Matrix<double, Nn, N>& scratch) {
  using NavColumn = Eigen::Matrix<double, Nn, 1>;
  // scratch = Φ_top P, column j = Σ_k Φ_top.col(k) P(k, j)
  for (int j = 0; j < N; ++j) {
    NavColumn c = Phi_top.col(0) * P(0, j);
    for (int k = 1; k < N; ++k) c += Phi_top.col(k) * P(k, j);
    scratch.col(j) = c;
  }
  // nn = scratch Φ_topᵀ, column j = Σ_k scratch.col(k) Φ_top(j, k)
  Eigen::Matrix<double, Nn, Nn> nn;
  for (int j = 0; j < Nn; ++j) {
    NavColumn c = scratch.col(0) * Phi_top(j, 0);
    for (int k = 1; k < N; ++k) c += scratch.col(k) * Phi_top(j, k);
    nn.col(j) = c;
  }
  P.template topLeftCorner<Nn, Nn>() = 0.5 * (nn + nn.transpose());
  P.template topRightCorner<Nn, N - Nn>() = scratch.template rightCols<N - Nn>();
  P.template bottomLeftCorner<N - Nn, Nn>() = scratch.template rightCols<N - Nn>().transpose();
}

struct UpdateOutcome {
  bool accepted = false;
  double nis = 0.0;         ///< normalized innovation squared rᵀ S⁻¹ r
  double log_det_S = 0.0;   ///< log det S, for the innovation likelihood
};

/// Measurement update z = H x + noise(R) for H = [0 … I … 0] selecting the M states at `idx`
/// (ZUPT, velocity and position fixes), with residual r = z − H x̂ (x̂ = 0 in an error-state
/// filter between resets). Gate: reject when NIS > gate (gate <= 0 disables); P and dx are then
/// untouched. Joseph form P = (I − KH) P (I − KH)ᵀ + K R Kᵀ, K = P Hᵀ S⁻¹ from an LDLT of S,
/// without forming H: A = (I − KH) P = P − K (P Hᵀ)ᵀ, then P = A + (K R − A Hᵀ) Kᵀ, both as
/// column-wise fixed-size products (2·M·N² multiply-adds), and P made exactly symmetric.
template <int M, int N>
UpdateOutcome joseph_update_selector(Eigen::Matrix<double, N, N>& P, Eigen::Matrix<double, N, 1>& dx, int idx,
                                     const Eigen::Matrix<double, M, 1>& r, const Eigen::Matrix<double, M, M>& R,
                                     double gate) {
  UpdateOutcome out;
  const Eigen::Matrix<double, N, M> PHt = P.template middleCols<M>(idx);
  const Eigen::Matrix<double, M, M> S = PHt.template middleRows<M>(idx) + R;
  const Eigen::LDLT<Eigen::Matrix<double, M, M>> ldlt(S);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return out;
  out.nis = r.dot(ldlt.solve(r));
  out.log_det_S = ldlt.vectorD().array().log().sum();
  if (!std::isfinite(out.nis) || (gate > 0.0 && out.nis > gate)) return out;
  const Eigen::Matrix<double, N, M> K = ldlt.solve(PHt.transpose()).transpose();
  dx.noalias() += K * r;
  // The Joseph form itself, not an expansion of it that assumes the optimal gain: with a ZUPT σ far
  // below the prior's (R ≪ H P Hᵀ), P − K S Kᵀ-type forms lose the posterior to cancellation and
  // to the rounding of K, which the Joseph form is insensitive to at first order.
  // A = (I − KH) P = P − K (PHt)ᵀ;  P = A (I − KH)ᵀ + K R Kᵀ = A + (K R − A Hᵀ) Kᵀ. Column by
  // column as fixed-size products (no general matrix-product path at these sizes).
  for (int j = 0; j < N; ++j) P.col(j).noalias() -= K.lazyProduct(PHt.row(j).transpose());
  const Eigen::Matrix<double, N, M> W = K.lazyProduct(R) - P.template middleCols<M>(idx);
  for (int j = 0; j < N; ++j) P.col(j).noalias() += W.lazyProduct(K.row(j).transpose());
  for (int j = 1; j < N; ++j)
    for (int i = 0; i < j; ++i) P(i, j) = P(j, i) = 0.5 * (P(i, j) + P(j, i));
  out.accepted = true;
  return out;
}

/// Covariance health: every entry finite, the diagonal positive. (Symmetry is not checked: the
/// propagation and the update keep P symmetric by construction.)
struct Health {
  bool finite = true, positive_diagonal = true;
  bool ok() const { return finite && positive_diagonal; }
};
template <int N>
Health check_health(const Eigen::Matrix<double, N, N>& P) {
  Health h;
  // a NaN or an infinity makes the sum non-finite; a finite sum that overflows is checked entry by entry
  h.finite = std::isfinite(P.sum()) || P.allFinite();
  h.positive_diagonal = (P.diagonal().array() > 0.0).all();
  return h;
}

}  // namespace rins::filter
