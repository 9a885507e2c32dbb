// Scenario files: every shipped config loads, units are converted right, to_yaml round-trips,
// and each kind of bad input is rejected with `<file>:<line>: <dotted.key>: <reason>`.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "config/scenario.hpp"
#include "models/units.hpp"

namespace {

using rins::config::ConfigError;
using rins::config::load_scenario;
using rins::config::parse_scenario;
using rins::config::Scenario;
using rins::config::to_yaml;
namespace units = rins::units;

std::string source(const std::string& rel) { return std::string(RINS_SOURCE_DIR) + "/" + rel; }

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const std::string& zhang_text() {
  static const std::string text = read_text(source("config/zhang2015.yaml"));
  return text;
}

/// zhang2015.yaml with the first occurrence of `from` replaced by `to` (which must exist).
std::string edited(const std::string& from, const std::string& to) {
  std::string t = zhang_text();
  const auto pos = t.find(from);
  if (pos == std::string::npos) throw std::logic_error("test setup: '" + from + "' not in zhang2015.yaml");
  return t.replace(pos, from.size(), to);
}

/// 1-based line of the first occurrence of `what` in `text`.
int line_of(const std::string& text, const std::string& what) {
  const auto pos = text.find(what);
  if (pos == std::string::npos) throw std::logic_error("test setup: '" + what + "' not found");
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(pos), '\n'));
}

std::vector<std::string> shipped_configs() {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(source("config")))
    if (e.path().extension() == ".yaml") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

void expect_rel(double a, double b, const std::string& what) {
  EXPECT_LE(std::abs(a - b), 1e-12 * std::max(std::abs(a), std::abs(b)) + 1e-300) << what << ": " << a << " vs " << b;
}
template <class M>
void expect_rel(const M& a, const M& b, const std::string& what) {
  for (int i = 0; i < a.size(); ++i) expect_rel(a.data()[i], b.data()[i], what + "[" + std::to_string(i) + "]");
}

void expect_same_imu(const rins::models::ImuParameters& a, const rins::models::ImuParameters& b, const std::string& w) {
  expect_rel(a.gyro_bias, b.gyro_bias, w + ".gyro_bias");
  expect_rel(a.gyro_scale_misalignment, b.gyro_scale_misalignment, w + ".K_g");
  expect_rel(a.accel_bias, b.accel_bias, w + ".accel_bias");
  expect_rel(a.accel_scale, b.accel_scale, w + ".accel_scale");
  const auto& ia = a.install;
  const auto& ib = b.install;
  const double va[] = {ia.beta_ax, ia.beta_ay, ia.alpha_ax, ia.alpha_ay, ia.delta_azx, ia.delta_azy};
  const double vb[] = {ib.beta_ax, ib.beta_ay, ib.alpha_ax, ib.alpha_ay, ib.delta_azx, ib.delta_azy};
  for (int i = 0; i < 6; ++i) expect_rel(va[i], vb[i], w + ".install[" + std::to_string(i) + "]");
  for (int i = 0; i < 3; ++i) expect_rel(a.lever_arm[i], b.lever_arm[i], w + ".lever_arm[" + std::to_string(i) + "]");
}

