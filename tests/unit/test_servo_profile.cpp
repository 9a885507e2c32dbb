// rotation/scheme: the servo-like turns (a first-order lag of the rate command and jerk-limited
// S-curves), checked against the lag's ODE integrated numerically (fine RK4), against its closed
// form after one acceleration step, and against the box-filter relations of the S-curve.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "models/units.hpp"
#include "rotation/encoder.hpp"
#include "rotation/scheme.hpp"

namespace rins::rotation {
namespace {

constexpr double kDeg = units::kDegToRad;

// The paper's kind of scheme with a zero dwell between reversing Z turns (so that the lag's tail
// of one turn runs into the next) and a flip about X.
Scheme servo_scheme(TurnShape shape, double jerk_time_s, double tau_s) {
  Scheme s;
  s.name = "servo";
  s.start_dwell_s = 1.0;
  s.segments = {{Axis::Z, 40 * kDeg, 6 * kDeg, 6 * kDeg, 0.0},
                {Axis::Z, -40 * kDeg, 6 * kDeg, 6 * kDeg, 0.3},
                {Axis::X, 180 * kDeg, 30 * kDeg, 30 * kDeg, 0.5},
                {Axis::Z, 10 * kDeg, 30 * kDeg, 10 * kDeg, 2.0}};  // triangular
  s.servo = {shape, jerk_time_s, tau_s};
  return s;
}

double axis_theta(const GimbalState& g, Axis a) { return a == Axis::X ? g.theta_x : g.theta_z; }
double axis_rate(const GimbalState& g, Axis a) { return a == Axis::X ? g.rate_x : g.rate_z; }
double axis_accel(const GimbalState& g, Axis a) { return a == Axis::X ? g.accel_x : g.accel_z; }

// τ ω̇ + ω = ω_cmd, θ̇ = ω, integrated by RK4 with step h from rest at 0 (the command from the
// unlagged profile, which is continuous in rate), compared with the lagged profile every 10 ms.
void check_against_rk4(TurnShape shape, double jerk_time_s) {
  const double tau = 0.010;
  const double T = 30.0;
  const Profile cmd(servo_scheme(shape, jerk_time_s, 0.0), T);
  const Profile lag(servo_scheme(shape, jerk_time_s, tau), T);
  const double h = 5e-5;
  double max_dth = 0, max_dw = 0, max_da = 0;
  for (Axis a : {Axis::X, Axis::Z}) {
    double th = 0.0, w = 0.0;
    auto f = [&](double t, double ww) { return (axis_rate(cmd.at(t), a) - ww) / tau; };
    const long steps = std::lround(T / h);
    for (long k = 0; k < steps; ++k) {
      const double t = k * h;
      if (k % 200 == 0) {  // every 10 ms
        const GimbalState g = lag.at(t);
        max_dth = std::max(max_dth, std::abs(axis_theta(g, a) - th));
        max_dw = std::max(max_dw, std::abs(axis_rate(g, a) - w));
        max_da = std::max(max_da, std::abs(axis_accel(g, a) - f(t, w)));
      }
      // RK4 on (θ, ω)
      const double k1w = f(t, w), k1t = w;
      const double k2w = f(t + 0.5 * h, w + 0.5 * h * k1w), k2t = w + 0.5 * h * k1w;
      const double k3w = f(t + 0.5 * h, w + 0.5 * h * k2w), k3t = w + 0.5 * h * k2w;
      const double k4w = f(t + h, w + h * k3w), k4t = w + h * k3w;
      w += h / 6.0 * (k1w + 2 * k2w + 2 * k3w + k4w);
      th += h / 6.0 * (k1t + 2 * k2t + 2 * k3t + k4t);
    }
  }
  std::printf("[measured] %s, tau 10 ms vs RK4 (h = 50 us): |dtheta| %.2e rad, |domega| %.2e rad/s, |dalpha| %.2e rad/s^2\n",
              shape_name(shape), max_dth, max_dw, max_da);
  // RK4's own error with a kinked right-hand side is O(h^2) at each kink: a few 1e-10 in ω
  EXPECT_LT(max_dth, 1e-10);
  EXPECT_LT(max_dw, 1e-8);
  EXPECT_LT(max_da, 1e-6);
}

TEST(ServoProfile, LaggedTrapezoidFollowsItsOde) { check_against_rk4(TurnShape::Trapezoid, 0.0); }
TEST(ServoProfile, LaggedSCurveFollowsItsOde) { check_against_rk4(TurnShape::SCurve, 0.1); }

TEST(ServoProfile, FirstStepHasTheClosedForm) {
  // from rest, an acceleration step A at t0: ω = A (u − τ(1 − e^{−u/τ})), α = A (1 − e^{−u/τ}),
  // θ = A (u²/2 − τ u + τ²(1 − e^{−u/τ})); and θ = θ_cmd − τ ω at all times (both at rest at 0)
  const double tau = 0.02;
  const Profile lag(servo_scheme(TurnShape::Trapezoid, 0.0, tau), 40.0);
  const Profile cmd(servo_scheme(TurnShape::Trapezoid, 0.0, 0.0), 40.0);
  const double A = 6 * kDeg, t0 = 1.0;
  for (double u : {0.0, 1e-4, 0.003, 0.02, 0.1, 0.5, 0.9}) {
    const GimbalState g = lag.at(t0 + u);
    const double e = std::exp(-u / tau);
    EXPECT_NEAR(g.rate_z, A * (u - tau * (1 - e)), 1e-15);
    EXPECT_NEAR(g.accel_z, A * (1 - e), 1e-14);
    EXPECT_NEAR(g.theta_z, A * (u * u / 2 - tau * u + tau * tau * (1 - e)), 1e-15);
  }
  for (double t = 0.0; t < 40.0; t += 0.0137) {
    const GimbalState g = lag.at(t), c = cmd.at(t);
    EXPECT_NEAR(g.theta_z, c.theta_z - tau * g.rate_z, 2e-13) << t;
    EXPECT_NEAR(g.theta_x, c.theta_x - tau * g.rate_x, 2e-13) << t;
  }
}

TEST(ServoProfile, SCurveIsTheTrapezoidBoxFiltered) {
  // the S-curve's acceleration is the trapezoid's averaged over the jerk time Tj:
  // α_s(t) = (ω_tr(t) − ω_tr(t − Tj)) / Tj, ω_s(t) = (θ_tr(t) − θ_tr(t − Tj)) / Tj; the jerk is ≤ a / Tj
  const double Tj = 0.15;
  Scheme tr = servo_scheme(TurnShape::Trapezoid, 0.0, 0.0), sc = servo_scheme(TurnShape::SCurve, Tj, 0.0);
  tr.segments.resize(1);
  sc.segments.resize(1);
  tr.repeat = sc.repeat = 1;
  const Profile ptr(tr, 20.0), psc(sc, 20.0);
  double max_jerk = 0.0;
  for (double t = 0.0; t < 20.0; t += 0.0071) {
    const GimbalState s = psc.at(t), a = ptr.at(t), b = ptr.at(t - Tj);
    EXPECT_NEAR(s.accel_z, (a.rate_z - b.rate_z) / Tj, 1e-12) << t;
    EXPECT_NEAR(s.rate_z, (a.theta_z - b.theta_z) / Tj, 1e-12) << t;
    max_jerk = std::max(max_jerk, std::abs(psc.at(t + 1e-6).accel_z - s.accel_z) / 1e-6);
  }
  EXPECT_LE(max_jerk, 6 * kDeg / Tj * (1 + 1e-6));
  EXPECT_NEAR(psc.at(19.0).theta_z, 40 * kDeg, 1e-13);
  EXPECT_NEAR(psc.moves()[0].t_end() - ptr.moves()[0].t_end(), Tj, 1e-15);
}

TEST(ServoProfile, MotionAndCutsCoverTheTail) {
  const double tau = 0.01;
  const Profile p(servo_scheme(TurnShape::Trapezoid, 0.0, tau), 40.0);
  const Profile::Move& flip = p.moves()[2];
  ASSERT_EQ(flip.axis, Axis::X);
  // the command has ended but the lag has not settled: still moving, with a rate left
  const double t = flip.t_end() + 3 * tau;
  EXPECT_TRUE(p.moving(t, Axis::X));
  EXPECT_GT(std::abs(p.at(t).rate_x), 1e-4);
  EXPECT_FALSE(p.moving(flip.t_settled() + 1e-9, Axis::X));
  EXPECT_EQ(p.at(flip.t_settled() + 1e-9).rate_x, 0.0);
  EXPECT_NEAR(p.at(flip.t_settled() - 1e-9).rate_x, 0.0, 1e-15);  // e^{−40} of the step, and round-off
  // cuts after a kink at τ/4, τ/2, τ, …, 32τ, then the next breakpoint
  const double tk = flip.t_end();
  double c = tk;
  ASSERT_EQ(p.next_breakpoint(tk - 1e-9), tk);
  ASSERT_GT(flip.dwell_s, 32 * tau);
  for (double f : {0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0}) {
    c = p.next_cut(c);
    EXPECT_NEAR(c, tk + f * tau, 1e-12);
  }
  EXPECT_EQ(p.next_cut(c), p.next_breakpoint(c));
  // without a lag the cuts are the breakpoints
  const Profile q(servo_scheme(TurnShape::Trapezoid, 0.0, 0.0), 40.0);
  EXPECT_EQ(q.next_cut(3.0), q.next_breakpoint(3.0));
}

TEST(EncoderCubic, EndDerivativeIsExactForCubicsOnAnUnevenGrid) {
  // p(t) = 0.3 − 1.2 t + 0.7 t² − 2.5 t³, p'(t) = −1.2 + 1.4 t − 7.5 t²; nodes 0.00, 0.048, 0.101, 0.150
  const double t[4] = {0.0, 0.048, 0.101, 0.150};
  double y[4];
  for (int i = 0; i < 4; ++i) y[i] = 0.3 - 1.2 * t[i] + 0.7 * t[i] * t[i] - 2.5 * t[i] * t[i] * t[i];
  EXPECT_NEAR(end_derivative(t, y, 4), -1.2 + 1.4 * 0.150 - 7.5 * 0.150 * 0.150, 1e-12);
  // fewer nodes: the quadratic and the chord through the last ones
  const double q[3] = {0.3 - 1.2 * t[1] + 0.7 * t[1] * t[1], 0.3 - 1.2 * t[2] + 0.7 * t[2] * t[2],
                       0.3 - 1.2 * t[3] + 0.7 * t[3] * t[3]};
  EXPECT_NEAR(end_derivative(t + 1, q, 3), -1.2 + 1.4 * 0.150, 1e-12);
  EXPECT_NEAR(end_derivative(t + 2, q + 1, 2), (q[2] - q[1]) / (t[3] - t[2]), 1e-12);
}

TEST(ServoProfile, RejectsImpossibleServo) {
  EXPECT_THROW(Profile(servo_scheme(TurnShape::SCurve, 0.0, 0.0), 10.0), std::invalid_argument);
  EXPECT_THROW(Profile(servo_scheme(TurnShape::Trapezoid, 0.0, -1e-3), 10.0), std::invalid_argument);
  EXPECT_THROW(Profile(servo_scheme(TurnShape::Trapezoid, 0.0, std::nan("")), 10.0), std::invalid_argument);
}

}  // namespace
}  // namespace rins::rotation
