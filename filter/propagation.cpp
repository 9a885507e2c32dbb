#include "filter/propagation.hpp"

#include "filter/ekf.hpp"

namespace rins::filter {

template <class L>
typename ErrorStepT<L>::Matrix ErrorStepT<L>::Qd() const {
  Matrix Q = q.asDiagonal();
  Q.template topRows<L::kNav>() += 0.5 * AQ_top;
  Q.template leftCols<L::kNav>() += 0.5 * AQ_top.transpose();
  Q.template topLeftCorner<L::kNav, L::kNav>() += AQA / 3.0;
  return Q;
}

template <class L>
void ErrorStepT<L>::propagate(Matrix& P, NavRowsT<L>& scratch) const {
  constexpr int Nn = L::kNav, Nc = L::kCal;
  propagate_structured<Nn, L::kSize>(P, Phi_top, scratch);
  // + Qd, each block in a form that keeps P exactly symmetric
  P.diagonal() += q;
  const auto AQ_nn = AQ_top.template leftCols<Nn>();
  P.template topLeftCorner<Nn, Nn>() += 0.5 * (AQ_nn + AQ_nn.transpose()) + (AQA + AQA.transpose()) / 6.0;
  P.template topRightCorner<Nn, Nc>() += 0.5 * AQ_top.template rightCols<Nc>();
  P.template bottomLeftCorner<Nc, Nn>() += 0.5 * AQ_top.template rightCols<Nc>().transpose();
}

template <class L>
void ErrorStepT<L>::propagate(Vector& x) const {
  const Eigen::Matrix<double, L::kNav, 1> top = Phi_top * x;
  x.template head<L::kNav>() = top;
}

template <class L>
void ErrorStepBuilderT<L>::build(const models::earth::Local& e, const Eigen::Vector3d& v_n, double t, ErrorStepT<L>& s,
                                 double k1, double k2) {
  constexpr int Nn = L::kNav, Nc = L::kCal;
  NavRowsT<L> A;
  assemble(slow_blocks(e, v_n, k1, k2), rot_, elapsed_, A);  // A = ∫ F dt over the step
  // The structure of A used below: its calibration rows are zero, and on the calibration columns
  // only the attitude rows (rot_.cal's top: gyro-side states) and the velocity rows (its bottom:
  // accelerometer-side states) are not (error_model.hpp, assemble); the position rows are zero there.
  const auto A_nn = A.template leftCols<Nn>();
  const auto G = A.template block<3, Nc>(L::att.idx, Nn);  // the attitude rows on the calibration columns
  const auto V = A.template block<3, Nc>(L::vel.idx, Nn);  // the velocity rows on the calibration columns
  // Φ = I + A + A²/2 with (A²)_top = A_nn A_top = [A_nn A_nn, A_nn,att G + A_nn,vel V]
  s.Phi_top = A;
  s.Phi_top.template leftCols<Nn>().noalias() += 0.5 * A_nn.lazyProduct(A_nn);
  s.Phi_top.template rightCols<Nc>().noalias() +=
      0.5 * (A_nn.template middleCols<3>(L::att.idx).lazyProduct(G) + A_nn.template middleCols<3>(L::vel.idx).lazyProduct(V));
  s.Phi_top.template leftCols<Nn>().diagonal().array() += 1.0;
  s.q = q_c_ * elapsed_;
  s.AQ_top = A * s.q.asDiagonal();
  // A diag(q) Aᵀ = A_nn diag(q_n) A_nnᵀ + [G; V; 0] diag(q_c) [G; V; 0]ᵀ
  const auto AQ_nn = s.AQ_top.template leftCols<Nn>();
  const auto GQ = s.AQ_top.template block<3, Nc>(L::att.idx, Nn);
  const auto VQ = s.AQ_top.template block<3, Nc>(L::vel.idx, Nn);
  s.AQA.noalias() = AQ_nn.lazyProduct(A_nn.transpose());
  blk<L::att, L::att>(s.AQA).noalias() += GQ.lazyProduct(G.transpose());
  blk<L::att, L::vel>(s.AQA).noalias() += GQ.lazyProduct(V.transpose());
  blk<L::vel, L::att>(s.AQA).noalias() += VQ.lazyProduct(G.transpose());
  blk<L::vel, L::vel>(s.AQA).noalias() += VQ.lazyProduct(V.transpose());
  s.t = t;
  s.dt = elapsed_;
  rot_.set_zero();
  elapsed_ = 0.0;
}

template struct ErrorStepT<PaperLayout>;
template struct ErrorStepT<FullLayout>;
template struct ErrorStepT<FullGyroScaleLayout>;
template struct ErrorStepT<FullScaleLayout>;
template class ErrorStepBuilderT<PaperLayout>;
template class ErrorStepBuilderT<FullLayout>;
template class ErrorStepBuilderT<FullGyroScaleLayout>;
template class ErrorStepBuilderT<FullScaleLayout>;

}  // namespace rins::filter