/// Every field that the YAML carries.
void expect_same(const Scenario& a, const Scenario& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  const auto &sa = a.sim, &sb = b.sim;
  expect_rel(sa.rate_hz, sb.rate_hz, "rate_hz");
  expect_rel(sa.duration_s, sb.duration_s, "duration_s");
  EXPECT_EQ(sa.seed, sb.seed);
  expect_rel(sa.site.position.lat_rad, sb.site.position.lat_rad, "lat");
  expect_rel(sa.site.position.lon_rad, sb.site.position.lon_rad, "lon");
  expect_rel(sa.site.position.height_m, sb.site.position.height_m, "height");
  expect_rel(sa.site.heading_rad, sb.site.heading_rad, "heading");
  expect_rel(sa.site.pitch_rad, sb.site.pitch_rad, "pitch");
  expect_rel(sa.site.roll_rad, sb.site.roll_rad, "roll");
  EXPECT_EQ(sa.scheme.name, sb.scheme.name);
  expect_rel(sa.scheme.start_dwell_s, sb.scheme.start_dwell_s, "start_dwell_s");
  EXPECT_EQ(sa.scheme.repeat, sb.scheme.repeat);
  EXPECT_EQ(sa.scheme.servo.shape, sb.scheme.servo.shape);
  expect_rel(sa.scheme.servo.jerk_time_s, sb.scheme.servo.jerk_time_s, "jerk_time_s");
  expect_rel(sa.scheme.servo.time_constant_s, sb.scheme.servo.time_constant_s, "time_constant_s");
  ASSERT_EQ(sa.scheme.segments.size(), sb.scheme.segments.size());
  for (std::size_t i = 0; i < sa.scheme.segments.size(); ++i) {
    const auto &x = sa.scheme.segments[i], &y = sb.scheme.segments[i];
    const std::string w = "segment " + std::to_string(i);
    EXPECT_EQ(x.axis, y.axis) << w;
    expect_rel(x.angle_rad, y.angle_rad, w + " angle");
    expect_rel(x.rate_rad_s, y.rate_rad_s, w + " rate");
    expect_rel(x.accel_rad_s2, y.accel_rad_s2, w + " accel");
    expect_rel(x.dwell_s, y.dwell_s, w + " dwell");
  }
  expect_same_imu(sa.truth, sb.truth, "truth");
  expect_same_imu(a.prior, b.prior, "prior");
  const auto &na = sa.noise, &nb = sb.noise;
  const double va[] = {na.gyro_arw,
                       na.gyro_bias_instability,
                       na.gyro_bias_corr_time_s,
                       na.gyro_rate_random_walk,
                       na.accel_vrw,
                       na.accel_bias_instability,
                       na.accel_bias_corr_time_s,
                       na.accel_random_walk,
                       na.encoder_resolution_rad};
  const double vb[] = {nb.gyro_arw,
                       nb.gyro_bias_instability,
                       nb.gyro_bias_corr_time_s,
                       nb.gyro_rate_random_walk,
                       nb.accel_vrw,
                       nb.accel_bias_instability,
                       nb.accel_bias_corr_time_s,
                       nb.accel_random_walk,
                       nb.encoder_resolution_rad};
  for (int i = 0; i < 9; ++i) expect_rel(va[i], vb[i], "noise[" + std::to_string(i) + "]");
  expect_rel(sa.bump.start_s, sb.bump.start_s, "bump.start_s");
  expect_rel(sa.bump.duration_s, sb.bump.duration_s, "bump.duration_s");
  expect_rel(sa.bump.ramp_s, sb.bump.ramp_s, "bump.ramp_s");
  expect_rel(sa.bump.speed_m_s, sb.bump.speed_m_s, "bump.speed_m_s");
  expect_rel(sa.bump.direction_n, sb.bump.direction_n, "bump.direction");
  EXPECT_EQ(a.nav.vertical.mode, b.nav.vertical.mode);
  expect_rel(a.nav.vertical.reference_height_m, b.nav.vertical.reference_height_m, "reference_height");
  expect_rel(a.nav.vertical.loop_period_s, b.nav.vertical.loop_period_s, "loop_period");
  expect_rel(a.nav.initial.attitude_error_rad, b.nav.initial.attitude_error_rad, "initial attitude");
  expect_rel(a.nav.initial.velocity_error_m_s, b.nav.initial.velocity_error_m_s, "initial velocity");
  expect_rel(a.nav.initial.position_error_m, b.nav.initial.position_error_m, "initial position");
}

const char* kMinimal =
    "name: minimal\n"
    "run: {rate_hz: 100, duration_s: 60}\n"
    "site: {latitude_deg: 45, longitude_deg: 7}\n"
    "rotation:\n"
    "  segments: []\n";

// ---- shipped scenarios ----------------------------------------------------------------------

TEST(ShippedConfigs, EveryFileLoadsAndIsNamedAfterIt) {
  const auto files = shipped_configs();
  ASSERT_GE(files.size(), 3u);
  for (const auto& f : files) {
    SCOPED_TRACE(f);
    Scenario s;
    ASSERT_NO_THROW(s = load_scenario(f));
    EXPECT_EQ(s.name, std::filesystem::path(f).stem().string());
    EXPECT_EQ(s.source_path, f);
    EXPECT_FALSE(s.sim.scheme.segments.empty());
  }
}

