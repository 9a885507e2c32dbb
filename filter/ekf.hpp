#pragma once
// EKF machinery, fixed-size and allocation-free: structured covariance propagation, the update
// in Joseph form with a fixed-size LDLᵀ solve for a selector H, chi-square gating, covariance health checks.

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace rins::filter {

namespace detail {
/// Calls f.template operator()<J0, W>() for the column blocks [J0, J0 + W) of an N-column matrix,
/// J0 = 0, B, 2B, … and W = min(B, N − J0): the lower-triangle kernels below use the fixed-size
/// tail of rows J0..N−1 of each block's columns.
template <int N, int B, int J0 = 0, class F>
void for_column_blocks(F&& f) {
  if constexpr (J0 < N) {
    f.template operator()<J0, (N - J0 < B ? N - J0 : B)>();
    for_column_blocks<N, B, J0 + B>(f);
  }
}
}  // namespace detail

/// Propagate P over one step whose transition is Φ = [[Φ_nn, Φ_nc], [0, I]], the navigation
/// states first (rows 0..Nn−1) and constant (or random-walk) states after them. `Phi_top` is the
/// first Nn rows of Φ (Nn × N). The calibration block of P is left as it is (Φ is the identity
/// there); the rows of Φ P that change are computed column by column as fixed-size sums (no
/// general matrix-product machinery: at these sizes its packing costs more than the arithmetic),
/// and the lower triangle of Φ_top P Φ_topᵀ from them, mirrored. Cost Nn·N² + ~Nn²·N/2
/// multiply-adds instead of O(N³); P stays exactly symmetric if it was. The caller adds the process noise.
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
  // nn = scratch Φ_topᵀ (symmetric), column j = Σ_k scratch.col(k) Φ_top(j, k) on rows i >= j,
  // stored at (i, j) and (j, i)
  detail::for_column_blocks<Nn, 4>([&]<int J0, int Width>() {
    constexpr int R = Nn - J0;
    for (int j = J0; j < J0 + Width; ++j) {
      Eigen::Matrix<double, R, 1> c = scratch.col(0).template tail<R>() * Phi_top(j, 0);
      for (int k = 1; k < N; ++k) c += scratch.col(k).template tail<R>() * Phi_top(j, k);
      for (int i = j; i < Nn; ++i) P(i, j) = P(j, i) = c[i - J0];
    }
  });
  P.template topRightCorner<Nn, N - Nn>() = scratch.template rightCols<N - Nn>();
  P.template bottomLeftCorner<N - Nn, Nn>() = scratch.template rightCols<N - Nn>().transpose();
}

struct UpdateOutcome {
  bool accepted = false;
  double nis = 0.0;         ///< normalized innovation squared rᵀ S⁻¹ r
  double log_det_S = 0.0;   ///< log det S, for the innovation likelihood
};

/// LDLᵀ of a small symmetric matrix without pivoting (S = L D Lᵀ, L unit lower triangular), fixed
/// size: for the innovation covariance of an update. ok() is false unless every pivot d_k is finite
/// and > 0, i.e. unless S is positive definite to working precision.
template <int M>
class SmallLdlt {
 public:
  explicit SmallLdlt(const Eigen::Matrix<double, M, M>& S) {
    L_.setIdentity();
    for (int j = 0; j < M; ++j) {
      double d = S(j, j);
      for (int k = 0; k < j; ++k) d -= L_(j, k) * L_(j, k) * d_[k];
      d_[j] = d;
      if (!(d > 0.0) || !std::isfinite(d)) return;
      for (int i = j + 1; i < M; ++i) {
        double v = S(i, j);
        for (int k = 0; k < j; ++k) v -= L_(i, k) * L_(j, k) * d_[k];
        L_(i, j) = v / d;
      }
    }
    ok_ = true;
  }
  bool ok() const { return ok_; }
  /// log det S = Σ log d_k
  double log_det() const { return d_.array().log().sum(); }
  /// S⁻¹ b
  Eigen::Matrix<double, M, 1> solve(const Eigen::Matrix<double, M, 1>& b) const {
    Eigen::Matrix<double, M, 1> x = b;
    for (int i = 1; i < M; ++i)
      for (int k = 0; k < i; ++k) x[i] -= L_(i, k) * x[k];
    for (int i = 0; i < M; ++i) x[i] /= d_[i];
    for (int i = M - 2; i >= 0; --i)
      for (int k = i + 1; k < M; ++k) x[i] -= L_(k, i) * x[k];
    return x;
  }
  /// S⁻¹ = L⁻ᵀ D⁻¹ L⁻¹, exactly symmetric (its lower triangle, mirrored)
  Eigen::Matrix<double, M, M> inverse() const {
    Eigen::Matrix<double, M, M> Li = Eigen::Matrix<double, M, M>::Identity();  // L⁻¹, unit lower triangular
    for (int j = 0; j < M; ++j)
      for (int i = j + 1; i < M; ++i) {
        double v = -L_(i, j);
        for (int k = j + 1; k < i; ++k) v -= L_(i, k) * Li(k, j);
        Li(i, j) = v;
      }
    Eigen::Matrix<double, M, M> X;
    for (int j = 0; j < M; ++j)
      for (int i = j; i < M; ++i) {
        double v = 0.0;
        for (int k = i; k < M; ++k) v += Li(k, i) * Li(k, j) / d_[k];
        X(i, j) = X(j, i) = v;
      }
    return X;
  }

