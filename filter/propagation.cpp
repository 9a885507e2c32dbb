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
  propagate_structured<L::kNav, L::kSize>(P, Phi_top, scratch);
  P.diagonal() += q;
  P.template topRows<L::kNav>() += 0.5 * AQ_top;
  P.template leftCols<L::kNav>() += 0.5 * AQ_top.transpose();
  P.template topLeftCorner<L::kNav, L::kNav>() += AQA / 3.0;
}

template <class L>
void ErrorStepT<L>::propagate(Vector& x) const {
  const Eigen::Matrix<double, L::kNav, 1> top = Phi_top * x;
  x.template head<L::kNav>() = top;
}

template <class L>
void ErrorStepBuilderT<L>::build(const models::earth::Local& e, const Eigen::Vector3d& v_n, double t, ErrorStepT<L>& s,
                                 double k1, double k2) {
  NavRowsT<L> A;
  assemble(slow_blocks(e, v_n, k1, k2), rot_, elapsed_, A);  // A = ∫ F dt over the step
  // Φ = I + A + A²/2; A's calibration rows are zero, so (A²)_top = A_nn A_top
  s.Phi_top = A;
  s.Phi_top.noalias() += 0.5 * A.template leftCols<L::kNav>() * A;
  s.Phi_top.template leftCols<L::kNav>().diagonal().array() += 1.0;
  s.q = q_c_ * elapsed_;
  s.AQ_top.noalias() = A * s.q.asDiagonal();
  s.AQA.noalias() = s.AQ_top * A.transpose();
  s.t = t;
  s.dt = elapsed_;
  rot_.set_zero();
  elapsed_ = 0.0;
}

template struct ErrorStepT<PaperLayout>;
template struct ErrorStepT<FullLayout>;
template struct ErrorStepT<FullGyroScaleLayout>;
template class ErrorStepBuilderT<PaperLayout>;
template class ErrorStepBuilderT<FullLayout>;
template class ErrorStepBuilderT<FullGyroScaleLayout>;

}  // namespace rins::filter