TEST(ShippedConfigs, Zhang2015UnitsAreConverted) {
  const Scenario s = load_scenario(source("config/zhang2015.yaml"));
  EXPECT_EQ(s.sim.rate_hz, 20.0);
  EXPECT_EQ(s.sim.duration_s, 3600.0);
  EXPECT_EQ(s.sim.seed, 1u);
  EXPECT_NEAR(s.sim.site.position.lat_rad, 39.98 * units::kDegToRad, 1e-15);
  EXPECT_NEAR(s.sim.site.position.lon_rad, 116.34 * units::kDegToRad, 1e-15);
  EXPECT_EQ(s.sim.site.position.height_m, 50.0);
  // residuals (truth − prior) of the paper
  EXPECT_NEAR(s.sim.truth.install.beta_ax - s.prior.install.beta_ax, -5.5 * units::kArcsecToRad, 1e-15);
  EXPECT_NEAR(s.sim.truth.install.beta_ay - s.prior.install.beta_ay, 12.3 * units::kArcsecToRad, 1e-15);
  EXPECT_NEAR(s.sim.truth.install.alpha_ax - s.prior.install.alpha_ax, 0.0, 1e-15);
  EXPECT_NEAR(s.sim.truth.gyro_bias.x(), 0.03 * units::kDegPerHourToRadPerS, 1e-20);
  EXPECT_NEAR(s.sim.truth.gyro_bias.y(), -0.03 * units::kDegPerHourToRadPerS, 1e-20);
  EXPECT_NEAR(s.sim.truth.accel_bias.x(), 50 * 9.80665e-6, 1e-18);
  EXPECT_NEAR(s.sim.truth.accel_bias.y(), -50 * 9.80665e-6, 1e-18);
  EXPECT_TRUE(s.sim.truth.lever_arm[0].isZero());
  EXPECT_NEAR((s.sim.truth.lever_arm[1] - Eigen::Vector3d(0, 0.015, -0.010)).norm(), 0.0, 1e-17);
  EXPECT_NEAR((s.sim.truth.lever_arm[2] - Eigen::Vector3d(0, -0.012, 0.022)).norm(), 0.0, 1e-17);
  EXPECT_TRUE(s.prior.gyro_scale_misalignment.isZero());
  // noise
  EXPECT_NEAR(s.sim.noise.gyro_arw, 0.002 * units::kDegToRad / 60.0, 1e-20);
  EXPECT_NEAR(s.sim.noise.gyro_bias_instability, 0.003 * units::kDegPerHourToRadPerS, 1e-20);
  EXPECT_NEAR(s.sim.noise.accel_vrw, 8 * units::kMicroGToMPerS2, 1e-18);
  EXPECT_NEAR(s.sim.noise.accel_bias_instability, 2 * units::kMicroGToMPerS2, 1e-18);
  EXPECT_EQ(s.sim.noise.gyro_rate_random_walk, 0.0);
  EXPECT_EQ(s.sim.noise.gyro_bias_corr_time_s, 3600.0);
  // rotation: 9 alternating + 1 Z turns, an X flip, the same again, the flip back
  const auto& seg = s.sim.scheme.segments;
  EXPECT_EQ(s.sim.scheme.name, "zhang2015");
  EXPECT_EQ(s.sim.scheme.start_dwell_s, 10.0);
  EXPECT_EQ(s.sim.scheme.repeat, 0);
  ASSERT_EQ(seg.size(), 22u);
  for (int half = 0; half < 2; ++half) {
    for (int k = 0; k < 10; ++k) {
      const auto& z = seg[11 * half + k];
      EXPECT_EQ(z.axis, rins::rotation::Axis::Z);
      EXPECT_NEAR(z.angle_rad, (k % 2 == 0 ? 1.0 : -1.0) * 2.0 * std::numbers::pi, 1e-15) << k;
      EXPECT_NEAR(z.rate_rad_s, 6 * units::kDegToRad, 1e-17);
      EXPECT_NEAR(z.accel_rad_s2, 6 * units::kDegToRad, 1e-17);
      EXPECT_EQ(z.dwell_s, k == 9 ? 5.0 : 0.0);
    }
    const auto& x = seg[11 * half + 10];
    EXPECT_EQ(x.axis, rins::rotation::Axis::X);
    EXPECT_NEAR(x.angle_rad, (half == 0 ? 1.0 : -1.0) * std::numbers::pi, 1e-15);
    EXPECT_NEAR(x.rate_rad_s, 30 * units::kDegToRad, 1e-16);
  }
  EXPECT_EQ(s.nav.vertical.mode, rins::nav::VerticalChannel::Mode::ReferenceHeight);
  EXPECT_EQ(s.nav.vertical.reference_height_m, 50.0);
  EXPECT_EQ(s.nav.vertical.loop_period_s, 100.0);
  EXPECT_FALSE(s.sim.bump.active());
}

TEST(ShippedConfigs, XLockedTurnsOnlyZ) {
  const Scenario s = load_scenario(source("config/zhang2015-x-locked.yaml"));
  ASSERT_EQ(s.sim.scheme.segments.size(), 10u);
  for (std::size_t k = 0; k < 10; ++k) {
    EXPECT_EQ(s.sim.scheme.segments[k].axis, rins::rotation::Axis::Z);
    EXPECT_GT(s.sim.scheme.segments[k].angle_rad * (k % 2 == 0 ? 1 : -1), 0.0);
  }
  const Scenario paper = load_scenario(source("config/zhang2015.yaml"));
  expect_same_imu(s.sim.truth, paper.sim.truth, "truth");
  expect_same_imu(s.prior, paper.prior, "prior");
}

