#include "filter/offline/smoother.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/Sparse>

#include <chrono>
#include <cstdio>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "filter/ekf.hpp"

namespace rins::filter {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The open-loop configuration of a recording.
FilterConfig open_loop(const FilterConfig& cfg_in) {
  FilterConfig cfg = cfg_in;
  cfg.feedback = false;       // open loop: one fixed nominal trajectory, a linear model about it
  cfg.known_position = false;
  cfg.damp_vertical = true;   // keeps the open-loop nominal within the linear regime
  return cfg;
}

/// Records the filter's linear model as it runs.
template <class L>
class Recorder final : public StepObserverT<L> {
 public:
  explicit Recorder(LinearRunT<L>& run) : run_(run) {}
  void on_step(const ErrorStepT<L>& step) override { run_.steps.push_back(step); }
  void on_zupt(double, const Eigen::Vector3d& z, double sigma, bool accepted) override {
    if (!accepted) {
      ++run_.rejected_zupts;
      return;
    }
    run_.zupts.push_back({run_.steps.size() - 1, z, sigma});
  }

 private:
  LinearRunT<L>& run_;
};

/// Navigates the run open loop with `observer` attached.
template <class L>
void replay_open_loop(const FilterConfig& cfg, const RunStart& start, const SampleReplay& replay,
                      StepObserverT<L>& observer) {
  CalibrationFilterT<L> f(open_loop(cfg), start.state, start.first, start.calibration, start.site);
  f.set_observer(&observer);
  replay([&](const models::ImuSample& s) { push_or_throw(f, s); });
}

/// The per-epoch unknowns y (navigation and biases) and the constants c of layout L.
template <class L>
struct Split {
  static constexpr int kY = L::accel_bias.end();  // navigation + gyro/accel bias
  static constexpr int kB = kY - L::kNav;         // the bias states
  static constexpr int kC = L::kSize - kY;        // shared constants: every calibration block after the biases
  static_assert(L::gyro_bias.idx == L::kNav && L::accel_bias.idx == L::gyro_bias.end() && kC > 0,
                "the smoothers expect [navigation, biases, constants]");
};

/// Throws unless the constants of step k have no process noise.
template <class L>
void require_constants(const ErrorStepT<L>& st, const char* who) {
  for (int i = Split<L>::kY; i < L::kSize; ++i)
    if (st.q[i] != 0.0)
      throw std::invalid_argument(std::string(who) + ": " + std::string(L::state_names[static_cast<std::size_t>(i)]) +
                                  " has a random walk; the calibration states after the biases (installation "
                                  "angles, lever arms, K_g) must be random constants");
}

}  // namespace

template <class L>
LinearRunT<L> record_run(const FilterConfig& cfg, const RunStart& start, const SampleReplay& replay) {
  LinearRunT<L> run;
  run.P0 = initial_covariance<L>(cfg);
  Recorder<L> rec(run);
  replay_open_loop<L>(cfg, start, replay, rec);
  return run;
}

template <class L>
SmoothedStartT<L> rts_smooth(const LinearRunT<L>& run) {
  using Vector = StateVector<L>;
  using Matrix = StateMatrix<L>;
  const std::size_t K = run.steps.size();
  // forward: P_{k|k} and x_{k|k} (k = 0..K) are kept; the predictions P_{k|k−1}, x_{k|k−1} are
  // recomputed from them in the backward pass by the same arithmetic
  std::vector<Matrix> P_post(K + 1);
  std::vector<Vector> x_post(K + 1);
  Matrix P = run.P0;
  Vector x = run.x0_mean;
  P_post[0] = P;
  x_post[0] = x;
  NavRowsT<L> scratch;
  std::size_t z = 0;
  for (std::size_t k = 0; k < K; ++k) {
    run.steps[k].propagate(P, scratch);
    run.steps[k].propagate(x);
    for (; z < run.zupts.size() && run.zupts[z].after_step == k; ++z) {
      const auto& u = run.zupts[z];
      const Eigen::Vector3d r = u.z - seg<L::vel>(x);
      const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * (u.sigma * u.sigma);
      joseph_update_selector<3, L::kSize>(P, x, L::vel.idx, r, R, 0.0);
    }
    P_post[k + 1] = P;
    x_post[k + 1] = x;
  }
  // backward: C_k = P_{k|k} Φ_{k+1}ᵀ P_{k+1|k}⁻¹
  Vector xs = x_post[K];
  Matrix Ps = P_post[K];
  for (std::size_t k = K; k-- > 0;) {
    const ErrorStepT<L>& st = run.steps[k];
    Matrix P_prior = P_post[k];
    Vector x_prior = x_post[k];
    st.propagate(P_prior, scratch);
    st.propagate(x_prior);
    Matrix PhiT = Matrix::Identity();  // Φᵀ
    PhiT.template leftCols<L::kNav>() = st.Phi_top.transpose();
    const Matrix PPhiT = P_post[k] * PhiT;
    const Matrix C = P_prior.ldlt().solve(PPhiT.transpose()).transpose();
    xs = x_post[k] + C * (xs - x_prior);
    // P_s = P_f + C (P_s' − P_p) Cᵀ in its symmetric, positive form (the RTS "Joseph" form):
    // P_f − C P_p Cᵀ = (I − CΦ) P_f (I − CΦ)ᵀ + C Qd Cᵀ, without the cancelling difference
    const Matrix IKC = Matrix::Identity() - C * PhiT.transpose();
    Ps = IKC * P_post[k] * IKC.transpose() + C * (st.Qd() + Ps) * C.transpose();
    Ps = 0.5 * (Ps + Ps.transpose()).eval();
  }
  return {xs, Ps, x_post[K], P_post[K]};  // at K the smoothed state is the filtered one
}

