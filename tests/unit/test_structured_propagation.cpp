// The structured covariance kernels of filter/ekf.hpp and filter/propagation.cpp against the
// textbook dense formulas written out here with full N × N matrices (docs/DESIGN.md §3.2):
//   Φ = I + A + A²/2,  Qd = Q T + (A Q T + Q T Aᵀ)/2 + A Q T Aᵀ/3,  P ← Φ P Φᵀ + Qd,
//   K = P Hᵀ S⁻¹, S = H P Hᵀ + R,  P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ,
// on random F (every layout, random rotating blocks accumulated over several samples) and random
// positive definite P: equal to ~1e-12 relative (rounding), P exactly symmetric afterwards.

#include <gtest/gtest.h>

#include <random>

#include <Eigen/LU>

#include "filter/ekf.hpp"
#include "filter/error_model.hpp"
#include "filter/propagation.hpp"
#include "filter/state_layout.hpp"
#include "models/earth.hpp"
#include "models/imu_model.hpp"
#include "rotation/kinematics.hpp"

namespace rins::test {
namespace {

template <int R, int C>
Eigen::Matrix<double, R, C> random_matrix(std::mt19937& rng, double scale) {
  std::normal_distribution<double> n(0.0, scale);
  Eigen::Matrix<double, R, C> m;
  for (int j = 0; j < C; ++j)
    for (int i = 0; i < R; ++i) m(i, j) = n(rng);
  return m;
}

/// A random covariance with variances spread over many decades, as the filter's P is.
template <int N>
Eigen::Matrix<double, N, N> random_covariance(std::mt19937& rng) {
  const Eigen::Matrix<double, N, N> B = random_matrix<N, N>(rng, 1.0);
  Eigen::Matrix<double, N, 1> scale;
  std::uniform_real_distribution<double> decade(-8.0, 0.0);
  for (int i = 0; i < N; ++i) scale[i] = std::pow(10.0, decade(rng));
  const Eigen::Matrix<double, N, N> P =
      scale.asDiagonal() * (B * B.transpose() + Eigen::Matrix<double, N, N>::Identity()) * scale.asDiagonal();
  return 0.5 * (P + P.transpose());
}

/// max over the entries of |a − ref| relative to the geometric mean of the two variances of the
/// entry, those of `scale` (default: of ref).
template <int N>
double relative_difference(const Eigen::Matrix<double, N, N>& a, const Eigen::Matrix<double, N, N>& ref,
                           const Eigen::Matrix<double, N, N>* scale = nullptr) {
  const Eigen::Matrix<double, N, N>& m = scale ? *scale : ref;
  double worst = 0.0;
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) {
      const double s = std::sqrt(std::abs(m(i, i) * m(j, j)));
      worst = std::max(worst, std::abs(a(i, j) - ref(i, j)) / s);
    }
  return worst;
}

template <int N>
bool exactly_symmetric(const Eigen::Matrix<double, N, N>& P) {
  return (P.array() == P.transpose().array()).all();
}

template <class L>
class StructuredPropagation : public ::testing::Test {};
using Layouts = ::testing::Types<filter::PaperLayout, filter::FullLayout, filter::FullGyroScaleLayout, filter::FullScaleLayout>;
TYPED_TEST_SUITE(StructuredPropagation, Layouts);

TYPED_TEST(StructuredPropagation, StepEqualsDenseTaylorFormulas) {
  using L = TypeParam;
  constexpr int N = L::kSize;
  using Mat = filter::StateMatrix<L>;
  std::mt19937 rng(20261218);
  for (int trial = 0; trial < 20; ++trial) {
    // a continuous noise with every entry non-zero, an error model with random attitude, force,
    // rates and compensation (installation angles, arms, K_g), accumulated over 10 samples
    filter::StateVector<L> q_c = random_matrix<N, 1>(rng, 1e-3).cwiseAbs2();
    filter::ErrorStepBuilderT<L> builder(q_c);
    models::ImuParameters cal;
    cal.install.beta_ax = 1e-3;
    cal.install.alpha_ay = -2e-3;
    cal.install.delta_azy = 5e-4;
    cal.gyro_scale_misalignment = random_matrix<3, 3>(rng, 1e-3);
    for (auto& r : cal.lever_arm) r = random_matrix<3, 1>(rng, 0.02);
    if constexpr (L::kind == filter::LayoutKind::FullScale) cal.accel_scale = Eigen::Vector3d(3e-4, -5e-4, 8e-4);
    const filter::CompensationTerms comp = filter::compensation_terms(cal);
    const double dt = 0.05;
    for (int k = 0; k < 10; ++k) {
      filter::ErrorModelPoint p;
      p.C_s_n = rotation::rotvec_to_quat(random_matrix<3, 1>(rng, 1.0)).toRotationMatrix();
      p.f_s = random_matrix<3, 1>(rng, 5.0);
      p.w_is_s = random_matrix<3, 1>(rng, 0.5);
      p.dw_is_s = random_matrix<3, 1>(rng, 0.5);
      p.compensation = &comp;
      builder.accumulate(p, dt);
    }
    // what the builder integrated, as a dense N × N A = ∫F dt (read before build() resets it)
    const models::earth::Local e = models::earth::local(0.6, 120.0);
    const Eigen::Vector3d v_n = random_matrix<3, 1>(rng, 2.0);
    filter::NavRowsT<L> A_top;
    filter::assemble(filter::slow_blocks(e, v_n, 0.02, 1e-4), builder.snapshot().rotating, builder.elapsed(), A_top);
    Mat A = Mat::Zero();
    A.template topRows<L::kNav>() = A_top;
    const double T = builder.elapsed();

    filter::ErrorStepT<L> step;
    builder.build(e, v_n, 1.0, step, 0.02, 1e-4);

    const Mat I = Mat::Identity();
    const Mat Phi = I + A + 0.5 * A * A;
    const Mat QT = (q_c * T).asDiagonal();
    const Mat Qd = QT + 0.5 * (A * QT + QT * A.transpose()) + A * QT * A.transpose() / 3.0;
    const Mat P0 = random_covariance<N>(rng);
    const Mat expected = Phi * P0 * Phi.transpose() + Qd;

    Mat P = P0;
    filter::NavRowsT<L> scratch;
    step.propagate(P, scratch);
    EXPECT_LT(relative_difference<N>(P, expected), 1e-12) << L::name << " trial " << trial;
    EXPECT_LT(relative_difference<N>(step.Qd(), Qd), 1e-12) << L::name << " trial " << trial;
    EXPECT_TRUE(exactly_symmetric<N>(P)) << L::name << " trial " << trial;
    // Φ itself, the navigation rows (the calibration rows are those of I by construction)
    const double phi_err = (step.Phi_top - Phi.template topRows<L::kNav>()).cwiseAbs().maxCoeff();
    EXPECT_LT(phi_err, 1e-14 * Phi.cwiseAbs().maxCoeff()) << L::name << " trial " << trial;
  }
}

TYPED_TEST(StructuredPropagation, CovarianceStepOnDenseRandomPhiEqualsDenseProduct) {
  using L = TypeParam;
  constexpr int N = L::kSize, Nn = L::kNav;
  using Mat = filter::StateMatrix<L>;
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    // every entry of Φ's navigation rows random (no zero block assumed)
    const Eigen::Matrix<double, Nn, N> Phi_top = random_matrix<Nn, N>(rng, 0.3);
    Mat Phi = Mat::Identity();
    Phi.template topRows<Nn>() = Phi_top;
    const Mat P0 = random_covariance<N>(rng);
    const Mat expected = Phi * P0 * Phi.transpose();
    Mat P = P0;
    Eigen::Matrix<double, Nn, N> scratch;
    filter::propagate_structured<Nn, N>(P, Phi_top, scratch);
    EXPECT_LT(relative_difference<N>(P, expected), 1e-12) << L::name << " trial " << trial;
    EXPECT_TRUE(exactly_symmetric<N>(P));
    // the calibration block is untouched
    EXPECT_TRUE((P.template bottomRightCorner<N - Nn, N - Nn>().array() ==
                 P0.template bottomRightCorner<N - Nn, N - Nn>().array()).all());
  }
}