TEST(ShippedConfigs, FullSizeEffectHasEveryComponent) {
  const Scenario s = load_scenario(source("config/zhang2015-full-size-effect.yaml"));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double r = std::abs(s.sim.truth.lever_arm[i][j]);
      EXPECT_GE(r, 0.005 - 1e-12) << i << j;
      EXPECT_LE(r, 0.030) << i << j;
    }
  const auto &t = s.sim.truth.install, &p = s.prior.install;
  const double residual[] = {t.beta_ax - p.beta_ax,   t.beta_ay - p.beta_ay,     t.alpha_ax - p.alpha_ax,
                             t.alpha_ay - p.alpha_ay, t.delta_azx - p.delta_azx, t.delta_azy - p.delta_azy};
  for (double r : residual) {
    EXPECT_GE(std::abs(r), 1.0 * units::kArcsecToRad);
    EXPECT_LE(std::abs(r), 20.0 * units::kArcsecToRad);
  }
  EXPECT_NEAR(residual[0], -5.5 * units::kArcsecToRad, 1e-15);
}

// ---- defaults, expansion, round trip --------------------------------------------------------

TEST(Schema, DefaultsOfAMinimalDocument) {
  const Scenario s = parse_scenario(kMinimal, "minimal.yaml");
  EXPECT_EQ(s.description, "");
  EXPECT_EQ(s.sim.seed, 1u);
  EXPECT_EQ(s.sim.site.position.height_m, 0.0);
  EXPECT_EQ(s.sim.scheme.name, "minimal");
  EXPECT_TRUE(s.sim.scheme.segments.empty());  // a fixed IMU
  EXPECT_EQ(s.sim.noise.gyro_arw, 0.0);
  EXPECT_EQ(s.sim.noise.accel_bias_corr_time_s, 3600.0);
  EXPECT_EQ(s.sim.bump.ramp_s, 0.5);
  EXPECT_EQ(s.sim.bump.direction_n, Eigen::Vector3d::UnitX());
  EXPECT_TRUE(s.sim.truth.accel_bias.isZero());
  EXPECT_EQ(s.nav.vertical.mode, rins::nav::VerticalChannel::Mode::ReferenceHeight);
  EXPECT_EQ(s.nav.vertical.loop_period_s, 100.0);
  EXPECT_TRUE(s.source_path.empty());
}

TEST(Schema, TimesAndAlternateExpand) {
  const std::string doc = std::string(kMinimal).replace(
      std::string(kMinimal).find("[]"), 2,
      "\n    - {axis: x, angle_deg: -90, rate_deg_s: 10, accel_deg_s2: 20, dwell_s: 2, times: 3, alternate: true}"
      "\n    - {axis: z, angle_deg: 45, rate_deg_s: 10, accel_deg_s2: 20, times: 2}"
      "\n    - {axis: z, angle_deg: 30, rate_deg_s: 10, accel_deg_s2: 20}");
  const Scenario s = parse_scenario(doc, "t.yaml");
  const auto& seg = s.sim.scheme.segments;
  ASSERT_EQ(seg.size(), 6u);
  const double expected_deg[] = {-90, 90, -90, 45, 45, 30};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(seg[i].angle_rad, expected_deg[i] * units::kDegToRad, 1e-15) << i;
  EXPECT_EQ(seg[1].dwell_s, 2.0);
  EXPECT_EQ(seg[4].dwell_s, 0.0);
  EXPECT_EQ(seg[1].axis, rins::rotation::Axis::X);
  EXPECT_NEAR(seg[0].accel_rad_s2, 20 * units::kDegToRad, 1e-16);
}

TEST(Schema, ToYamlRoundTripsEveryShippedConfig) {
  for (const auto& f : shipped_configs()) {
    SCOPED_TRACE(f);
    const Scenario s = load_scenario(f);
    const std::string text = to_yaml(s);
    EXPECT_NE(text.find("# Resolved configuration"), std::string::npos);
    EXPECT_EQ(text.find("times:"), std::string::npos);  // expanded
    EXPECT_EQ(text.find("alternate:"), std::string::npos);
    Scenario back = parse_scenario(text, "resolved.yaml");
    expect_same(s, back);
    back.source_path = s.source_path;
    EXPECT_EQ(to_yaml(back), text);  // a fixed point
  }
}