// ---- fixed-point smoother ----------------------------------------------------------------

namespace {

/// The forward filter of the recorded model with its state augmented by y_0: a = (x_k, y_0),
/// Φ_a = diag(Φ_k, I), Qd_a = diag(Qd_k, 0); each ZUPT a Joseph update of a. The constants are
/// the same in x_0 and x_k, so y_0 and x_k's constants make up the smoothed x_0.
template <class L>
class FixedPointRecursion {
  using Sp = Split<L>;
  static constexpr int kN = L::kSize, kM = kN + Sp::kY;
  using MatA = Eigen::Matrix<double, kM, kM>;
  using VecA = Eigen::Matrix<double, kM, 1>;

 public:
  FixedPointRecursion(const StateMatrix<L>& P0, const StateVector<L>& x0_mean) {
    P_.setZero();
    P_.template topLeftCorner<kN, kN>() = P0;
    P_.template topRightCorner<kN, Sp::kY>() = P0.template leftCols<Sp::kY>();
    P_.template bottomLeftCorner<Sp::kY, kN>() = P0.template topRows<Sp::kY>();
    P_.template bottomRightCorner<Sp::kY, Sp::kY>() = P0.template topLeftCorner<Sp::kY, Sp::kY>();
    x_.template head<kN>() = x0_mean;
    x_.template tail<Sp::kY>() = x0_mean.template head<Sp::kY>();
    Phi_.setZero();
  }

  void step(const ErrorStepT<L>& st) {
    require_constants(st, "fixed-point smoother");
    Phi_.template leftCols<kN>() = st.Phi_top;
    propagate_structured<L::kNav, kM>(P_, Phi_, scratch_);
    P_.template topLeftCorner<kN, kN>().diagonal() += st.q;
    P_.template topLeftCorner<L::kNav, kN>() += 0.5 * st.AQ_top;
    P_.template topLeftCorner<kN, L::kNav>() += 0.5 * st.AQ_top.transpose();
    P_.template topLeftCorner<L::kNav, L::kNav>() += st.AQA / 3.0;
    const Eigen::Matrix<double, L::kNav, 1> top = st.Phi_top * x_.template head<kN>();
    x_.template head<L::kNav>() = top;
  }

  void zupt(const Eigen::Vector3d& z, double sigma) {
    const Eigen::Vector3d r = z - x_.template segment<3>(L::vel.idx);
    const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * (sigma * sigma);
    joseph_update_selector<3, kM>(P_, x_, L::vel.idx, r, R, 0.0);
  }

  SmoothedStartT<L> result() const {
    SmoothedStartT<L> out;
    constexpr int kY = Sp::kY, kC = Sp::kC;
    out.x0.template head<kY>() = x_.template tail<kY>();
    out.x0.template tail<kC>() = x_.template segment<kC>(kY);
    out.P0.template topLeftCorner<kY, kY>() = P_.template bottomRightCorner<kY, kY>();
    out.P0.template topRightCorner<kY, kC>() = P_.template block<kY, kC>(kN, kY);
    out.P0.template bottomLeftCorner<kC, kY>() = P_.template block<kC, kY>(kY, kN);
    out.P0.template bottomRightCorner<kC, kC>() = P_.template block<kC, kC>(kY, kY);
    out.xK = x_.template head<kN>();
    out.PK = P_.template topLeftCorner<kN, kN>();
    return out;
  }

