// Servo-like motion (a first-order lag τ = 10 ms and jerk-limited S-curves) through the truth
// simulator and the lever-arm compensation of nav/: the simulator's lever-arm specific force
// against an independent fine integration, and the compensation's interval terms against the
// exact ones where the encoder angles follow a polynomial of the stencil's degree.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "models/simulator.hpp"
#include "models/units.hpp"
#include "nav/compensation.hpp"
#include "rotation/encoder.hpp"
#include "rotation/kinematics.hpp"
#include "support/run_support.hpp"

namespace rins::test {
namespace {

constexpr double kDeg = units::kDegToRad;

models::SimulatorConfig servo_config(const rotation::Servo& servo, double duration_s) {
  config::Scenario s = load_shipped("zhang2015");
  make_ideal(s);
  s.sim.duration_s = duration_s;
  // the paper's kinds of turn, short: two reversing Z turns without a dwell between them, then a flip
  s.sim.scheme.start_dwell_s = 1.0123;  // kinks off the sample grid
  s.sim.scheme.segments = {{rotation::Axis::Z, 45 * kDeg, 6 * kDeg, 6 * kDeg, 0.0},
                           {rotation::Axis::Z, -45 * kDeg, 6 * kDeg, 6 * kDeg, 0.5},
                           {rotation::Axis::X, 180 * kDeg, 30 * kDeg, 30 * kDeg, 1.0}};
  s.sim.scheme.servo = servo;
  s.sim.truth.lever_arm[1] = Eigen::Vector3d(0.004, 0.015, -0.010);
  s.sim.truth.lever_arm[2] = Eigen::Vector3d(-0.006, -0.012, 0.022);
  return s.sim;
}

// ∫ (ω̇ × r + ω × (ω × r)) dt over (t0, t1] along the profile: (ω(t1) − ω(t0)) × r plus the
// centripetal term by composite Simpson on 4000 steps (ω from the profile's closed form).
Eigen::Vector3d fine_lever_arm_dv(const models::Simulator& sim, double t0, double t1, const Eigen::Vector3d& r) {
  auto w = [&](double t) { return sim.kinematics(t).w_is_s; };
  const int n = 4000;
  const double h = (t1 - t0) / n;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i = 0; i <= n; ++i) {
    const Eigen::Vector3d wi = w(t0 + i * h);
    const double k = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    c += k * wi.cross(wi.cross(r));
  }
  return (w(t1) - w(t0)).cross(r) + c * h / 3.0;
}

void check_simulator(const rotation::Servo& servo, const char* label) {
  // the same run with and without lever arms: the difference of the velocity increments is the
  // lever-arm part of the specific force, integrated by the simulator
  models::SimulatorConfig with = servo_config(servo, 27.0), without = with;
  without.truth.lever_arm = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  models::Simulator a(with), b(without);
  models::ImuSample sa, sb;
  models::TruthState ta, tb;
  double worst = 0.0;
  int checked = 0;
  while (a.next(sa, ta) && b.next(sb, tb)) {
    const double t1 = sa.t, t0 = t1 - a.dt();
    if (!(a.profile().moving(t1, rotation::Axis::Z) || a.profile().moving(t1, rotation::Axis::X))) continue;
    for (int i = 1; i < 3; ++i) {
      const double sim_dv = sa.dvel[i] - sb.dvel[i];
      const double ref = fine_lever_arm_dv(a, t0, t1, with.truth.lever_arm[static_cast<std::size_t>(i)])[i];
      worst = std::max(worst, std::abs(sim_dv - ref));
    }
    ++checked;
  }
  std::printf("[measured] %s: simulator lever-arm dv vs fine Simpson over %d moving intervals: max |diff| %.2e m/s\n",
              label, checked, worst);
  EXPECT_GT(checked, 100);
  EXPECT_LT(worst, 1e-12);  // 1e-12 m/s over 50 ms: 2e-11 m/s^2, 10^5 below a ZUPT's 1 um/s
}

TEST(ServoSimulator, LaggedLeverArmForceMatchesAFineIntegration) {
  check_simulator({rotation::TurnShape::Trapezoid, 0.0, 0.010}, "lag 10 ms");
}
TEST(ServoSimulator, SCurveLeverArmForceMatchesAFineIntegration) {
  check_simulator({rotation::TurnShape::SCurve, 0.080, 0.0}, "s-curve 80 ms");
}

// The compensation's interval terms: with the encoder angles from the simulator (no noise),
// interval_motion's ω at the ends and mean of ω ωᵀ against the truth, on intervals whose last
// four samples (the stencil) lie inside one polynomial piece of the motion: a ramp or cruise of a
// trapezoid (quadratic angle) or a jerk phase of an S-curve (cubic angle).
TEST(ServoCompensationTerms, ExactOnPolynomialPieces) {
  for (const rotation::Servo servo : {rotation::Servo{}, rotation::Servo{rotation::TurnShape::SCurve, 0.4, 0.0}}) {
    models::Simulator sim(servo_config(servo, 27.0));
    rotation::EncoderDifferentiator d;
    rotation::EncoderRates enc;
    d.push(0.0, sim.initial_sample().enc_x, sim.initial_sample().enc_z, enc);
    models::ImuSample s;
    models::TruthState t;
    double worst_w = 0.0, worst_ww = 0.0, worst_mean_sq = 0.0;
    int checked = 0;
    while (sim.next(s, t)) {
      d.push(s.t, s.enc_x, s.enc_z, enc);
      const double t1 = s.t, t0 = t1 - sim.dt();
      // a kink in the stencils of either end (the four samples up to t0 and up to t1)
      if (sim.profile().next_breakpoint(t1 - 4.0 * sim.dt() - 1e-9) <= t1 + 1e-9) continue;
      // the Earth rate in s is taken at t1 over the interval (it turns by |ω| dt |ω_ie| ≈ 2e-6 rad/s
      // in a flip's interval, a telescoping 5e-8 m/s at 25 mm): compare the gimbal part
      const Eigen::Vector3d w_ie = sim.kinematics(t1).w_is_s - rotation::w_bs_s(sim.kinematics(t1).gimbal);
      auto w_true = [&](double tt) { return Eigen::Vector3d(rotation::w_bs_s(sim.kinematics(tt).gimbal) + w_ie); };
      const nav::IntervalMotion m = nav::interval_motion(enc, w_ie);
      worst_w = std::max({worst_w, (m.w_end - w_true(t1)).norm(), (m.w_start - w_true(t0)).norm()});
      // the exact mean of ω ωᵀ (Simpson, 2000 steps) — and what the square of the mean misses
      Eigen::Matrix3d ww = Eigen::Matrix3d::Zero();
      const int n = 2000;
      for (int i = 0; i <= n; ++i) {
        const Eigen::Vector3d w = w_true(t0 + i * sim.dt() / n);
        ww += ((i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0)) * w * w.transpose();
      }
      ww /= 3.0 * n;
      worst_ww = std::max(worst_ww, (m.ww_mean - ww).norm());
      worst_mean_sq = std::max(worst_mean_sq, (m.w_mean * m.w_mean.transpose() - ww).norm());
      ++checked;
    }
    std::printf("[measured] %s: %d intervals: |w_end/start − ω| max %.2e rad/s; |ww_mean − ∫ωωᵀ/dt| max %.2e rad²/s² "
                "(the square of the mean rate: %.2e)\n",
                rotation::shape_name(servo.shape), checked, worst_w, worst_ww, worst_mean_sq);
    EXPECT_GT(checked, 100);
    EXPECT_LT(worst_w, 1e-9);
    // ω × r of 1e-9 rad/s with r = 25 mm: 2.5e-11 m/s; 1e-10 rad²/s² in ww_mean: 1.3e-13 m/s per
    // 50 ms interval at 25 mm (the S-curve's angles carry round-off of ~1e-13 rad from its kink sums)
    EXPECT_LT(worst_ww, 1e-10);
  }
}

}  // namespace
}  // namespace rins::test