TEST(Schema, ToYamlRoundTripsUnusualValues) {
  Scenario s = parse_scenario(kMinimal, "minimal.yaml");
  s.name = "true";  // strings that look like other YAML types
  s.description = "a: b # not a comment\nsecond line, 'quoted' \"too\"";
  s.sim.seed = 18446744073709551615ull;
  s.sim.site.position.lat_rad = -89.9999 * units::kDegToRad;
  s.sim.site.position.lon_rad = 359.5 * units::kDegToRad;
  s.sim.site.heading_rad = 0.1234567890123;
  s.sim.scheme.name = "null";
  s.sim.scheme.repeat = 3;
  s.sim.scheme.servo = {rins::rotation::TurnShape::SCurve, 0.0375, 0.0123};
  s.sim.scheme.segments = {{rins::rotation::Axis::X, -1e-7, 10.0, 7e-3, 1e-9},
                           {rins::rotation::Axis::Z, 3.0, 0.1, 0.2, 0.0}};
  s.sim.truth.gyro_scale_misalignment << 1e-6, -2e-5, 3.3e-7, 4e-6, 5e-6, -6e-6, 7e-6, 8e-6, 9e-6;
  s.sim.truth.accel_bias << 1e-300, -1e-4, 2.5e-3;
  s.sim.truth.accel_scale << 3e-5, -5e-5, 8.000000001e-5;
  s.prior.accel_scale << -1e-7, 0.0, 2e-6;
  s.prior.install.delta_azy = -3.14e-5;
  s.prior.lever_arm[2] << 0.0011, -0.0022, 0.0333;
  s.sim.noise.gyro_rate_random_walk = 1.7e-9;
  s.sim.noise.accel_random_walk = 2.3e-7;
  s.sim.noise.encoder_resolution_rad = 1e-6;
  s.sim.bump = {100.0, 2.0, 0.25, -0.05, Eigen::Vector3d(0, 3, 4)};
  s.nav.vertical.mode = rins::nav::VerticalChannel::Mode::Free;
  s.nav.vertical.loop_period_s = 250.0;
  s.nav.initial.attitude_error_rad << 1e-5, -2e-5, 3e-4;
  s.nav.initial.velocity_error_m_s << 0.01, 0, -0.02;
  s.nav.initial.position_error_m << 1, 2, 3;
  const Scenario back = parse_scenario(to_yaml(s), "resolved.yaml");
  expect_same(s, back);
}

TEST(Schema, WriteResolvedWritesAFileThatLoads) {
  const Scenario s = load_scenario(source("config/zhang2015.yaml"));
  const std::string path = (std::filesystem::temp_directory_path() / "rins_test_config_resolved.yaml").string();
  rins::config::write_resolved(s, path);
  const Scenario back = load_scenario(path);
  expect_same(s, back);
  std::filesystem::remove(path);
  EXPECT_THROW(rins::config::write_resolved(s, "/nonexistent-dir/x.yaml"), std::runtime_error);
}

// ---- bad input: one case per kind of error ----------------------------------------------------

struct BadCase {
  const char* name;
  std::string yaml;
  int line;  ///< expected 1-based line
  const char* key;
  const char* reason;
};

std::ostream& operator<<(std::ostream& os, const BadCase& c) { return os << c.name; }

BadCase edit(const char* name, const std::string& from, const std::string& to, const std::string& at, const char* key,
             const char* reason) {
  const std::string y = edited(from, to);
  return {name, y, line_of(y, at), key, reason};
}