TYPED_TEST(StructuredPropagation, SelectorUpdateEqualsTextbookJoseph) {
  using L = TypeParam;
  constexpr int N = L::kSize;
  using Mat = filter::StateMatrix<L>;
  using Vec = filter::StateVector<L>;
  std::mt19937 rng(11);
  // R against H P Hᵀ: comparable (the posterior is of the prior's size: compared relative to
  // itself), and a thousand times smaller in σ, as a ZUPT (the posterior of the observed states
  // is then ~1e-6 of the prior; any evaluation, the dense one too, carries a rounding error of
  // order ε times the prior there, so both are compared relative to the prior's scale)
  for (int trial = 0; trial < 40; ++trial) {
    const bool tight = trial % 2 == 1;
    for (const int idx : {L::vel.idx, L::pos.idx}) {
      const Mat P0 = random_covariance<N>(rng);
      const Vec dx0 = random_matrix<N, 1>(rng, 1e-3);
      const Eigen::Vector3d r = random_matrix<3, 1>(rng, 1e-3);
      const Eigen::Vector3d sd_prior = P0.diagonal().template segment<3>(idx).cwiseSqrt();
      std::uniform_real_distribution<double> f(0.5, 2.0);
      const Eigen::Vector3d sd = sd_prior.cwiseProduct(Eigen::Vector3d(f(rng), f(rng), f(rng))) * (tight ? 1e-3 : 1.0);
      const Eigen::Matrix3d R = sd.cwiseAbs2().asDiagonal();
      // the textbook form with H formed
      Eigen::Matrix<double, 3, N> H = Eigen::Matrix<double, 3, N>::Zero();
      H.template middleCols<3>(idx).setIdentity();
      const Eigen::Matrix3d S = H * P0 * H.transpose() + R;
      const Eigen::Matrix<double, N, 3> K = P0 * H.transpose() * S.inverse();
      const Mat IKH = Mat::Identity() - K * H;
      const Mat expected = IKH * P0 * IKH.transpose() + K * R * K.transpose();
      const Vec dx_expected = dx0 + K * r;
      const double nis = r.dot(S.inverse() * r);

      Mat P = P0;
      Vec dx = dx0;
      const filter::UpdateOutcome o = filter::joseph_update_selector<3, N>(P, dx, idx, r, R, 0.0);
      ASSERT_TRUE(o.accepted);
      EXPECT_NEAR(o.nis, nis, 1e-12 * nis);
      EXPECT_NEAR(o.log_det_S, std::log(S.determinant()), 1e-12 * std::abs(std::log(S.determinant())));
      EXPECT_LT(relative_difference<N>(P, expected, tight ? &P0 : nullptr), 1e-12) << L::name << " trial " << trial;
      EXPECT_TRUE(exactly_symmetric<N>(P));
      EXPECT_GT(P.diagonal().minCoeff(), 0.0);
      EXPECT_LT((dx - dx_expected).cwiseAbs().maxCoeff(), 1e-12 * dx_expected.cwiseAbs().maxCoeff());
    }
  }
}

TEST(CheckHealth, FindsEveryNonFiniteEntryAndTheOverflowingSumIsNotOne) {
  Eigen::Matrix<double, 21, 21> P = Eigen::Matrix<double, 21, 21>::Identity();
  EXPECT_TRUE(filter::check_health<21>(P).ok());
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity()}) {
    Eigen::Matrix<double, 21, 21> Q = P;
    Q(3, 17) = bad;
    EXPECT_FALSE(filter::check_health<21>(Q).finite);
  }
  // finite entries whose sum overflows: finite
  Eigen::Matrix<double, 21, 21> big = Eigen::Matrix<double, 21, 21>::Constant(1e307);
  EXPECT_TRUE(filter::check_health<21>(big).finite);
  // +inf and −inf whose sum is NaN, and a lone +inf among huge values: not finite
  big(0, 1) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(filter::check_health<21>(big).finite);
  big(0, 2) = -std::numeric_limits<double>::infinity();
  EXPECT_FALSE(filter::check_health<21>(big).finite);
}

}  // namespace
}  // namespace rins::test