 private:
  MatA P_;
  VecA x_;
  Eigen::Matrix<double, L::kNav, kM> Phi_, scratch_;
};

/// Runs the recursion while the filter records.
template <class L>
class FixedPointObserver final : public StepObserverT<L> {
 public:
  explicit FixedPointObserver(FixedPointRecursion<L>& f) : f_(f) {}
  void on_step(const ErrorStepT<L>& step) override {
    f_.step(step);
    ++steps;
    t_end = step.t;
  }
  void on_zupt(double, const Eigen::Vector3d& z, double sigma, bool accepted) override {
    if (!accepted) return;
    f_.zupt(z, sigma);
    ++zupts;
  }
  std::size_t steps = 0, zupts = 0;
  double t_end = 0.0;

 private:
  FixedPointRecursion<L>& f_;
};

}  // namespace

template <class L>
SmoothedStartT<L> fixed_point_smooth(const LinearRunT<L>& run) {
  FixedPointRecursion<L> f(run.P0, run.x0_mean);
  std::size_t z = 0;
  for (std::size_t k = 0; k < run.steps.size(); ++k) {
    f.step(run.steps[k]);
    for (; z < run.zupts.size() && run.zupts[z].after_step == k; ++z) f.zupt(run.zupts[z].z, run.zupts[z].sigma);
  }
  return f.result();
}

// ---- batch smoother ----------------------------------------------------------------------

namespace {
using SpMat = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

/// b − J x for J stored as its lower triangle, accumulated in long double.
Eigen::VectorXd residual_extended(const SpMat& J, const Eigen::VectorXd& b, const Eigen::VectorXd& x) {
  std::vector<long double> r(static_cast<std::size_t>(b.size()));
  for (Eigen::Index i = 0; i < b.size(); ++i) r[static_cast<std::size_t>(i)] = b[i];
  for (Eigen::Index j = 0; j < J.outerSize(); ++j)
    for (SpMat::InnerIterator it(J, j); it; ++it) {
      const Eigen::Index i = it.row();
      const long double v = it.value();
      r[static_cast<std::size_t>(i)] -= v * static_cast<long double>(x[j]);
      if (i != j) r[static_cast<std::size_t>(j)] -= v * static_cast<long double>(x[i]);
    }
  Eigen::VectorXd out(b.size());
  for (Eigen::Index i = 0; i < b.size(); ++i) out[i] = static_cast<double>(r[static_cast<std::size_t>(i)]);
  return out;
}

/// The normal equations J x̃ = b of a run (J: its lower triangle). The unknowns [y_0 … y_K, c]
/// are scaled by the prior σ (x = D x̃), so that J is well conditioned.
template <class L>
struct NormalEquations {
  std::size_t K = 0;           // steps
  Eigen::Index n = 0, c0 = 0;  // unknowns; the first of c
  StateVector<L> D;
  SpMat J;
  Eigen::VectorXd b;
};

/// The batch smoother's blocks of layout L.
template <class L>
struct Batch : Split<L> {
  using Sp = Split<L>;
  static constexpr int kY = Sp::kY, kB = Sp::kB, kC = Sp::kC;
  using MatY = Eigen::Matrix<double, kY, kY>;
  using MatYC = Eigen::Matrix<double, kY, kC>;
  using MatCY = Eigen::Matrix<double, kC, kY>;
  using MatC = Eigen::Matrix<double, kC, kC>;