 private:
  Eigen::Matrix<double, M, M> L_;
  Eigen::Matrix<double, M, 1> d_ = Eigen::Matrix<double, M, 1>::Zero();
  bool ok_ = false;
};

/// Measurement update z = H x + noise(R) for H = [0 … I … 0] selecting the M states at `idx`
/// (ZUPT, velocity and position fixes), with residual r = z − H x̂ (x̂ = 0 in an error-state
/// filter between resets). Gate: reject when NIS > gate (gate <= 0 disables); P and dx are then
/// untouched; also rejected (P and dx untouched) when S = H P Hᵀ + R is not positive definite
/// (SmallLdlt) or the NIS is not finite. Joseph form P = (I − KH) P (I − KH)ᵀ + K R Kᵀ with
/// K = P Hᵀ S⁻¹, without forming H: A = (I − KH) P = P − K (P Hᵀ)ᵀ and P = A + (K R − A Hᵀ) Kᵀ,
/// i.e. entry by entry P(i, j) = P(i, j) − K_i·(PHᵀ)_j + W_i·K_j with W = K R − A Hᵀ, evaluated on
/// the lower triangle (i ≥ j) and mirrored, so P is exactly symmetric.
template <int M, int N>
UpdateOutcome joseph_update_selector(Eigen::Matrix<double, N, N>& P, Eigen::Matrix<double, N, 1>& dx, int idx,
                                     const Eigen::Matrix<double, M, 1>& r, const Eigen::Matrix<double, M, M>& R,
                                     double gate) {
  using NM = Eigen::Matrix<double, N, M>;
  UpdateOutcome out;
  const NM PHt = P.template middleCols<M>(idx);
  const Eigen::Matrix<double, M, M> Pss = PHt.template middleRows<M>(idx);  // H P Hᵀ
  const SmallLdlt<M> ldlt(Pss + R);
  if (!ldlt.ok()) return out;
  out.nis = r.dot(ldlt.solve(r));
  out.log_det_S = ldlt.log_det();
  if (!std::isfinite(out.nis) || (gate > 0.0 && out.nis > gate)) return out;
  const Eigen::Matrix<double, M, M> S_inv = ldlt.inverse();
  NM K;  // P Hᵀ S⁻¹, column m = Σ_k PHt.col(k) S⁻¹(k, m)
  for (int m = 0; m < M; ++m) {
    Eigen::Matrix<double, N, 1> c = PHt.col(0) * S_inv(0, m);
    for (int k = 1; k < M; ++k) c += PHt.col(k) * S_inv(k, m);
    K.col(m) = c;
  }
  for (int m = 0; m < M; ++m) dx += K.col(m) * r[m];
  // The Joseph form itself, not an expansion of it that assumes the optimal gain: with a ZUPT σ far
  // below the prior's (R ≪ H P Hᵀ), P − K S Kᵀ-type forms lose the posterior to cancellation and
  // to the rounding of K, which the Joseph form is insensitive to at first order.
  // A Hᵀ = (I − KH) P Hᵀ = PHt − K (H P Hᵀ);  W = K R − A Hᵀ.
  NM W;
  for (int m = 0; m < M; ++m) {
    Eigen::Matrix<double, N, 1> AHt = PHt.col(m), KR = K.col(0) * R(0, m);
    for (int k = 0; k < M; ++k) AHt -= K.col(k) * Pss(k, m);
    for (int k = 1; k < M; ++k) KR += K.col(k) * R(k, m);
    W.col(m) = KR - AHt;
  }
  // Column j, by blocks of columns as fixed-size vectors over the rows from the block's first column
  // on: rows i >= j are P⁺(i, j), stored there and at (j, i); the rows above j within the block are
  // not stored (they were overwritten by the mirror of the block's earlier columns; rows >= j of
  // column j are still the prior's).
  detail::for_column_blocks<N, 4>([&]<int J0, int Width>() {
    constexpr int R = N - J0;  // rows J0..N−1 of the block's columns
    for (int j = J0; j < J0 + Width; ++j) {
      Eigen::Matrix<double, R, 1> c = P.col(j).template tail<R>();
      for (int m = 0; m < M; ++m) c -= K.col(m).template tail<R>() * PHt(j, m);
      for (int m = 0; m < M; ++m) c += W.col(m).template tail<R>() * K(j, m);
      for (int i = j; i < N; ++i) P(i, j) = P(j, i) = c[i - J0];
    }
  });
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