std::vector<BadCase> bad_cases() {
  const std::string seg0 = "{axis: z, angle_deg: 360, rate_deg_s: 6,";
  return {
      edit("UnknownTopLevelKey", "nav:\n", "smoother:\n  gain: 1\nnav:\n", "smoother:", "smoother",
           "unknown key; allowed keys: name, description, run, site, rotation, truth, prior, noise, bump, nav, filter"),
      edit("UnknownNestedKey", "bias_ug: [50", "bias_uq: [50", "bias_uq", "truth.accel.bias_uq",
           "unknown key (did you mean 'bias_ug'?)"),
      edit("UnknownSegmentKey", "dwell_s: 0, times: 9", "dwel_s: 0, times: 9", "dwel_s", "rotation.segments[0].dwel_s",
           "unknown key (did you mean 'dwell_s'?)"),
      edit("DuplicateKey", "  seed: 1\n", "  seed: 1\n  seed: 2\n", "seed: 2", "run.seed", "duplicate key"),
      edit("NegativeSigma", "gyro_arw_deg_per_sqrt_h: 0.002", "gyro_arw_deg_per_sqrt_h: -1", "gyro_arw",
           "noise.gyro_arw_deg_per_sqrt_h",
           "must lie in [0, 10] (deg/sqrt(h); 0 = off), got -1"),
      edit("NaN", "rate_hz: 20", "rate_hz: .nan", "rate_hz", "run.rate_hz", "must be a finite number, got .nan"),
      edit("Inf", "accel_bias_instability_ug: 2", "accel_bias_instability_ug: .inf", "accel_bias_instability_ug",
           "noise.accel_bias_instability_ug", "must be a finite number, got .inf"),
      edit("NaNInList", "bias_ug: [50, -50, 50]", "bias_ug: [50, .NaN, 50]", "bias_ug", "truth.accel.bias_ug[1]",
           "must be a finite number"),
      edit("MissingRequiredKey", "  latitude_deg: 39.98\n", "", "longitude_deg", "site.latitude_deg",
           "missing required key"),
      edit("MissingRequiredSegmentKey", "{axis: x, angle_deg: 180, rate_deg_s: 30, ", "{axis: x, angle_deg: 180, ",
           "angle_deg: 180", "rotation.segments[2].rate_deg_s", "missing required key"),
      {"MissingName", "run: {rate_hz: 1, duration_s: 1}\n", 1, "name", "missing required key"},
      edit("MissingSection", "run:\n  rate_hz: 20\n  duration_s: 3600\n  seed: 1\n", "", "name:", "run",
           "missing required key"),
      edit("EmptyValue", "height_m: 50", "height_m:", "height_m", "site.height_m", "expected a number, got nothing"),
      edit("EmptySection", "run:\n  rate_hz: 20\n  duration_s: 3600\n  seed: 1\n", "run:\n", "run:", "run.rate_hz",
           "missing required key"),
      edit("WrongTypeString", "height_m: 50", "height_m: fifty", "height_m", "site.height_m",
           "expected a number, got 'fifty'"),
      edit("WrongTypeQuotedNumber", "duration_s: 3600", "duration_s: \"3600\"", "duration_s", "run.duration_s",
           "expected a number, got the quoted string \"3600\""),
      edit("ScalarForList", "bias_ug: [50, -50, 50]", "bias_ug: 50", "bias_ug: 50", "truth.accel.bias_ug",
           "expected a list of 3 numbers, got '50'"),
      edit("MapForNumber", "rate_hz: 20", "rate_hz: {value: 20}", "rate_hz", "run.rate_hz",
           "expected a number, got a map"),
      edit("WrongListLength", "bias_ug: [50, -50, 50]", "bias_ug: [50, -50]", "bias_ug", "truth.accel.bias_ug",
           "expected a list of 3 numbers, got a list of 2"),
      edit("WrongMatrixShape", "bias_deg_per_h: [0.03, -0.03, 0.03]\n",
           "bias_deg_per_h: [0.03, -0.03, 0.03]\n    scale_misalignment_ppm: [[1, 0, 0], [0, 1, 0], [0, 1]]\n",
           "scale_misalignment_ppm", "truth.gyro.scale_misalignment_ppm[2]",
           "expected a list of 3 numbers, got a list of 2"),
      edit("SectionNotAMap", "site:                       # Beihang University, Beijing\n  latitude_deg: 39.98\n",
           "site: 39.98\nsite_:\n  latitude_deg: 39.98\n", "site: 39.98", "site",
           "expected a map of keys, got '39.98'"),
      edit("ZeroRate", seg0, "{axis: z, angle_deg: 360, rate_deg_s: 0,", "rate_deg_s: 0",
           "rotation.segments[0].rate_deg_s", "must lie in (0, 1000] (a gimbal rate up to 1000 deg/s), got 0"),
      edit("NegativeAcceleration", "accel_deg_s2: 30, dwell_s: 5}", "accel_deg_s2: -30, dwell_s: 5}",
           "accel_deg_s2: -30", "rotation.segments[2].accel_deg_s2", "must lie in (0, 10000] (up to 10000 deg/s^2), got -30"),
      edit("ZeroAngle", seg0, "{axis: z, angle_deg: 0, rate_deg_s: 6,", "angle_deg: 0",
           "rotation.segments[0].angle_deg", "and not be 0"),
      // bounds from physics on every number (config/README.md): the probe's values
      edit("HugeRate", "rate_hz: 20", "rate_hz: 1e308", "rate_hz", "run.rate_hz",
           "must lie in [1, 10000] (an IMU sample rate of 1 Hz to 10 kHz), got 1e308"),
      edit("TinyRate", "rate_hz: 20", "rate_hz: 1e-300", "rate_hz", "run.rate_hz", "must lie in [1, 10000]"),
      edit("HugeDuration", "duration_s: 3600", "duration_s: 1e308", "duration_s", "run.duration_s",
           "must lie in (0, 2678400] (up to 31 days), got 1e308"),
      edit("HugeHeight", "height_m: 50", "height_m: 1e308", "height_m", "site.height_m", "must lie in [-12000, 50000]"),
      edit("HugeBias", "bias_ug: [50, -50, 50]", "bias_ug: [50, -50, 1e308]", "bias_ug", "truth.accel.bias_ug[2]",
           "must lie in [-100000, 100000] (up to 0.1 g), got 1e308"),
      edit("HugeLeverArm", "y: [0, 15, -10]", "y: [0, 15e9, -10]", "y: [0", "truth.accel.lever_arm_mm.y[1]",
           "must lie in [-1000, 1000]"),
      edit("HugeAccelScale", "bias_ug: [50, -50, 50]", "bias_ug: [50, -50, 50]\n    scale_ppm: [30, -2e5, 80]",
           "scale_ppm", "truth.accel.scale_ppm[1]", "must lie in [-100000, 100000] (up to 10 %), got -2e5"),
      edit("HugeInstallation", "beta_ax: 14.5, beta_ay: -27.7", "beta_ax: 1e308, beta_ay: -27.7", "beta_ax: 1e308",
           "truth.accel.installation_arcsec.beta_ax", "must lie in [-3600, 3600]"),
      edit("TinyZuptSigma", "zupt_sigma_mm_s: 0.001", "zupt_sigma_mm_s: 1e-300", "zupt_sigma_mm_s",
           "filter.zupt_sigma_mm_s", "must lie in [1e-06, 1000000], got 1e-300"),
      edit("HugeInitialSigma", "dbeta_arcsec: 30", "dbeta_arcsec: 1e308", "dbeta_arcsec",
           "filter.initial_sigma.dbeta_arcsec", "must lie in [0.001, 3600]"),
      edit("HugeRepeat", "repeat: 0", "repeat: 1000000000", "repeat: 1000000000", "rotation.repeat",
           "must be an integer in [0, 1000000]"),
      // one rule for numbers a double cannot hold: an underflow to zero and a subnormal alike
      edit("UnderflowToZero", "height_m: 50", "height_m: 1e-400", "height_m", "site.height_m",
           "the number 1e-400 is out of the range of a double (overflow, or an underflow below 2.2250738585072014e-308; write 0 for zero)"),
      edit("Subnormal", "height_m: 50", "height_m: 4e-320", "height_m", "site.height_m",
           "the number 4e-320 is out of the range of a double (overflow, or an underflow below 2.2250738585072014e-308; write 0 for zero)"),
      edit("Overflow", "height_m: 50", "height_m: 1e400", "height_m", "site.height_m",
           "the number 1e400 is out of the range of a double"),
      edit("BadAxis", "{axis: x, angle_deg: 180", "{axis: y, angle_deg: 180", "axis: y", "rotation.segments[2].axis",
           "must be one of: x, z; got 'y'"),
      edit("LagTooLong", "  segments:\n", "  servo: {time_constant_ms: 60}\n  segments:\n", "servo:",
           "rotation.servo.time_constant_ms", "must lie in [0, 50] (first-order lag of the gimbal rate; 0 = the command exactly), got 60"),
      edit("BadTurnShape", "  segments:\n", "  servo: {turn_shape: sine}\n  segments:\n", "servo:",
           "rotation.servo.turn_shape", "must be one of: trapezoid, s_curve; got 'sine'"),
      edit("SCurveWithoutJerkTime", "  segments:\n", "  servo: {turn_shape: s_curve}\n  segments:\n", "servo:",
           "rotation.servo.jerk_time_ms", "must be > 0 for turn_shape: s_curve"),
      edit("ZeroTimes", "times: 9", "times: 0", "times: 0", "rotation.segments[0].times",
           "must be an integer in [1, 100000], got 0"),
      edit("FractionalTimes", "times: 9", "times: 2.5", "times: 2.5", "rotation.segments[0].times",
           "expected an integer, got '2.5'"),
      edit("BadAlternate", "alternate: true", "alternate: maybe", "alternate: maybe", "rotation.segments[0].alternate",
           "expected true or false"),
      edit("NegativeSeed", "seed: 1", "seed: -3", "seed", "run.seed",
           "must be an integer in [0, 18446744073709551615], got -3"),
      edit("SegmentsNotAList", "  segments:\n", "  segments: 5\n  segments_:\n", "segments: 5", "rotation.segments",
           "expected a list of segments"),
      edit("ZeroDuration", "duration_s: 3600", "duration_s: 0", "duration_s", "run.duration_s", "must lie in (0, 2678400] (up to 31 days), got 0"),
      edit("LatitudeOutOfRange", "latitude_deg: 39.98", "latitude_deg: 90", "latitude_deg", "site.latitude_deg",
           "must lie in [-89.9999, 89.9999] (the local-level mechanization is singular at the poles), got 90"),
      edit("BadVerticalChannel", "vertical_channel: reference_height", "vertical_channel: damped", "vertical_channel",
           "nav.vertical_channel", "must be one of: reference_height, free; got 'damped'"),
      edit("ZeroLoopPeriod", "vertical_loop_period_s: 100", "vertical_loop_period_s: 0", "vertical_loop_period_s",
           "nav.vertical_loop_period_s", "must lie in [1, 1000000], got 0"),
      edit("ZeroBumpDirection", "nav:\n",
           "bump: {start_s: 60, duration_s: 2, speed_m_s: 0.1, direction_enu: [0, 0, 0]}\nnav:\n",
           "bump:", "bump.direction_enu", "must have a non-zero norm"),
      edit("EmptyName", "name: zhang2015\n", "name: \"\"\n", "name:", "name", "must not be empty"),
      edit("SyntaxError", "bias_ug: [50, -50, 50]", "bias_ug: [50, -50, 50]]", "bias_ug", "YAML syntax error", ""),
      edit("SyntaxErrorMapValue", "rate_hz: 20", "rate_hz: 20: 3", "rate_hz", "YAML syntax error", "illegal map value"),
      {"NotAMap", "- just\n- a list\n", 1, "(top level)", "expected a map of keys, got a list of 2"},
  };
}

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, IsRejectedWithFileLineKeyAndReason) {
  const BadCase& c = GetParam();
  try {
    parse_scenario(c.yaml, "bad.yaml");
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    const std::string where = "bad.yaml:" + std::to_string(c.line) + ": ";
    EXPECT_EQ(msg.rfind(where, 0), 0u) << msg << "\n  expected to start with: " << where;
    EXPECT_NE(msg.find(std::string(": ") + c.key + (std::string(c.key).starts_with("YAML") ? "" : ": ")),
              std::string::npos)
        << msg;
    EXPECT_NE(msg.find(c.reason), std::string::npos) << msg << "\n  expected reason: " << c.reason;
  }
}