  /// J's pattern, written straight into compressed columns of `J` (it is known). The columns of epoch k
  /// hold, below the diagonal, the rest of y_k's diagonal block, the block of y_{k+1} (the step
  /// k → k+1) and the rows of c; dense blocks, explicit zeros kept, so that the pattern — and
  /// CHOLMOD's analysis — is the same for every linearization of a run.
  static void block_pattern(SpMat& J, std::size_t K, Eigen::Index n) {
    const Eigen::Index c0 = n - kC;
    constexpr Eigen::Index kDiag = kY * (kY + 1) / 2;
    constexpr Eigen::Index kEpoch = kDiag + kY * kY + kY * kC, kLast = kDiag + kY * kC;
    const Eigen::Index nnz = static_cast<Eigen::Index>(K) * kEpoch + kLast + kC * (kC + 1) / 2;
    if (nnz > std::numeric_limits<int>::max())
      throw std::runtime_error("batch smoother: " + std::to_string(nnz) +
                               " non-zeros exceed the 32-bit index range of the solver; split the run");
    J.resize(n, n);  // in place: Eigen's sparse matrices have no move
    J.resizeNonZeros(nnz);
    int* outer = J.outerIndexPtr();
    int* inner = J.innerIndexPtr();
    Eigen::Index o = 0;
    for (std::size_t k = 0; k <= K; ++k)
      for (int jj = 0; jj < kY; ++jj) {
        const Eigen::Index j = static_cast<Eigen::Index>(k) * kY + jj;
        outer[j] = static_cast<int>(o);
        for (Eigen::Index i = j; i < static_cast<Eigen::Index>(k + 1) * kY; ++i) inner[o++] = static_cast<int>(i);
        if (k < K)
          for (int i = 0; i < kY; ++i) inner[o++] = static_cast<int>((k + 1) * kY + i);
        for (int i = 0; i < kC; ++i) inner[o++] = static_cast<int>(c0 + i);
      }
    for (int jj = 0; jj < kC; ++jj) {
      outer[c0 + jj] = static_cast<int>(o);
      for (int i = jj; i < kC; ++i) inner[o++] = static_cast<int>(c0 + i);
    }
    outer[n] = static_cast<int>(o);
  }

  /// The values of epoch k's columns: diagonal block Dk, the block below it (rows y_{k+1}; none at
  /// the last epoch), the c rows.
  static void write_epoch(SpMat& J, std::size_t k, const MatY& Dk, const MatY* below, const MatCY& Ck) {
    double* v = J.valuePtr() + J.outerIndexPtr()[static_cast<Eigen::Index>(k) * kY];
    for (int jj = 0; jj < kY; ++jj) {
      for (int i = jj; i < kY; ++i) *v++ = Dk(i, jj);
      if (below != nullptr)
        for (int i = 0; i < kY; ++i) *v++ = (*below)(i, jj);
      for (int i = 0; i < kC; ++i) *v++ = Ck(i, jj);
    }
  }

  /// The values of the last columns, those of c.
  static void write_constants(SpMat& J, Eigen::Index c0, const MatC& Jcc) {
    double* v = J.valuePtr() + J.outerIndexPtr()[c0];
    for (int jj = 0; jj < kC; ++jj)
      for (int i = jj; i < kC; ++i) *v++ = Jcc(i, jj);
  }

  /// W = Q⁻¹ of step k's process noise on y; the constants must have none.
  static MatY step_weight(const ErrorStepT<L>& st, std::size_t k) {
    require_constants(st, "batch smoother");
    const StateMatrix<L> Qd = st.Qd();
    const MatY Q = Qd.template topLeftCorner<kY, kY>();
    const Eigen::LDLT<MatY> ldlt(Q);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || (ldlt.vectorD().array() <= 0.0).any())
      throw std::invalid_argument("batch smoother: the process noise of step " + std::to_string(k) +
                                  " is singular (every navigation and bias state needs noise)");
    return ldlt.solve(MatY::Identity());
  }

