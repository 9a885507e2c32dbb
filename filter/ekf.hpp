#pragma once
// EKF machinery, fixed-size and allocation-free: structured covariance propagation, the update
// in Joseph form with an LDLT solve for a selector H, chi-square gating, covariance health checks.

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace rins::filter {

/// Propagate P over one step whose transition is Φ = [[Φ_nn, Φ_nc], [0, I]], the navigation
/// states first (rows 0..Nn−1) and constant (or random-walk) states after them. `Phi_top` is the
/// first Nn rows of Φ (Nn × N). Cost O(Nn·N²) instead of O(N³). The caller adds the process noise.
template <int Nn, int N>
void propagate_structured(Eigen::Matrix<double, N, N>& P, const Eigen::Matrix<double, Nn, N>& Phi_top,
                          Eigen::Matrix<double, Nn, N>& scratch) {
  scratch.noalias() = Phi_top * P;  // the rows of Φ P that change
  Eigen::Matrix<double, Nn, Nn> nn;
  nn.noalias() = scratch * Phi_top.transpose();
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
/// without forming H: O(M·N²).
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
  // A = (I − KH) P = P − K (rows idx.. of P);  P = A (I − KH)ᵀ + K R Kᵀ = A − (cols idx.. of A) Kᵀ + K R Kᵀ
  P.noalias() -= K * PHt.transpose();
  const Eigen::Matrix<double, N, M> AHt = P.template middleCols<M>(idx);
  const Eigen::Matrix<double, N, M> KR = K * R;
  P.noalias() += (KR - AHt) * K.transpose();
  P = 0.5 * (P + P.transpose()).eval();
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
  h.finite = P.allFinite();
  h.positive_diagonal = (P.diagonal().array() > 0.0).all();
  return h;
}

}  // namespace rins::filter
