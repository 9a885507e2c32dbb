// The chi-square quantile behind the NEES/NIS bounds, against tabulated values.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "filter/analysis/consistency.hpp"

namespace rins::filter {
namespace {

TEST(Chi2, RegularizedGammaMatchesClosedForms) {
  for (double x : {0.01, 0.5, 1.0, 3.0, 10.0, 40.0}) {
    EXPECT_NEAR(regularized_gamma_p(1.0, x), 1.0 - std::exp(-x), 1e-14) << x;
    EXPECT_NEAR(regularized_gamma_p(0.5, x), std::erf(std::sqrt(x)), 1e-14) << x;
  }
  EXPECT_EQ(regularized_gamma_p(2.0, 0.0), 0.0);
}

TEST(Chi2, QuantileMatchesTables) {
  struct Row {
    double p, dof, x;
  };
  // Abramowitz & Stegun Table 26.8 / NIST e-Handbook 1.3.6.7.4, to the digits tabulated
  const Row rows[] = {{0.975, 1, 5.0239}, {0.025, 1, 0.00098207}, {0.95, 3, 7.8147},     {0.999, 3, 16.266},
                      {0.05, 10, 3.9403}, {0.95, 10, 18.307},     {0.025, 100, 74.222},  {0.975, 100, 129.561},
                      {0.5, 2, 1.38629},  {0.01, 1000, 898.912},  {0.99, 1000, 1106.969}};
  for (const Row& r : rows) EXPECT_NEAR(chi2_quantile(r.p, r.dof), r.x, 5e-5 * r.x + 5e-8) << r.p << " " << r.dof;
  // inverse of the distribution function to round-off
  for (double dof : {1.0, 3.0, 21.0, 150.0, 1050.0})
    for (double p : {0.001, 0.025, 0.5, 0.975, 0.999})
      EXPECT_NEAR(regularized_gamma_p(0.5 * dof, 0.5 * chi2_quantile(p, dof)), p, 1e-11) << dof << " " << p;
  EXPECT_THROW(chi2_quantile(0.0, 3), std::invalid_argument);
  EXPECT_THROW(chi2_quantile(0.5, -1), std::invalid_argument);
}

TEST(StudentT, IncompleteBetaMatchesClosedForms) {
  for (double x : {0.0, 0.01, 0.3, 0.5, 0.9, 1.0}) {
    EXPECT_NEAR(regularized_beta(1.0, 1.0, x), x, 1e-14) << x;             // uniform
    EXPECT_NEAR(regularized_beta(3.0, 1.0, x), std::pow(x, 3), 1e-14) << x;  // I_x(a, 1) = x^a
    EXPECT_NEAR(regularized_beta(1.0, 2.5, x), 1.0 - std::pow(1.0 - x, 2.5), 1e-14) << x;
  }
  for (double a : {0.5, 2.0, 24.5}) EXPECT_NEAR(regularized_beta(a, a, 0.5), 0.5, 1e-13) << a;  // symmetry
  EXPECT_THROW(regularized_beta(0.0, 1.0, 0.5), std::invalid_argument);
}

TEST(StudentT, QuantileMatchesTables) {
  struct Row {
    double p, nu, t;
  };
  // NIST e-Handbook 1.3.6.7.2 (upper critical values of Student's t), to the digits tabulated
  const Row rows[] = {{0.975, 1, 12.706}, {0.995, 1, 63.657}, {0.975, 2, 4.303},  {0.95, 5, 2.015},
                      {0.975, 10, 2.228}, {0.995, 10, 3.169}, {0.975, 30, 2.042}, {0.995, 50, 2.678},
                      {0.975, 100, 1.984}, {0.9, 7, 1.415}};
  for (const Row& r : rows) EXPECT_NEAR(student_t_quantile(r.p, r.nu), r.t, 6e-4) << r.p << " " << r.nu;
  // ν = 1 is the Cauchy distribution: t = tan(π (p − 1/2)); large ν tends to the normal quantile
  for (double p : {0.6, 0.9, 0.99}) EXPECT_NEAR(student_t_quantile(p, 1.0), std::tan(std::numbers::pi * (p - 0.5)), 1e-9) << p;
  EXPECT_NEAR(student_t_quantile(0.975, 1e7), 1.959964, 1e-5);
  EXPECT_NEAR(student_t_quantile(0.025, 10), -student_t_quantile(0.975, 10), 1e-12);
  EXPECT_THROW(student_t_quantile(1.0, 3), std::invalid_argument);
}

TEST(Chi2, AverageBoundsAreQuantilesOfTheSumOverRuns) {
  const Interval b = average_chi2_bounds(50, 3);
  EXPECT_NEAR(b.lower, chi2_quantile(0.025, 150) / 50, 1e-12);
  EXPECT_NEAR(b.upper, chi2_quantile(0.975, 150) / 50, 1e-12);
  // Wilson–Hilferty agrees to a few 1e-4 at 150 dof
  auto wh = [](double z, double k) { return k * std::pow(1.0 - 2.0 / (9 * k) + z * std::sqrt(2.0 / (9 * k)), 3); };
  EXPECT_NEAR(b.lower * 50, wh(-1.959964, 150), 0.05);
  EXPECT_NEAR(b.upper * 50, wh(1.959964, 150), 0.05);
  std::printf(
      "[measured] 95 %% bounds of the average NEES over 50 runs: 3 dof [%.4f, %.4f], 2 dof [%.4f, %.4f], 21 dof "
      "[%.4f, %.4f]\n",
      b.lower, b.upper, average_chi2_bounds(50, 2).lower, average_chi2_bounds(50, 2).upper,
      average_chi2_bounds(50, 21).lower, average_chi2_bounds(50, 21).upper);
}

}  // namespace
}  // namespace rins::filter