  /// The prior on (y_0, c), the steps and the ZUPTs of a run as normal equations.
  static NormalEquations<L> assemble(const LinearRunT<L>& run) {
    NormalEquations<L> eq;
    eq.K = run.steps.size();
    eq.n = static_cast<Eigen::Index>((eq.K + 1) * kY + kC);
    eq.c0 = eq.n - kC;
    eq.D = run.P0.diagonal().cwiseSqrt();
    block_pattern(eq.J, eq.K, eq.n);
    const Eigen::Matrix<double, kY, 1> Dy = eq.D.template head<kY>();
    const Eigen::Matrix<double, kC, 1> Dc = eq.D.template tail<kC>();
    eq.b = Eigen::VectorXd::Zero(eq.n);
    MatC Jcc = MatC::Identity();
    // prior on (y_0, c): P0 is diagonal (initial_covariance), so in scaled units it is N(x̃0_mean, I)
    MatY D_cur = MatY::Identity();
    MatCY C_cur = MatCY::Zero();
    eq.b.template head<kY>() += run.x0_mean.template head<kY>().cwiseQuotient(Dy);
    eq.b.template tail<kC>() += run.x0_mean.template tail<kC>().cwiseQuotient(Dc);
    std::size_t z = 0;
    for (std::size_t k = 0; k < eq.K; ++k) {
      const ErrorStepT<L>& st = run.steps[k];
      const MatY W = step_weight(st, k);
      MatY Phi_yy = MatY::Identity();
      Phi_yy.template topRows<L::kNav>() = st.Phi_top.template leftCols<kY>();
      MatYC Phi_yc = MatYC::Zero();
      Phi_yc.template topRows<L::kNav>() = st.Phi_top.template rightCols<kC>();
      // scaled: y = Dy ỹ, c = Dc c̃ → residual e = Dy ỹ_{k+1} − Φ_yy Dy ỹ_k − Φ_yc Dc c̃
      const MatY A = Phi_yy * Dy.asDiagonal();       // on ỹ_k
      const MatYC B = Phi_yc * Dc.asDiagonal();      // on c̃
      const MatY I = Dy.asDiagonal();                // on ỹ_{k+1}
      const MatY WI = W * I, WA = W * A;
      const MatYC WB = W * B;
      D_cur += A.transpose() * WA;
      C_cur += B.transpose() * WA;
      const MatY below = -I * WA;
      write_epoch(eq.J, k, D_cur, &below, C_cur);
      Jcc += B.transpose() * WB;
      D_cur = I * WI;
      C_cur = -B.transpose() * WI;
      const Eigen::Index q = static_cast<Eigen::Index>(k + 1) * kY;
      for (; z < run.zupts.size() && run.zupts[z].after_step == k; ++z) {
        const auto& u = run.zupts[z];
        const Eigen::Vector3d dv = Dy.template segment<3>(L::vel.idx);
        const Eigen::Matrix3d Hs = dv.asDiagonal();
        D_cur.template block<3, 3>(L::vel.idx, L::vel.idx) += Hs * Hs / (u.sigma * u.sigma);
        eq.b.template segment<3>(q + L::vel.idx) += Hs * u.z / (u.sigma * u.sigma);
      }
    }
    write_epoch(eq.J, eq.K, D_cur, nullptr, C_cur);
    write_constants(eq.J, eq.c0, Jcc);
    return eq;
  }

  /// x̃ from the factor of J, with iterative refinement: the random-walk chains make J
  /// ill-conditioned (cond grows with the square of the number of epochs).
  template <class S>
  static Eigen::VectorXd solve_refined(S& s, const NormalEquations<L>& eq) {
    Eigen::VectorXd xt = s.solve(eq.b);
    for (int r = 0; r < 3; ++r) xt += s.solve(residual_extended(eq.J, eq.b, xt));
    return xt;
  }

  /// Covariance of the calibration states at t_0 (P0c) and at t_K (PKc), scaled: columns of J⁻¹ at
  /// the bias states of y_0 and y_K and at c.
  template <class S>
  static void calibration_covariances(S& s, const NormalEquations<L>& eq, CalMatrixT<L>& P0c, CalMatrixT<L>& PKc) {
    const Eigen::Index b0 = L::kNav, bK = static_cast<Eigen::Index>(eq.K) * kY + L::kNav;
    // the columns of J⁻¹ from `first`, at the rows of the bias states of y_0, of y_K and of c
    // (only those rows are kept: at 24 h a full column block is 0.6 GB)
    constexpr int kRows = 2 * kB + kC;
    const auto columns = [&](Eigen::Index first, int count) {
      Eigen::MatrixXd E = Eigen::MatrixXd::Zero(eq.n, count);
      for (int i = 0; i < count; ++i) E(first + i, i) = 1.0;
      E = s.solve(E);
      Eigen::MatrixXd out(kRows, count);
      out << E.middleRows(b0, kB), E.middleRows(bK, kB), E.bottomRows(kC);
      return out;
    };
    const auto at_epoch = [](const Eigen::MatrixXd& X, int epoch) {  // the bias rows of epoch 0 or K, and c
      Eigen::MatrixXd out(L::kCal, X.cols());
      out << X.middleRows(kB * epoch, kB), X.bottomRows(kC);
      return out;
    };
    const Eigen::MatrixXd X0 = columns(b0, kB), XK = columns(bK, kB), Xc = columns(eq.c0, kC);
    P0c << at_epoch(X0, 0), at_epoch(Xc, 0);
    PKc << at_epoch(XK, 1), at_epoch(Xc, 1);
  }

