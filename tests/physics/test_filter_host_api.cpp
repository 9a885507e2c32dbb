// The host-facing features of the online calibration filter: save/restore, the stationarity
// flag, external velocity and position fixes — on the simulated paper experiment.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "models/units.hpp"
#include "support/run_support.hpp"

namespace rins::test {
namespace {

using L = filter::DefaultLayout;

struct Recorded {
  std::vector<models::ImuSample> samples;
  std::vector<models::TruthState> truth;
  nav::NavState x0;
  models::ImuSample first;
};

Recorded record(const config::Scenario& s) {
  models::Simulator sim(s.sim);
  Recorded r;
  r.x0 = initial_state(s, sim);
  r.first = sim.initial_sample();
  r.samples.reserve(sim.num_samples());
  r.truth.reserve(sim.num_samples());
  models::ImuSample sample;
  models::TruthState truth;
  while (sim.next(sample, truth)) {
    r.samples.push_back(sample);
    r.truth.push_back(truth);
  }
  return r;
}

filter::CalibrationFilter make_filter(const config::Scenario& s, const Recorded& r) {
  return filter::CalibrationFilter(s.filter, r.x0, r.first, s.prior, s.sim.site.position);
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
template <class M>
bool same_bits(const M& a, const M& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

/// Today's accuracy targets (tests/physics/test_calibration_accuracy.cpp): Δβ error ≤ 0.1″,
/// lever-arm errors ≤ 0.3 mm, every calibration error within 3σ, no health failure.
void expect_targets(const char* label, const config::Scenario& s, const filter::CalibrationFilter& f,
                    const models::TruthState& truth) {
  const filter::Estimate e = f.estimate();
  const filter::Vector err = calibration_errors(e, s.sim.truth, truth);
  std::printf("[measured] %s: dbeta err %.3f %.3f arcsec; lever err %.3f %.3f %.3f %.3f mm; max |err|/sigma %.2f; "
              "zupt %llu accepted %llu rejected %llu not-stationary; velocity fixes %llu/%llu, position fixes %llu/%llu "
              "accepted/rejected\n",
              label, err[L::dbeta.idx] / units::kArcsecToRad, err[L::dbeta.idx + 1] / units::kArcsecToRad, err[L::lever_y.idx] / units::kMmToM,
              err[L::lever_y.idx + 1] / units::kMmToM, err[L::lever_z.idx] / units::kMmToM, err[L::lever_z.idx + 1] / units::kMmToM,
              (err.tail<L::kCal>().cwiseAbs().array() / e.sigma.tail<L::kCal>().array()).maxCoeff(),
              static_cast<unsigned long long>(f.stats().zupt_accepted),
              static_cast<unsigned long long>(f.stats().zupt_rejected),
              static_cast<unsigned long long>(f.stats().zupt_not_stationary),
              static_cast<unsigned long long>(f.stats().velocity_fix_accepted),
              static_cast<unsigned long long>(f.stats().velocity_fix_rejected),
              static_cast<unsigned long long>(f.stats().position_fix_accepted),
              static_cast<unsigned long long>(f.stats().position_fix_rejected));
  EXPECT_EQ(f.stats().health_failures, 0u) << f.health_message();
  for (int i = L::kNav; i < L::kSize; ++i)
    EXPECT_LE(std::abs(err[i]), 3.0 * e.sigma[i]) << label << " " << L::state_names[static_cast<std::size_t>(i)];
  for (int i = L::dbeta.idx; i < L::dbeta.end(); ++i)
    EXPECT_LE(std::abs(err[i]), 0.1 * units::kArcsecToRad) << label << " " << L::state_names[static_cast<std::size_t>(i)];
  for (int i = L::lever_y.idx; i < L::lever_z.end(); ++i)
    EXPECT_LE(std::abs(err[i]), 0.3 * units::kMmToM) << label << " " << L::state_names[static_cast<std::size_t>(i)];
}

// ---- save / restore ---------------------------------------------------------------------------

void expect_bit_identical(const filter::CalibrationFilter& a, const filter::CalibrationFilter& b) {
  const filter::Estimate ea = a.estimate(), eb = b.estimate();
  EXPECT_EQ(ea.t, eb.t);
  const models::ImuParameters &ca = ea.calibration, &cb = eb.calibration;
  EXPECT_TRUE(same_bits(ca.gyro_bias, cb.gyro_bias));
  EXPECT_TRUE(same_bits(ca.accel_bias, cb.accel_bias));
  EXPECT_TRUE(same_bits(ca.gyro_scale_misalignment, cb.gyro_scale_misalignment));
  EXPECT_TRUE(same_bits(ca.install.beta_ax, cb.install.beta_ax));
  EXPECT_TRUE(same_bits(ca.install.beta_ay, cb.install.beta_ay));
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(same_bits(ca.lever_arm[i], cb.lever_arm[i])) << "lever arm " << i;
  EXPECT_TRUE(same_bits(ea.sigma, eb.sigma));
  EXPECT_TRUE(same_bits(ea.error_state, eb.error_state));
  EXPECT_TRUE(same_bits(a.covariance(), b.covariance()));
  for (int i = 0; i < L::kSize; ++i)
    for (int j = 0; j < L::kSize; ++j) ASSERT_EQ(a.covariance()(i, j), b.covariance()(i, j)) << i << "," << j;
  EXPECT_TRUE(same_bits(a.nav_state().q_s_n.coeffs(), b.nav_state().q_s_n.coeffs()));
  EXPECT_TRUE(same_bits(a.nav_state().v_n, b.nav_state().v_n));
  EXPECT_TRUE(same_bits(a.nav_state().position.lat_rad, b.nav_state().position.lat_rad));
  EXPECT_TRUE(same_bits(a.nav_state().position.lon_rad, b.nav_state().position.lon_rad));
  EXPECT_TRUE(same_bits(a.nav_state().position.height_m, b.nav_state().position.height_m));
  const filter::FilterStats &sa = a.stats(), &sb = b.stats();
  EXPECT_EQ(sa.samples, sb.samples);
  EXPECT_EQ(sa.propagations, sb.propagations);
  EXPECT_EQ(sa.zupt_accepted, sb.zupt_accepted);
  EXPECT_EQ(sa.zupt_rejected, sb.zupt_rejected);
  EXPECT_EQ(sa.zupt_skipped, sb.zupt_skipped);
  EXPECT_EQ(sa.zupt_not_stationary, sb.zupt_not_stationary);
  EXPECT_EQ(sa.health_failures, sb.health_failures);
  EXPECT_EQ(sa.last_zupt_t, sb.last_zupt_t);
  EXPECT_EQ(sa.last_zupt_nis, sb.last_zupt_nis);
  EXPECT_TRUE(same_bits(sa.last_zupt_innovation, sb.last_zupt_innovation));
  EXPECT_EQ(sa.last_zupt_accepted, sb.last_zupt_accepted);
  EXPECT_EQ(sa.log_likelihood, sb.log_likelihood);
  // and every other member the snapshot holds
  EXPECT_TRUE(a.save() == b.save());
}

std::vector<std::uint8_t> through_file(const std::vector<std::uint8_t>& bytes, const std::string& name) {
  const std::string path = std::string(RINS_BINARY_DIR) + "/" + name;
  {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The shipped scenario, 1 h at 20 Hz: stop at 1800 s (a covariance epoch) or one sample later (a
// covariance step half accumulated), save to a file, restore, continue: bit-identical to the
// uninterrupted run.
TEST(SaveRestore, ContinuesBitIdentically) {
  const config::Scenario s = load_shipped("zhang2015");
  const Recorded r = record(s);
  filter::CalibrationFilter whole = make_filter(s, r);
  for (const auto& x : r.samples) ASSERT_TRUE(filter::consumed(whole.push(x)));
  for (const double stop : {1800.0, 1800.0 + 1.0 / s.sim.rate_hz}) {
    filter::CalibrationFilter first_half = make_filter(s, r);
    std::size_t k = 0;
    for (; k < r.samples.size() && r.samples[k].t <= stop + 1e-9; ++k) ASSERT_TRUE(filter::consumed(first_half.push(r.samples[k])));
    const std::vector<std::uint8_t> bytes = through_file(first_half.save(), "test_save_restore.snapshot");
    std::printf("[measured] snapshot at t = %.2f s: %zu bytes\n", first_half.time(), bytes.size());
    filter::CalibrationFilter resumed = filter::CalibrationFilter::restore(s.filter, bytes);
    EXPECT_EQ(resumed.time(), first_half.time());
    for (; k < r.samples.size(); ++k) ASSERT_TRUE(filter::consumed(resumed.push(r.samples[k])));
    expect_bit_identical(whole, resumed);
  }
}

// The flag, an external fix and a failed health record survive a round trip too.
TEST(SaveRestore, KeepsTheHostState) {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.duration_s = 60.0;
  const Recorded r = record(s);
  filter::CalibrationFilter a = make_filter(s, r);
  std::size_t k = 0;
  for (; r.samples[k].t < 20.0; ++k) ASSERT_TRUE(filter::consumed(a.push(r.samples[k])));
  a.set_stationary(false);
  for (; r.samples[k].t < 30.0; ++k) {
    ASSERT_TRUE(filter::consumed(a.push(r.samples[k])));
    ASSERT_TRUE(filter::applied(a.update_velocity(r.truth[k].v_n, Eigen::Vector3d::Constant(0.01))));
  }
  filter::CalibrationFilter b = filter::CalibrationFilter::restore(s.filter, a.save());
  EXPECT_FALSE(b.stationary());
  for (; k < r.samples.size(); ++k) {
    ASSERT_TRUE(filter::consumed(a.push(r.samples[k])));
    ASSERT_TRUE(filter::consumed(b.push(r.samples[k])));
  }
  EXPECT_GT(b.stats().zupt_not_stationary, 0u);
  expect_bit_identical(a, b);
}

std::string restore_error(const filter::FilterConfig& cfg, const std::vector<std::uint8_t>& bytes) {
  try {
    (void)filter::CalibrationFilter::restore(cfg, bytes);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(SaveRestore, RejectsBadSnapshots) {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.duration_s = 10.0;
  const Recorded r = record(s);
  filter::CalibrationFilter f = make_filter(s, r);
  for (const auto& x : r.samples) ASSERT_TRUE(filter::consumed(f.push(x)));
  const std::vector<std::uint8_t> good = f.save();
  ASSERT_EQ(restore_error(s.filter, good), "(accepted)");
  auto expect_reason = [&](const std::vector<std::uint8_t>& bytes, const filter::FilterConfig& cfg, const char* reason) {
    const std::string msg = restore_error(cfg, bytes);
    std::printf("[measured] rejected: %s\n", msg.c_str());
    EXPECT_NE(msg.find(reason), std::string::npos) << msg;
  };
  expect_reason({}, s.filter, "too short");
  expect_reason(std::vector<std::uint8_t>(good.begin(), good.begin() + 20), s.filter, "too short");
  std::vector<std::uint8_t> b = good;
  b[0] ^= 0xFF;
  expect_reason(b, s.filter, "wrong magic");
  b = good;
  b[8] = 99;  // version
  expect_reason(b, s.filter, "unsupported version 99");
  b = good;
  b[12] = 22;  // state size
  expect_reason(b, s.filter, "state size 22");
  b = good;
  b.pop_back();
  expect_reason(b, s.filter, "payload length");
  b = good;
  b.push_back(0);
  expect_reason(b, s.filter, "payload length");
  b = good;
  b[b.size() / 2] ^= 0x01;  // one bit of P or so
  expect_reason(b, s.filter, "checksum mismatch");
  b = good;
  b.back() ^= 0x80;  // the checksum itself
  expect_reason(b, s.filter, "checksum mismatch");
  filter::FilterConfig other = s.filter;
  other.zupt_sigma_m_s *= 2.0;
  expect_reason(good, other, "different filter configuration");
  other = s.filter;
  other.feedback = !other.feedback;
  expect_reason(good, other, "different filter configuration");
}

// ---- the base moves ----------------------------------------------------------------------------

constexpr double kMargin = 0.5;  // s around the motion in which the host's detector says "moving"

config::Scenario moving_scenario() {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.bump = models::BaseMotion{1500.0, 30.0, 0.5, 0.2, Eigen::Vector3d(1.0, 1.0, 0.0)};
  return s;
}
bool in_window(const models::BaseMotion& b, double t) {
  return t >= b.start_s - kMargin && t <= b.start_s + b.duration_s + kMargin;
}

struct ZuptCounts {
  std::uint64_t made = 0, not_stationary = 0;
};
ZuptCounts counts(const filter::FilterStats& st) {
  return {st.zupt_accepted + st.zupt_rejected + st.zupt_skipped, st.zupt_not_stationary};
}

// Target 7 for a long excursion (30 s at 0.2 m/s, 6 m) that a host detects: no ZUPT in the
// window, the calibration targets still hold. Without the flag: measured.
TEST(Stationarity, NoZuptWhileTheHostSaysMovingAndTheTargetsHold) {
  const config::Scenario s = moving_scenario();
  const Recorded r = record(s);
  filter::CalibrationFilter f = make_filter(s, r);
  ZuptCounts at_start, at_end;
  bool started = false;
  for (std::size_t k = 0; k < r.samples.size(); ++k) {
    const bool moving = in_window(s.sim.bump, r.samples[k].t);
    if (moving && !started) {
      at_start = counts(f.stats());
      started = true;
    }
    f.set_stationary(!moving);
    ASSERT_TRUE(filter::consumed(f.push(r.samples[k])));
    if (moving) at_end = counts(f.stats());
  }
  ASSERT_TRUE(started);
  const double window = s.sim.bump.duration_s + 2 * kMargin;
  std::printf("[measured] moving window %.1f s: %llu ZUPTs made, %llu not made (not stationary)\n", window,
              static_cast<unsigned long long>(at_end.made - at_start.made),
              static_cast<unsigned long long>(at_end.not_stationary - at_start.not_stationary));
  EXPECT_EQ(at_end.made, at_start.made);
  EXPECT_NEAR(static_cast<double>(at_end.not_stationary - at_start.not_stationary), window * s.filter.zupt_rate_hz, 1.0);
  EXPECT_EQ(f.stats().zupt_not_stationary, at_end.not_stationary);
  expect_targets("moving base, flag cleared", s, f, r.truth.back());

  // the same run with the flag always set: the gate has to find the motion on its own
  filter::CalibrationFilter g = make_filter(s, r);
  std::uint64_t rejected_in_window = 0, accepted_in_window = 0;
  for (std::size_t k = 0; k < r.samples.size(); ++k) {
    const filter::FilterStats before = g.stats();
    ASSERT_TRUE(filter::consumed(g.push(r.samples[k])));
    if (in_window(s.sim.bump, r.samples[k].t)) {
      rejected_in_window += g.stats().zupt_rejected - before.zupt_rejected;
      accepted_in_window += g.stats().zupt_accepted - before.zupt_accepted;
    }
  }
  const filter::Vector err = calibration_errors(g.estimate(), s.sim.truth, r.truth.back());
  const filter::Vector& sd = g.estimate().sigma;
  double worst = 0.0;
  for (int i = L::kNav; i < L::kSize; ++i) worst = std::max(worst, std::abs(err[i]) / sd[i]);
  std::printf("[measured] moving base, flag always set: in the window %llu ZUPTs rejected by the gate, %llu accepted "
              "(%llu rejected in the whole run); dbeta err %.3f %.3f arcsec, lever err %.3f %.3f %.3f %.3f mm, max "
              "|err|/sigma %.2f, %llu health failures\n",
              static_cast<unsigned long long>(rejected_in_window), static_cast<unsigned long long>(accepted_in_window),
              static_cast<unsigned long long>(g.stats().zupt_rejected), err[L::dbeta.idx] / units::kArcsecToRad,
              err[L::dbeta.idx + 1] / units::kArcsecToRad, err[L::lever_y.idx] / units::kMmToM, err[L::lever_y.idx + 1] / units::kMmToM,
              err[L::lever_z.idx] / units::kMmToM, err[L::lever_z.idx + 1] / units::kMmToM, worst,
              static_cast<unsigned long long>(g.stats().health_failures));
  EXPECT_GT(rejected_in_window, 0u);
}

// A ship at berth with GNSS: velocity fixes of O at 10 Hz, σ 1 cm/s, during the motion instead of
// the ZUPTs.
TEST(ExternalFix, VelocityFixesWhileMovingKeepTheTargets) {
  const config::Scenario s = moving_scenario();
  const Recorded r = record(s);
  filter::CalibrationFilter f = make_filter(s, r);
  std::mt19937_64 rng(20240611);
  std::normal_distribution<double> normal(0.0, 1.0);
  constexpr double sigma = 0.01;
  const int every = static_cast<int>(std::lround(s.sim.rate_hz / 10.0));
  std::uint64_t fixes = 0, made_in_window = 0;
  double largest_dv = 0.0;
  for (std::size_t k = 0; k < r.samples.size(); ++k) {
    const bool moving = in_window(s.sim.bump, r.samples[k].t);
    f.set_stationary(!moving);
    const filter::FilterStats before = f.stats();
    ASSERT_TRUE(filter::consumed(f.push(r.samples[k])));
    if (!moving) continue;
    made_in_window += counts(f.stats()).made - counts(before).made;
    if (static_cast<int>(k % static_cast<std::size_t>(every)) != every - 1) continue;
    const Eigen::Vector3d v = r.truth[k].v_n + sigma * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    const Eigen::Vector3d dv = f.nav_state().v_n - r.truth[k].v_n;
    largest_dv = std::max(largest_dv, dv.norm());
    const filter::UpdateStatus st = f.update_velocity(v, Eigen::Vector3d::Constant(sigma));
    EXPECT_TRUE(filter::applied(st)) << filter::to_string(st) << " at t = " << r.samples[k].t;
    ++fixes;
  }
  std::printf("[measured] velocity fixes: %llu made, largest |v_hat - v_true| before a fix %.2f mm/s\n",
              static_cast<unsigned long long>(fixes), largest_dv * 1e3);
  EXPECT_EQ(made_in_window, 0u);
  EXPECT_EQ(f.stats().velocity_fix_accepted + f.stats().velocity_fix_rejected, fixes);
  EXPECT_GE(fixes, 300u);
  expect_targets("moving base, velocity fixes", s, f, r.truth.back());
}

// Position fixes pull a navigation position that starts 3 m off back to the truth (the sign and
// the ENU metric of the residual).
TEST(ExternalFix, PositionFixesCorrectAnOffsetPosition) {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.duration_s = 120.0;
  s.filter.initial.position = Eigen::Vector3d::Constant(5.0);
  const Recorded rec = record(s);
  Recorded r = rec;
  const double rn = models::earth::radius_transverse(r.x0.position.lat_rad) + r.x0.position.height_m;
  const double rm = models::earth::radius_meridian(r.x0.position.lat_rad) + r.x0.position.height_m;
  r.x0.position.lon_rad += 3.0 / (rn * std::cos(r.x0.position.lat_rad));  // 3 m east
  r.x0.position.lat_rad -= 2.0 / rm;                                      // 2 m south
  r.x0.position.height_m += 1.0;
  filter::CalibrationFilter f = make_filter(s, r);
  std::uint64_t fixes = 0;
  for (std::size_t k = 0; k < r.samples.size(); ++k) {
    ASSERT_TRUE(filter::consumed(f.push(r.samples[k])));
    if (std::fmod(r.samples[k].t + 1e-9, 1.0) < 1e-6) {
      const filter::UpdateStatus st = f.update_position(r.truth[k].position, Eigen::Vector3d::Constant(0.05));
      EXPECT_TRUE(filter::applied(st)) << filter::to_string(st) << " at t = " << r.samples[k].t;
      ++fixes;
    }
  }
  const Eigen::Vector2d e = horizontal_position_error(f.nav_state().position, r.truth.back().position);
  const double eh = f.nav_state().position.height_m - r.truth.back().position.height_m;
  std::printf("[measured] %llu position fixes (sigma 5 cm, 1 Hz) from a (3, -2, 1) m offset: final error %.4f %.4f %.4f mm\n",
              static_cast<unsigned long long>(fixes), e.x() * 1e3, e.y() * 1e3, eh * 1e3);
  EXPECT_EQ(f.stats().position_fix_accepted, fixes);
  EXPECT_LT(e.norm(), 0.05);
  EXPECT_LT(std::abs(eh), 0.05);
  // refused input leaves the counters alone
  const filter::FilterStats st = f.stats();
  EXPECT_EQ(f.update_position(models::Geodetic{std::nan(""), 0.0, 0.0}, Eigen::Vector3d::Constant(0.05)),
            filter::UpdateStatus::NonFiniteInput);
  EXPECT_EQ(f.update_velocity(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.01, 0.0, 0.01)),
            filter::UpdateStatus::InvalidSigma);
  EXPECT_EQ(f.stats().position_fix_accepted + f.stats().position_fix_rejected,
            st.position_fix_accepted + st.position_fix_rejected);
  EXPECT_EQ(f.stats().velocity_fix_accepted + f.stats().velocity_fix_rejected,
            st.velocity_fix_accepted + st.velocity_fix_rejected);
  // a fix far outside its σ is gated out
  models::Geodetic far = r.truth.back().position;
  far.height_m += 10.0;
  EXPECT_EQ(f.update_position(far, Eigen::Vector3d::Constant(0.05)), filter::UpdateStatus::GateRejected);
  EXPECT_EQ(f.stats().position_fix_rejected, st.position_fix_rejected + 1);
}

}  // namespace
}  // namespace rins::test
