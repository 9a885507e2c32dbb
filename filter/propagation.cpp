#include "filter/propagation.hpp"

#include <type_traits>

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

namespace {
// The fixed-size products of build(), as sums of whole fixed-size columns (the form of
// propagate_structured in ekf.hpp: at these sizes Eigen's lazy products of blocks go entry by entry).
// out.col(j) += Σ_k x.col(k) y(k, j)
template <class Out, class X, class Y>
void add_product(Out&& out, const X& x, const Y& y) {
  using Column = Eigen::Matrix<double, X::RowsAtCompileTime, 1>;
  static_assert(int(X::ColsAtCompileTime) == int(Y::RowsAtCompileTime) && int(Y::ColsAtCompileTime) == int(std::remove_cvref_t<Out>::ColsAtCompileTime));
  for (int j = 0; j < Y::ColsAtCompileTime; ++j) {
    Column c = out.col(j);
    for (int k = 0; k < X::ColsAtCompileTime; ++k) c += x.col(k) * y(k, j);
    out.col(j) = c;
  }
}
}  // namespace

template <class L>
void ErrorStepBuilderT<L>::build(const models::earth::Local& e, const Eigen::Vector3d& v_n, double t, ErrorStepT<L>& s,
                                 double k1, double k2) {
  constexpr int Nn = L::kNav, Nc = L::kCal;
  // the attitude and velocity rows are rows 0..5 (common_head), used as one 6-row block below
  static_assert(L::att.idx == 0 && L::vel.idx == 3);
  NavRowsT<L> A;
  assemble(slow_blocks(e, v_n, k1, k2), rot_, elapsed_, A);  // A = ∫ F dt over the step
  // The structure of A used below: its calibration rows are zero, and on the calibration columns
  // only the attitude rows (rot_.cal's top: gyro-side states) and the velocity rows (its bottom:
  // accelerometer-side states) are not (error_model.hpp, assemble); the position rows are zero there.
  const auto A_nn = A.template leftCols<Nn>();
  const auto GV = A.template block<6, Nc>(0, Nn);  // the attitude and velocity rows on the calibration columns
  // Φ = I + A + A²/2 with (A²)_top = A_nn A_top = [A_nn A_nn, A_nn,att G + A_nn,vel V]
  Eigen::Matrix<double, Nn, L::kSize> A2 = Eigen::Matrix<double, Nn, L::kSize>::Zero();
  add_product(A2.template leftCols<Nn>(), A_nn, A_nn);
  add_product(A2.template rightCols<Nc>(), A_nn.template leftCols<6>(), GV);
  s.Phi_top = A + 0.5 * A2;
  s.Phi_top.template leftCols<Nn>().diagonal().array() += 1.0;
  s.q = q_c_ * elapsed_;
  s.AQ_top = A * s.q.asDiagonal();
  // A diag(q) Aᵀ = A_nn diag(q_n) A_nnᵀ + [G; V; 0] diag(q_c) [G; V; 0]ᵀ
  s.AQA.setZero();
  add_product(s.AQA, s.AQ_top.template leftCols<Nn>(), A_nn.transpose());
  add_product(s.AQA.template topLeftCorner<6, 6>(), s.AQ_top.template block<6, Nc>(0, Nn), GV.transpose());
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