INSTANTIATE_TEST_SUITE_P(Config, BadInput, ::testing::ValuesIn(bad_cases()),
                         [](const ::testing::TestParamInfo<BadCase>& info) { return std::string(info.param.name); });

// A file cut short (a copy that stopped) must not load as a shorter, complete scenario: every cut
// inside rotation.segments — where the rest would silently default to zero — is refused, naming
// the last line. (A cut at a line end is indistinguishable from a short file and not refused.)
Scenario load_text(const std::string& text, const std::string& path) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  return load_scenario(path);
}

TEST(BadInput, TruncatedInsideAStructureIsRefused) {
  const std::string text = zhang_text();
  const std::string path = ::testing::TempDir() + "rins_cut.yaml";
  const std::size_t begin = text.find("  segments:");
  const std::size_t end = text.find("\ntruth:");
  ASSERT_NE(begin, std::string::npos);
  ASSERT_NE(end, std::string::npos);
  int cuts = 0;
  for (std::size_t n = begin + 1; n <= end; ++n) {
    const std::string cut = text.substr(0, n);
    if (cut.back() == '\n') continue;
    ++cuts;
    const int last_line = static_cast<int>(std::count(cut.begin(), cut.end(), '\n')) + 1;
    try {
      load_text(cut, path);
      ADD_FAILURE() << "accepted a file cut after byte " << n << ": ..." << cut.substr(cut.size() - 40);
    } catch (const ConfigError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(path + ":" + std::to_string(last_line) + ": the file ends inside a structure", 0), 0u)
          << msg;
    }
  }
  EXPECT_GT(cuts, 500);
  // the same text with its final newline, or a top-level last line without one, loads
  EXPECT_NO_THROW(load_text(text.substr(0, end + 1), path));
  EXPECT_NO_THROW(load_text(text + "bump: {duration_s: 0}", path));
  // parse_scenario takes text from a program (an emitter's output has no final newline)
  EXPECT_NO_THROW(parse_scenario(text.substr(0, end), "in-memory"));
  std::remove(path.c_str());
}

TEST(BadInput, MissingFileIsNamed) {
  const std::string path = source("config/does-not-exist.yaml");
  try {
    load_scenario(path);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
}

TEST(BadInput, ErrorsFromAFileNameTheFile) {
  const std::string path = (std::filesystem::temp_directory_path() / "rins_test_config_bad.yaml").string();
  std::ofstream(path) << edited("rate_deg_s: 30", "rate_deg_s: -30");
  try {
    load_scenario(path);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ":" + std::to_string(line_of(zhang_text(), "rate_deg_s: 30")) +
                                              ": rotation.segments[2].rate_deg_s: must lie in (0, 1000]",
                                          0),
              0u)
        << e.what();
  }
  std::filesystem::remove(path);
}

}  // namespace
