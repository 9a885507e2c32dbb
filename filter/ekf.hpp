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
/// without forming H, written out as the symmetric rank-2M update
///   P ← P + U Kᵀ + K Uᵀ,  U = ½ K S − P Hᵀ
/// (the same expression expanded: −K H P − P Hᵀ Kᵀ + K (H P Hᵀ + R) Kᵀ), computed on the lower
/// triangle and mirrored, so P stays exactly symmetric: M·N(N+1) multiply-adds.
template <int M, int N>
UpdateOutcome joseph_update_selector(Eigen::Matrix<double, N, N>& P, Eigen::Matrix<double, N, 1>& dx, int idx,
                                     const Eigen::Matrix<double, M, 1>& r, const Eigen::Matrix<double, M, M>& R,
                                     double gate) {
  UpdateOutcome out;
  const Eigen::Matrix<double, N, M> PHt = P.template middleCols<M>(idx);
  const Eigen::Matrix<double, M, M> S = PHt.template middleRows<M>(idx) + R;
  const Eigen::LDLT<Eigen::Matrix<double, M, M>> ldlt(S);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return out;
  const Eigen::Matrix<double, M, M> S_inv = ldlt.solve(Eigen::Matrix<double, M, M>::Identity());
  out.nis = r.dot(ldlt.solve(r));
  out.log_det_S = ldlt.vectorD().array().log().sum();
  if (!std::isfinite(out.nis) || (gate > 0.0 && out.nis > gate)) return out;
  const Eigen::Matrix<double, N, M> K = PHt.lazyProduct(S_inv);
  dx.noalias() += K * r;
  const Eigen::Matrix<double, N, M> U = 0.5 * K.lazyProduct(S) - PHt;
  for (int j = 0; j < N; ++j) {
    // rows j..N−1 of column j
    Eigen::Matrix<double, N, 1> c = U.col(0) * K(j, 0) + K.col(0) * U(j, 0);
    for (int m = 1; m < M; ++m) c += U.col(m) * K(j, m) + K.col(m) * U(j, m);
    P.col(j).tail(N - j) += c.tail(N - j);
  }
  for (int j = 1; j < N; ++j)
    for (int i = 0; i < j; ++i) P(i, j) = P(j, i);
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
