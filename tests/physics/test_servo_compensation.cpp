// Issue 9, test 1: servo-like gimbal motion compensated exactly. Noise-free truth of the paper's
// scheme (config/zhang2015.yaml with the noise off), the paper's 21-state layout, (a) a
// first-order servo lag τ = 10 ms on every rate change and (b) jerk-limited S-curves: after 1 h
// the lever arms must be within 0.03 mm, Δβ within 0.01″, and no ZUPT gated.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "models/units.hpp"
#include "support/run_support.hpp"

namespace rins::test {
namespace {

using L = filter::DefaultLayout;

// The shipped scheme puts every kink of the command on the 20 Hz sample grid (its durations are
// multiples of 50 ms); a gimbal controller is not synchronized with the IMU's sampling, so the
// start is shifted off the grid by `phase_s`.
config::Scenario noise_free_paper(const rotation::Servo& servo, double phase_s) {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.noise = models::ImuNoise{};
  s.sim.scheme.servo = servo;
  s.sim.scheme.start_dwell_s += phase_s;
  return s;
}

void expect_exact(const char* label, const rotation::Servo& servo, double phase_s = 0.0123) {
  const config::Scenario s = noise_free_paper(servo, phase_s);
  const CalibrationRun r = run_calibration(s);
  const filter::Vector err = calibration_errors(r.final, s.sim.truth, r.truth);
  std::printf("[measured] %s: dbeta err %.4f %.4f arcsec; lever y err %.4f %.4f mm, z err %.4f %.4f mm; "
              "zupt %llu accepted, %llu gated, %llu skipped\n",
              label, err[L::dbeta.idx] / units::kArcsecToRad, err[L::dbeta.idx + 1] / units::kArcsecToRad,
              err[L::lever_y.idx] / units::kMmToM, err[L::lever_y.idx + 1] / units::kMmToM,
              err[L::lever_z.idx] / units::kMmToM, err[L::lever_z.idx + 1] / units::kMmToM,
              static_cast<unsigned long long>(r.stats.zupt_accepted), static_cast<unsigned long long>(r.stats.zupt_rejected),
              static_cast<unsigned long long>(r.stats.zupt_skipped));
  EXPECT_EQ(r.stats.health_failures, 0u) << r.health;
  EXPECT_EQ(r.stats.zupt_rejected, 0u);
  for (int i = L::dbeta.idx; i < L::dbeta.end(); ++i)
    EXPECT_LE(std::abs(err[i]), 0.01 * units::kArcsecToRad) << L::state_names[static_cast<std::size_t>(i)];
  for (int i = L::lever_y.idx; i < L::lever_z.end(); ++i)
    EXPECT_LE(std::abs(err[i]), 0.03 * units::kMmToM) << L::state_names[static_cast<std::size_t>(i)];
}

TEST(ServoCompensation, TrapezoidsNoiseFree) {
  expect_exact("trapezoid on the grid, noise-free", {}, 0.0);
  expect_exact("trapezoid off the grid, noise-free", {});
}

TEST(ServoCompensation, FirstOrderLagOfTenMilliseconds) {
  expect_exact("trapezoid + lag 10 ms, noise-free", {rotation::TurnShape::Trapezoid, 0.0, 0.010});
}

TEST(ServoCompensation, SCurves) {
  expect_exact("s-curve 80 ms, noise-free", {rotation::TurnShape::SCurve, 0.080, 0.0});
}

}  // namespace
}  // namespace rins::test