  /// The smoothed start and end in the states' units.
  static SmoothedStartT<L> unscaled(const NormalEquations<L>& eq, const Eigen::VectorXd& xt, const CalMatrixT<L>& P0c,
                                    const CalMatrixT<L>& PKc) {
    const Eigen::Matrix<double, kY, 1> Dy = eq.D.template head<kY>();
    const Eigen::Matrix<double, kC, 1> Dc = eq.D.template tail<kC>();
    SmoothedStartT<L> out;
    out.x0.template head<kY>() = Dy.cwiseProduct(xt.head<kY>());
    out.x0.template tail<kC>() = Dc.cwiseProduct(xt.tail<kC>());
    out.xK.template head<kY>() = Dy.cwiseProduct(xt.segment<kY>(static_cast<Eigen::Index>(eq.K) * kY));
    out.xK.template tail<kC>() = out.x0.template tail<kC>();
    const CalibrationVectorT<L> Dcal = eq.D.template tail<L::kCal>();
    out.P0.template bottomRightCorner<L::kCal, L::kCal>() = Dcal.asDiagonal() * P0c * Dcal.asDiagonal();
    out.PK.template bottomRightCorner<L::kCal, L::kCal>() = Dcal.asDiagonal() * PKc * Dcal.asDiagonal();
    return out;
  }
};

}  // namespace

template <class L>
struct BatchSmootherT<L>::Impl {
  Method method;
  Eigen::CholmodSupernodalLLT<SpMat, Eigen::Lower> supernodal;
  Eigen::CholmodSimplicialLLT<SpMat, Eigen::Lower> simplicial;
  bool analysed = false;
  Eigen::Index n = 0, nnz = 0;

  template <class S>
  void configure(S& s) {
    // c is ordered last on purpose: the natural order of a block-tridiagonal band with an arrow
    // head has no fill outside the band and the last block rows
    s.cholmod().nmethods = 1;
    s.cholmod().method[0].ordering = CHOLMOD_NATURAL;
    s.cholmod().postorder = 0;
  }

  /// Factorizes J, analysing its pattern first unless it is the one analysed last.
  template <class S>
  void factorize(S& s, const SpMat& J, Stats& stats) {
    auto t0 = std::chrono::steady_clock::now();
    stats.analysed_now = !analysed || n != J.rows() || nnz != J.nonZeros();
    if (stats.analysed_now) {
      s.analyzePattern(J);
      analysed = true;
      n = J.rows();
      nnz = J.nonZeros();
    }
    stats.analyse_s = stats.analysed_now ? seconds_since(t0) : 0.0;
    t0 = std::chrono::steady_clock::now();
    s.factorize(J);
    if (s.info() != Eigen::Success) throw std::runtime_error("batch smoother: CHOLMOD factorization failed");
    stats.factorize_s = seconds_since(t0);
    stats.nnz_factor = s.cholmod().lnz;
  }
};

template <class L>
BatchSmootherT<L>::BatchSmootherT(Method method) : impl_(std::make_unique<Impl>()) {
  impl_->method = method;
  impl_->configure(impl_->supernodal);
  impl_->configure(impl_->simplicial);
  impl_->supernodal.cholmod().supernodal = CHOLMOD_SUPERNODAL;
  impl_->simplicial.cholmod().supernodal = CHOLMOD_SIMPLICIAL;
}
template <class L>
BatchSmootherT<L>::~BatchSmootherT() = default;

template <class L>
SmoothedStartT<L> BatchSmootherT<L>::solve(const LinearRunT<L>& run) {
  using B = Batch<L>;
  const auto t_start = std::chrono::steady_clock::now();
  const NormalEquations<L> eq = B::assemble(run);
  stats_.assemble_s = seconds_since(t_start);
  stats_.unknowns = static_cast<std::size_t>(eq.n);
  stats_.nnz_matrix = static_cast<std::size_t>(eq.J.nonZeros());
  const auto run_solver = [&](auto& s) {
    impl_->factorize(s, eq.J, stats_);
    const auto t0 = std::chrono::steady_clock::now();
    const Eigen::VectorXd xt = B::solve_refined(s, eq);
    CalMatrixT<L> P0c, PKc;
    B::calibration_covariances(s, eq, P0c, PKc);
    stats_.solve_s = seconds_since(t0);
    return B::unscaled(eq, xt, P0c, PKc);
  };
  return impl_->method == Method::Supernodal ? run_solver(impl_->supernodal) : run_solver(impl_->simplicial);
}

template <class L>
IteratedSmoothing iterated_smooth(const FilterConfig& cfg, RunStart start, const SampleReplay& replay,
                                  int max_iterations, SmootherKind kind, BatchMethod method) {
  using Vector = StateVector<L>;
  if (max_iterations < 1) throw std::invalid_argument("iterated smoothing needs at least one iteration");
  if (cfg.layout != L::kind) throw std::invalid_argument("iterated smoothing: filter.layout is not the layout asked for");
  IteratedSmoothing out;
  out.layout = L::kind;
  BatchSmootherT<L> batch(method);
  const Vector scale = initial_covariance<L>(cfg).diagonal().cwiseSqrt();
  Vector applied = Vector::Zero();  // corrections so far: the prior mean of x_0 is −applied
  for (int it = 0; it < max_iterations; ++it) {
    SmoothedStartT<L> s;
    if (kind == SmootherKind::FixedPoint) {
      FixedPointRecursion<L> f(initial_covariance<L>(cfg), -applied);
      FixedPointObserver<L> obs(f);
      replay_open_loop<L>(cfg, start, replay, obs);
      s = f.result();
      out.t_end = obs.steps == 0 ? start.state.t : obs.t_end;
      out.steps = obs.steps;
      out.zupts = obs.zupts;
    } else {
      LinearRunT<L> run = record_run<L>(cfg, start, replay);
      run.x0_mean = -applied;
      s = kind == SmootherKind::Rts ? rts_smooth(run) : batch.solve(run);
      if (kind == SmootherKind::Batch) out.solver_stats.push_back(batch.stats());
      out.t_end = run.steps.empty() ? start.state.t : run.steps.back().t;
      out.steps = run.steps.size();
      out.zupts = run.zupts.size();
    }
    // at the last epoch: the linearization's compensation corrected by the smoothed state there
    out.calibration_end = start.calibration;
    nav::NavState unused = start.state;
    Vector xK = Vector::Zero();
    xK.template tail<L::kCal>() = s.xK.template tail<L::kCal>();
    apply_correction<L>(xK, unused, out.calibration_end);
    out.cal_covariance_end = s.PK.template bottomRightCorner<L::kCal, L::kCal>();
    out.sigma_end = s.PK.diagonal().cwiseMax(0.0).cwiseSqrt();

    apply_correction<L>(s.x0, start.state, start.calibration);
    applied += s.x0;
    out.correction_norms.push_back(s.x0.cwiseQuotient(scale).norm());
    out.iterations = it + 1;
    out.cal_covariance = s.P0.template bottomRightCorner<L::kCal, L::kCal>();
    out.sigma = s.P0.diagonal().cwiseMax(0.0).cwiseSqrt();
    if (out.correction_norms.back() < 1e-4) break;  // re-linearization no longer moves the solution
  }
  out.calibration = start.calibration;
  out.initial = start.state;
  return out;
}

IteratedSmoothing iterated_smooth(const FilterConfig& cfg, RunStart start, const SampleReplay& replay,
                                  int max_iterations, SmootherKind kind, BatchMethod method) {
  return with_layout(cfg.layout, [&]<class L>(L) {
    return iterated_smooth<L>(cfg, std::move(start), replay, max_iterations, kind, method);
  });
}

#define RINS_SMOOTHER_LAYOUT(Lay)                                                                               \
  template LinearRunT<Lay> record_run<Lay>(const FilterConfig&, const RunStart&, const SampleReplay&);         \
  template SmoothedStartT<Lay> rts_smooth<Lay>(const LinearRunT<Lay>&);                                       \
  template SmoothedStartT<Lay> fixed_point_smooth<Lay>(const LinearRunT<Lay>&);                               \
  template class BatchSmootherT<Lay>;                                                                          \
  template IteratedSmoothing iterated_smooth<Lay>(const FilterConfig&, RunStart, const SampleReplay&, int,    \
                                                  SmootherKind, BatchMethod);
RINS_SMOOTHER_LAYOUT(PaperLayout)
RINS_SMOOTHER_LAYOUT(FullLayout)
RINS_SMOOTHER_LAYOUT(FullGyroScaleLayout)
RINS_SMOOTHER_LAYOUT(FullScaleLayout)
#undef RINS_SMOOTHER_LAYOUT

}  // namespace rins::filter
