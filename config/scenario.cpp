// Scenario files (config/*.yaml): parsing with validation, and the resolved configuration.
//
// The schema is written once, as function templates over a "visitor": the Reader walks a YAML
// document (converting units to SI, checking types and ranges, recording which keys it asked
// for so that unknown keys are reported), the Writer emits the same keys back in the file's
// units. A new section is one `v.section("name", ...)` call in `scenario_schema`.

#include "config/scenario.hpp"
#include "models/units.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

namespace rins::config {
namespace {

// ---- units: SI value = file value * unit --------------------------------------------------

// ---- value constraints ----------------------------------------------------------------------
// Every number has bounds chosen from physics, in the file's units (config/README.md lists them):
// wide enough for any real system, narrow enough that nothing downstream overflows, underflows
// or allocates without end. A bound is closed unless `*_open`; `nonzero` excludes 0 as well.
struct Check {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool nonzero = false;
  const char* why = "";  ///< appended to the message: what the bound stands for

  bool ok(double v) const {
    if (nonzero && v == 0.0) return false;
    return (lo_open ? v > lo : v >= lo) && v <= hi;
  }
  std::string reason() const {
    std::string r = std::string("must lie in ") + (lo_open ? "(" : "[") + bound_text(lo) + ", " + bound_text(hi) + "]";
    if (nonzero) r += " and not be 0";
    if (*why != '\0') r += std::string(" (") + why + ")";
    return r;
  }
  static std::string bound_text(double v) {
    if (std::abs(v) < 1e9 && v == std::trunc(v)) return std::to_string(static_cast<long long>(v));
    std::array<char, 40> buf{};
    return std::string(buf.data(), std::to_chars(buf.data(), buf.data() + buf.size(), v).ptr);
  }
};
/// [lo, hi]
constexpr Check within(double lo, double hi, const char* why = "") { return {lo, hi, false, false, why}; }
/// (lo, hi]
constexpr Check above(double lo, double hi, const char* why = "") { return {lo, hi, true, false, why}; }
/// [-m, m]
constexpr Check magnitude(double m, const char* why = "") { return {-m, m, false, false, why}; }
/// [-m, m] without 0
constexpr Check nonzero_magnitude(double m, const char* why = "") { return {-m, m, false, true, why}; }

// Shared bounds (file units).
constexpr Check kAny{};
constexpr Check kDurationS = within(0.0, kMaxDurationS, "up to 31 days");
constexpr Check kInstallationArcsec = magnitude(3600.0, "a residual installation angle of the small-angle model, up to 1 deg");
constexpr Check kLeverArmMm = magnitude(1000.0, "an accelerometer within 1 m of the rotation centre");
constexpr Check kGyroBiasDegPerH = magnitude(3600.0, "up to 1 deg/s, beyond the worst MEMS gyro");
constexpr Check kScaleMisalignmentPpm = magnitude(1e5, "up to 10 %");
constexpr Check kAccelBiasUg = magnitude(1e5, "up to 0.1 g");
constexpr Check kCorrTimeS = within(0.01, 1e8, "0.01 s to 3 years");
constexpr Check kGyroArw = within(0.0, 10.0, "deg/sqrt(h); 0 = off");
constexpr Check kGyroBiasSigma = within(0.0, 3600.0, "deg/h; 0 = off");
constexpr Check kGyroRrw = within(0.0, 1000.0, "deg/h/sqrt(h); 0 = off");
constexpr Check kAccelVrw = within(0.0, 1e5, "ug/sqrt(Hz); 0 = off");
constexpr Check kAccelBiasSigma = within(0.0, 1e5, "ug; 0 = off");
constexpr Check kAccelRw = within(0.0, 1e4, "ug/sqrt(s); 0 = off");
constexpr Check kRateHz = within(0.0, 10000.0, "Hz; 0 = every sample");
constexpr Check kLatitude = within(-89.9999, 89.9999, "the local-level mechanization is singular at the poles");
constexpr Check kLongitude = within(-180.0, 360.0);

enum class Need { Optional, Required };

/// A homogeneous group of numeric keys bound to members of one struct.
template <class S>
struct Field {
  const char* key;
  double S::*member;
  double unit;
  Check check;
};

constexpr Field<models::InstallationAngles> kInstallation[] = {
    {"beta_ax", &models::InstallationAngles::beta_ax, units::kArcsecToRad, kInstallationArcsec},
    {"beta_ay", &models::InstallationAngles::beta_ay, units::kArcsecToRad, kInstallationArcsec},
    {"alpha_ax", &models::InstallationAngles::alpha_ax, units::kArcsecToRad, kInstallationArcsec},
    {"alpha_ay", &models::InstallationAngles::alpha_ay, units::kArcsecToRad, kInstallationArcsec},
    {"delta_azx", &models::InstallationAngles::delta_azx, units::kArcsecToRad, kInstallationArcsec},
    {"delta_azy", &models::InstallationAngles::delta_azy, units::kArcsecToRad, kInstallationArcsec},
};

constexpr Field<models::ImuNoise> kNoise[] = {
    {"gyro_arw_deg_per_sqrt_h", &models::ImuNoise::gyro_arw, units::kDegToRad / 60.0, kGyroArw},
    {"gyro_bias_instability_deg_per_h", &models::ImuNoise::gyro_bias_instability, units::kDegPerHourToRadPerS, kGyroBiasSigma},
    {"gyro_bias_corr_time_s", &models::ImuNoise::gyro_bias_corr_time_s, 1.0, kCorrTimeS},
    {"gyro_rate_random_walk_deg_per_h_per_sqrt_h", &models::ImuNoise::gyro_rate_random_walk, units::kDegPerHourToRadPerS / 60.0,
     kGyroRrw},
    {"accel_vrw_ug_per_sqrt_hz", &models::ImuNoise::accel_vrw, units::kMicroGToMPerS2, kAccelVrw},
    {"accel_bias_instability_ug", &models::ImuNoise::accel_bias_instability, units::kMicroGToMPerS2, kAccelBiasSigma},
    {"accel_bias_corr_time_s", &models::ImuNoise::accel_bias_corr_time_s, 1.0, kCorrTimeS},
    {"accel_random_walk_ug_per_sqrt_s", &models::ImuNoise::accel_random_walk, units::kMicroGToMPerS2, kAccelRw},
    {"encoder_resolution_arcsec", &models::ImuNoise::encoder_resolution_rad, units::kArcsecToRad, within(0.0, 3600.0, "arcsec, a quantum up to 1 deg; 0 = ideal")},
};

constexpr Field<filter::ProcessNoise> kFilterNoise[] = {
    {"gyro_arw_deg_per_sqrt_h", &filter::ProcessNoise::gyro_arw, units::kDegToRad / 60.0, kGyroArw},
    {"accel_vrw_ug_per_sqrt_hz", &filter::ProcessNoise::accel_vrw, units::kMicroGToMPerS2, kAccelVrw},
    {"gyro_bias_rw_deg_per_h_per_sqrt_h", &filter::ProcessNoise::gyro_bias_rw, units::kDegPerHourToRadPerS / 60.0, kGyroRrw},
    {"accel_bias_rw_ug_per_sqrt_s", &filter::ProcessNoise::accel_bias_rw, units::kMicroGToMPerS2, kAccelRw},
    {"dbeta_rw_arcsec_per_sqrt_h", &filter::ProcessNoise::dbeta_rw, units::kArcsecToRad / 60.0, within(0.0, 3600.0, "arcsec/sqrt(h); 0 = a random constant")},
    {"lever_arm_rw_mm_per_sqrt_h", &filter::ProcessNoise::lever_arm_rw, units::kMmToM / 60.0, within(0.0, 1000.0, "mm/sqrt(h); 0 = a random constant")},
    {"position_rw_mm_per_sqrt_s", &filter::ProcessNoise::position_rw, units::kMmToM, within(0.0, 1e6, "mm/sqrt(s)")},
};

template <class E>
using Names = std::initializer_list<std::pair<const char*, E>>;
const Names<rotation::Axis> kAxes = {{"x", rotation::Axis::X}, {"z", rotation::Axis::Z}};
const Names<rotation::TurnShape> kTurnShapes = {{"trapezoid", rotation::TurnShape::Trapezoid},
                                                {"s_curve", rotation::TurnShape::SCurve}};
const Names<nav::VerticalChannel::Mode> kVerticalModes = {
    {"reference_height", nav::VerticalChannel::Mode::ReferenceHeight}, {"free", nav::VerticalChannel::Mode::Free}};
const Names<filter::LayoutKind> kLayouts = {{"paper", filter::LayoutKind::Paper}, {"full", filter::LayoutKind::Full}, {"full_gyro_scale", filter::LayoutKind::FullGyroScale}, {"full_scale", filter::LayoutKind::FullScale}};
constexpr const char* kXyz[] = {"x", "y", "z"};
const Names<LogMapping::Kind> kLogKinds = {{"increments", LogMapping::Kind::Increments}, {"rates", LogMapping::Kind::Rates}};
const Names<LogMapping::AngleUnit> kAngleUnits = {{"rad", LogMapping::AngleUnit::Rad},
                                                  {"deg", LogMapping::AngleUnit::Deg},
                                                  {"mrad", LogMapping::AngleUnit::Mrad},
                                                  {"arcsec", LogMapping::AngleUnit::Arcsec}};
const Names<LogMapping::AccelUnit> kAccelUnits = {{"m/s", LogMapping::AccelUnit::MPerS},
                                                  {"m/s2", LogMapping::AccelUnit::MPerS2},
                                                  {"g", LogMapping::AccelUnit::G},
                                                  {"mg", LogMapping::AccelUnit::MilliG},
                                                  {"ug", LogMapping::AccelUnit::MicroG}};
const Names<LogMapping::TimeUnit> kTimeUnits = {{"s", LogMapping::TimeUnit::S},
                                                {"ms", LogMapping::TimeUnit::Ms},
                                                {"us", LogMapping::TimeUnit::Us},
                                                {"ns", LogMapping::TimeUnit::Ns}};
constexpr int kMaxTimes = 100000;  ///< bound on `times`, against a typo expanding into billions of segments

// ---- the schema (shared by Reader and Writer) -------------------------------------------------

template <class V>
void log_mapping(V& v, LogMapping& m) {
  v.text("time", m.time);
  v.choice("time_unit", m.time_unit, kTimeUnits);
  v.num("time_offset_s", m.time_offset_s, 1.0, magnitude(1e10, "s, up to 300 years"));
  v.names("gyro", m.gyro, 3, 3);
  v.names("accel", m.accel, 3, 3);
  v.choice("kind", m.kind, kLogKinds);
  v.choice("gyro_unit", m.gyro_unit, kAngleUnits);
  v.choice("accel_unit", m.accel_unit, kAccelUnits);
  v.names("axes", m.axes, 3, 3);
  v.names("encoders", m.encoders, 0, 2);
  v.choice("encoder_unit", m.encoder_unit, kAngleUnits);
  v.require(!m.time.empty(), "time", "must name a column");
  const bool increments = m.kind == LogMapping::Kind::Increments;
  v.require(m.accel_unit != (increments ? LogMapping::AccelUnit::MPerS2 : LogMapping::AccelUnit::MPerS), "accel_unit",
            increments ? "m/s2 is a unit of specific force: increments are in m/s (or g, mg, ug: g·s)"
                       : "m/s is a unit of velocity increments: rates are in m/s2 (or g, mg, ug)");
  const auto axes = parse_axes(m.axes);
  v.require(axes.has_value(), "axes",
            "must be a proper rotation of the log's axes: three of x, y, z each once, each with an optional '-', "
            "of determinant +1 (e.g. [x, -y, -z] or [y, x, -z])");
  v.require(m.encoders.empty() || m.encoders.size() == 2, "encoders", "must be [theta_x, theta_z] columns or []");
  v.require(m.encoders.empty() || !axes || (axes->index[0] == 0 && axes->index[2] == 2), "axes",
            "with encoders, s x and z must be the log's x and z (with a sign): the gimbals turn about them; "
            "a fixed IMU (encoders: []) may permute its axes");
  std::vector<std::string> all{m.time};
  all.insert(all.end(), m.gyro.begin(), m.gyro.end());
  all.insert(all.end(), m.accel.begin(), m.accel.end());
  all.insert(all.end(), m.encoders.begin(), m.encoders.end());
  std::string duplicate, empty_key;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (all[i].empty()) empty_key = "a column name is empty";
    for (std::size_t j = 0; j < i; ++j)
      if (all[i] == all[j] && duplicate.empty()) duplicate = all[i];
  }
  v.require(empty_key.empty(), "gyro", "every column name must be non-empty");
  v.require(duplicate.empty(), "gyro", "column '" + duplicate + "' is named twice in the log section");
}

template <class V, class S, std::size_t N>
void fields(V& v, S& obj, const Field<S> (&table)[N]) {
  for (const Field<S>& f : table) v.num(f.key, obj.*f.member, f.unit, f.check);
}

template <class V>
void segment_fields(V& v, rotation::Segment& sg) {
  v.choice("axis", sg.axis, kAxes, Need::Required);
  v.num("angle_deg", sg.angle_rad, units::kDegToRad, nonzero_magnitude(36000.0, "up to 100 turns; the sign is the direction"), Need::Required);
  v.num("rate_deg_s", sg.rate_rad_s, units::kDegToRad, above(0.0, 1000.0, "a gimbal rate up to 1000 deg/s"), Need::Required);
  v.num("accel_deg_s2", sg.accel_rad_s2, units::kDegToRad, above(0.0, 1e4, "up to 10000 deg/s^2"), Need::Required);
  v.num("dwell_s", sg.dwell_s, 1.0, kDurationS);
}

template <class V>
void imu_parameters(V& v, models::ImuParameters& p) {
  v.section("gyro", [&](V& g) {
    g.vec("bias_deg_per_h", p.gyro_bias, units::kDegPerHourToRadPerS, kGyroBiasDegPerH);
    g.mat("scale_misalignment_ppm", p.gyro_scale_misalignment, units::kPpmToRatio, kScaleMisalignmentPpm);
  });
  v.section("accel", [&](V& a) {
    a.vec("bias_ug", p.accel_bias, units::kMicroGToMPerS2, kAccelBiasUg);
    a.vec("scale_ppm", p.accel_scale, units::kPpmToRatio, kScaleMisalignmentPpm);
    a.flow_section("installation_arcsec", [&](V& i) { fields(i, p.install, kInstallation); });
    a.section("lever_arm_mm", [&](V& l) {
      for (int k = 0; k < 3; ++k) l.vec(kXyz[k], p.lever_arm[k], units::kMmToM, kLeverArmMm);
    });
  });
}

template <class V>
void scenario_schema(V& v, Scenario& s) {
  models::SimulatorConfig& sim = s.sim;
  v.text("name", s.name, Need::Required);
  v.require(!s.name.empty(), "name", "must not be empty");
  v.text("description", s.description);
  v.section("run", Need::Required, [&](V& r) {
    r.num("rate_hz", sim.rate_hz, 1.0, within(1.0, 10000.0, "an IMU sample rate of 1 Hz to 10 kHz"), Need::Required);
    r.num("duration_s", sim.duration_s, 1.0, above(0.0, kMaxDurationS, "up to 31 days"), Need::Required);
    r.integer("seed", sim.seed, 0);
  });
  v.section("site", Need::Required, [&](V& r) {
    r.num("latitude_deg", sim.site.position.lat_rad, units::kDegToRad, kLatitude, Need::Required);
    r.num("longitude_deg", sim.site.position.lon_rad, units::kDegToRad, kLongitude, Need::Required);
    r.num("height_m", sim.site.position.height_m, 1.0, within(-12000.0, 50000.0, "ellipsoidal height from the deepest trench to a stratospheric balloon"));
    r.num("heading_deg", sim.site.heading_rad, units::kDegToRad, magnitude(360.0));
    r.num("pitch_deg", sim.site.pitch_rad, units::kDegToRad, magnitude(90.0));
    r.num("roll_deg", sim.site.roll_rad, units::kDegToRad, magnitude(180.0));
  });
  if constexpr (V::reading) sim.scheme.name = s.name;  // default of rotation.name
  v.section("rotation", Need::Required, [&](V& r) {
    r.text("name", sim.scheme.name);
    r.num("start_dwell_s", sim.scheme.start_dwell_s, 1.0, kDurationS);
    r.integer("repeat", sim.scheme.repeat, 0, 1000000);
    r.segments("segments", sim.scheme.segments);
    r.section("servo", [&](V& sv) {
      rotation::Servo& servo = sim.scheme.servo;
      sv.choice("turn_shape", servo.shape, kTurnShapes);
      sv.num("jerk_time_ms", servo.jerk_time_s, 1e-3, within(0.0, 10000.0, "duration of each acceleration ramp of an S-curve, up to 10 s"));
      sv.require(servo.shape != rotation::TurnShape::SCurve || servo.jerk_time_s > 0.0, "jerk_time_ms",
                 "must be > 0 for turn_shape: s_curve");
      sv.num("time_constant_ms", servo.time_constant_s, 1e-3, within(0.0, 50.0, "first-order lag of the gimbal rate; 0 = the command exactly"));
    });
  });
  v.section("truth", [&](V& r) { imu_parameters(r, sim.truth); });
  v.section("prior", [&](V& r) { imu_parameters(r, s.prior); });
  v.section("noise", [&](V& r) { fields(r, sim.noise, kNoise); });
  v.section("bump", [&](V& r) {
    r.num("start_s", sim.bump.start_s, 1.0, kDurationS);
    r.num("duration_s", sim.bump.duration_s, 1.0, kDurationS);
    r.num("ramp_s", sim.bump.ramp_s, 1.0, above(0.0, 1e4));
    r.num("speed_m_s", sim.bump.speed_m_s, 1.0, magnitude(100.0, "a motion of the base, up to 100 m/s"));
    r.vec("direction_enu", sim.bump.direction_n, 1.0, magnitude(1e6, "normalized by the simulator"));
    r.require(sim.bump.direction_n.norm() > 0.0, "direction_enu", "must have a non-zero norm");
  });
  v.section("nav", [&](V& r) {
    r.choice("vertical_channel", s.nav.vertical.mode, kVerticalModes);
    r.num("vertical_loop_period_s", s.nav.vertical.loop_period_s, 1.0, within(1.0, 1e6));
    r.section("initial", [&](V& i) {
      i.vec("attitude_error_arcsec", s.nav.initial.attitude_error_rad, units::kArcsecToRad, magnitude(36000.0, "up to 10 deg: the error model is small-angle"));
      i.vec("velocity_error_m_s", s.nav.initial.velocity_error_m_s, 1.0, magnitude(100.0));
      i.vec("position_error_m", s.nav.initial.position_error_m, 1.0, magnitude(1e5));
    });
  });
  v.section("filter", [&](V& r) {
    filter::FilterConfig& f = s.filter;
    r.choice("layout", f.layout, kLayouts);
    r.num("propagation_rate_hz", f.propagation_rate_hz, 1.0, kRateHz);
    r.num("zupt_rate_hz", f.zupt_rate_hz, 1.0, kRateHz);
    r.num("zupt_sigma_mm_s", f.zupt_sigma_m_s, units::kMmToM, within(1e-6, 1e6));
    r.num("gate_chi2", f.gate_chi2, 1.0, within(0.0, 1e6, "0 = no gate"));
    r.num("zupt_skip_accel_jump_deg_s2", f.zupt_skip_accel_jump_rad_s2, units::kDegToRad, within(0.0, 1e6, "0 = never skip"));
    r.boolean("known_position", f.known_position);
    r.num("position_sigma_m", f.position_sigma_m, 1.0, within(1e-6, 1e6));
    r.boolean("feedback", f.feedback);
    r.section("noise", [&](V& n) { fields(n, f.noise, kFilterNoise); });
    r.section("initial_sigma", [&](V& i) {
      filter::InitialSigma& is = f.initial;
      i.vec("attitude_arcsec", is.attitude, units::kArcsecToRad, within(1e-3, 36000.0));
      i.vec("velocity_m_s", is.velocity, 1.0, within(1e-9, 100.0));
      i.vec("position_m", is.position, 1.0, within(1e-6, 1e5));
      i.vec("gyro_bias_deg_per_h", is.gyro_bias, units::kDegPerHourToRadPerS, within(1e-6, 3600.0));
      i.vec("accel_bias_ug", is.accel_bias, units::kMicroGToMPerS2, within(1e-3, 1e5));
      i.num("dbeta_arcsec", is.dbeta, units::kArcsecToRad, within(1e-3, 3600.0));
      i.num("lever_arm_mm", is.lever_arm, units::kMmToM, within(1e-3, 1000.0));
      i.num("install_angle_arcsec", is.install_angle, units::kArcsecToRad, within(1e-3, 3600.0, "alpha_ax, alpha_ay, delta_azx, delta_azy (layout full)"));
      i.num("gyro_scale_ppm", is.gyro_scale, units::kPpmToRatio, within(1e-3, 1e5, "every entry of K_g (layout full)"));
      i.num("accel_scale_ppm", is.accel_scale, units::kPpmToRatio, within(1e-3, 1e5, "every accelerometer scale factor k_i (layout full_scale)"));
    });
  });
  v.section("log", [&](V& r) { log_mapping(r, s.log); });
}

// ---- Reader --------------------------------------------------------------------------------

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string describe(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing (an empty value)";
  if (n.IsSequence()) return "a list of " + std::to_string(n.size());
  if (n.IsMap()) return "a map";
  return (n.Tag() == "!" ? "the quoted string \"" : "'") + n.Scalar() + (n.Tag() == "!" ? "\"" : "'");
}

bool is_plain_scalar(const YAML::Node& n) { return n.IsScalar() && n.Tag() != "!"; }

/// True if `text` is a decimal number that a double cannot hold (std::from_chars says so for an
/// overflow and for an underflow to zero).
bool out_of_double_range(const std::string& text) {
  const char* first = text.data();
  const char* last = first + text.size();
  if (first != last && *first == '+') ++first;
  double v = 0.0;
  const auto r = std::from_chars(first, last, v);
  return r.ec == std::errc::result_out_of_range && r.ptr == last;
}

class Reader {
 public:
  static constexpr bool reading = true;

  /// `fallback` locates the map when it has no mark of its own (an empty section).
  Reader(const YAML::Node& map, std::string path, const std::string& origin, YAML::Mark fallback)
      : map_(map),
        path_(std::move(path)),
        origin_(origin),
        mark_(map.IsNull() || map.Mark().is_null() ? fallback : map.Mark()) {
    if (map_.IsDefined() && !map_.IsNull() && !map_.IsMap())
      fail(mark_, path_, "expected a map of keys, got " + describe(map_));
  }

  [[noreturn]] void fail(const YAML::Mark& m, const std::string& path, const std::string& reason) const {
    const int line = m.is_null() ? (mark_.is_null() ? 1 : mark_.line + 1) : m.line + 1;
    throw ConfigError(origin_ + ":" + std::to_string(line) + ": " + (path.empty() ? "(top level)" : path) + ": " +
                      reason);
  }

  void num(const char* key, double& out, double unit = 1.0, Check check = kAny, Need need = Need::Optional) {
    if (const auto e = lookup(key, need)) out = number(e->value, e->at, sub(key), check) * unit;
  }

  void vec(const char* key, Eigen::Vector3d& out, double unit = 1.0, Check check = kAny) {
    if (const auto e = lookup(key, Need::Optional))
      for (int i = 0; i < 3; ++i) {
        const YAML::Node item = list_item(e->value, e->at, sub(key), i);
        out[i] = number(item, item.Mark(), indexed(key, i), check) * unit;
      }
  }

  void mat(const char* key, Eigen::Matrix3d& out, double unit = 1.0, Check check = kAny) {
    const auto e = lookup(key, Need::Optional);
    if (!e) return;
    for (int i = 0; i < 3; ++i) {
      const YAML::Node row = list_item(e->value, e->at, sub(key), i, "a 3x3 list of lists (3 rows of 3 numbers)");
      for (int j = 0; j < 3; ++j) {
        const YAML::Node item = list_item(row, row.Mark(), indexed(key, i), j);
        out(i, j) = number(item, item.Mark(), indexed(key, i) + "[" + std::to_string(j) + "]", check) * unit;
      }
    }
  }

  template <class T>
  void integer(const char* key, T& out, long long min, unsigned long long max = std::numeric_limits<T>::max()) {
    const auto e = lookup(key, Need::Optional);
    if (!e) return;
    const std::string text = is_plain_scalar(e->value) ? e->value.Scalar() : std::string();
    const char* first = text.data();
    const char* last = first + text.size();
    const bool negative = !text.empty() && text[0] == '-';
    long long v = 0;
    unsigned long long u = 0;
    const auto r = negative ? std::from_chars(first, last, v) : std::from_chars(first, last, u);
    if (text.empty() || r.ptr != last || r.ec == std::errc::invalid_argument)
      fail(e->at, sub(key), "expected an integer, got " + describe(e->value));
    const bool in_range = r.ec == std::errc() &&
                          (negative ? v >= min : u <= max && (min <= 0 || u >= static_cast<unsigned long long>(min)));
    if (!in_range)
      fail(e->at, sub(key),
           "must be an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "], got " + text);
    out = negative ? static_cast<T>(v) : static_cast<T>(u);
  }

  void boolean(const char* key, bool& out) {
    if (const auto e = lookup(key, Need::Optional))
      if (!is_plain_scalar(e->value) || !YAML::convert<bool>::decode(e->value, out))
        fail(e->at, sub(key), "expected true or false, got " + describe(e->value));
  }

  void text(const char* key, std::string& out, Need need = Need::Optional) {
    if (const auto e = lookup(key, need)) {
      if (!e->value.IsScalar()) fail(e->at, sub(key), "expected a string, got " + describe(e->value));
      out = e->value.Scalar();
    }
  }

  /// A list of `min`..`max` strings (column names, axes).
  void names(const char* key, std::vector<std::string>& out, std::size_t min, std::size_t max) {
    const auto e = lookup(key, Need::Optional);
    if (!e) return;
    const std::string count = min == max ? std::to_string(min) : std::to_string(min) + " to " + std::to_string(max);
    if (!e->value.IsSequence() || e->value.size() < min || e->value.size() > max)
      fail(e->at, sub(key), "expected a list of " + count + " names, got " + describe(e->value));
    out.clear();
    for (std::size_t i = 0; i < e->value.size(); ++i) {
      const YAML::Node item = e->value[i];
      if (!item.IsScalar() || item.Scalar().empty())
        fail(item.Mark().is_null() ? e->at : item.Mark(), indexed(key, static_cast<int>(i)),
             "expected a name, got " + describe(item));
      out.push_back(item.Scalar());
    }
  }

  template <class E>
  void choice(const char* key, E& out, Names<E> names, Need need = Need::Optional) {
    const auto e = lookup(key, need);
    if (!e) return;
    for (const auto& [name, value] : names) {
      if (is_plain_scalar(e->value) && e->value.Scalar() == name) {
        out = value;
        return;
      }
    }
    std::string allowed;
    for (const auto& [name, value] : names) allowed += (allowed.empty() ? "" : ", ") + std::string(name);
    fail(e->at, sub(key), "must be one of: " + allowed + "; got " + describe(e->value));
  }

  template <class F>
  void section(const char* key, F&& body) {
    section(key, Need::Optional, body);
  }
  template <class F>
  void flow_section(const char* key, F&& body) {
    section(key, Need::Optional, body);
  }
  template <class F>
  void section(const char* key, Need need, F&& body) {
    const auto e = lookup(key, need);
    if (!e) return;
    Reader child(e->value, sub(key), origin_, e->at);
    body(child);
    child.finish();
  }

  /// rotation.segments: a list of maps; `times` and `alternate` are expanded here.
  void segments(const char* key, std::vector<rotation::Segment>& out) {
    const auto e = lookup(key, Need::Required);
    if (!e->value.IsSequence())
      fail(e->at, sub(key), "expected a list of segments ([] for a fixed IMU), got " + describe(e->value));
    out.clear();
    for (std::size_t n = 0; n < e->value.size(); ++n) {
      Reader item(e->value[n], indexed(key, static_cast<int>(n)), origin_, e->at);
      rotation::Segment sg;
      segment_fields(item, sg);
      int times = 1;
      bool alternate = false;
      item.integer("times", times, 1, kMaxTimes);
      item.boolean("alternate", alternate);
      item.finish();
      for (int r = 0; r < times; ++r) {
        out.push_back(sg);
        if (alternate && r % 2 == 1) out.back().angle_rad = -sg.angle_rad;
      }
    }
  }

  /// A check across keys, reported at `key` (or at the map when it is absent).
  void require(bool ok, const char* key, const std::string& reason) const {
    if (ok) return;
    const auto e = find(key);
    fail(e ? e->at : mark_, sub(key), reason);
  }

  /// Every key of the map must have been asked for; no key may appear twice.
  void finish() const {
    if (!map_.IsMap()) return;
    std::set<std::string> seen;
    for (auto it = map_.begin(); it != map_.end(); ++it) {
      if (!is_plain_scalar(it->first))
        fail(it->first.Mark(), path_, "keys must be plain names, got " + describe(it->first));
      const std::string k = it->first.Scalar();
      if (!seen.insert(k).second) fail(it->first.Mark(), sub(k), "duplicate key");
      if (std::find(known_.begin(), known_.end(), k) != known_.end()) continue;
      std::string allowed, best;
      std::size_t best_d = 3;  // suggest only close matches
      for (const std::string& a : known_) {
        allowed += (allowed.empty() ? "" : ", ") + a;
        if (const std::size_t d = edit_distance(k, a); d < best_d) best_d = d, best = a;
      }
      fail(it->first.Mark(), sub(k),
           "unknown key" + (best.empty() ? std::string() : " (did you mean '" + best + "'?)") +
               "; allowed keys: " + allowed);
    }
  }

 private:
  struct Entry {
    YAML::Node key, value;
    YAML::Mark at;  ///< where to report a problem with the value (the key's line if it is empty)
  };

  std::optional<Entry> find(const std::string& key) const {
    if (map_.IsMap())
      for (auto it = map_.begin(); it != map_.end(); ++it)
        if (it->first.IsScalar() && it->first.Scalar() == key)
          return Entry{it->first, it->second, it->second.IsNull() ? it->first.Mark() : it->second.Mark()};
    return std::nullopt;
  }

  /// The entry of `key` (recording it as known); nullopt if absent and optional.
  std::optional<Entry> lookup(const char* key, Need need) {
    known_.emplace_back(key);
    auto e = find(key);
    if (!e && need == Need::Required) {
      std::string hint;
      if (map_.IsMap())
        for (auto it = map_.begin(); it != map_.end() && hint.empty(); ++it)
          if (it->first.IsScalar() && edit_distance(it->first.Scalar(), key) <= 2)
            hint =
                " (is '" + it->first.Scalar() + "' on line " + std::to_string(it->first.Mark().line + 1) + " a typo?)";
      fail(mark_, sub(key), "missing required key" + hint);
    }
    return e;
  }

  double number(const YAML::Node& n, const YAML::Mark& at, const std::string& path, Check check) const {
    double v = 0.0;
    const bool decoded = is_plain_scalar(n) && YAML::convert<double>::decode(n, v);
    // One rule for what a double cannot hold: yaml-cpp refuses 1e400, reads 1e-400 as 0 and
    // 4e-320 as a subnormal that has lost its precision; all three are refused alike.
    if (is_plain_scalar(n) && (out_of_double_range(n.Scalar()) || (decoded && std::fpclassify(v) == FP_SUBNORMAL)))
      fail(at, path,
           "the number " + n.Scalar() + " is out of the range of a double (overflow, or an underflow below " +
               Check::bound_text(std::numeric_limits<double>::min()) + "; write 0 for zero)");
    if (!decoded) fail(at, path, "expected a number, got " + describe(n));
    if (!std::isfinite(v)) fail(at, path, "must be a finite number, got " + n.Scalar());
    if (!check.ok(v)) fail(at, path, check.reason() + ", got " + n.Scalar());
    return v;
  }

  YAML::Node list_item(const YAML::Node& list, const YAML::Mark& at, const std::string& path, int i,
                       const char* expected = "a list of 3 numbers") const {
    if (!list.IsSequence() || list.size() != 3)
      fail(at, path, std::string("expected ") + expected + ", got " + describe(list));
    return list[i];
  }

  std::string sub(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  std::string indexed(const std::string& key, int i) const { return sub(key) + "[" + std::to_string(i) + "]"; }

  YAML::Node map_;
  std::string path_;
  const std::string& origin_;
  YAML::Mark mark_;
  std::vector<std::string> known_;
};

// ---- Writer --------------------------------------------------------------------------------

/// The shortest text that reads back as v.
std::string shortest(double v) {
  std::array<char, 40> buf{};
  return std::string(buf.data(), std::to_chars(buf.data(), buf.data() + buf.size(), v).ptr);
}

/// The shortest decimal d for which d * unit reproduces the SI value exactly (so that 30°/s is
/// written as 30, not 29.999999999999996); else the shortest text of si / unit.
std::string format(double si, double unit) {
  const double v = si / unit;
  std::array<char, 40> buf{};
  for (int precision = 1; precision <= 17; ++precision) {
    const auto w = std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::general, precision);
    double back = 0.0;
    std::from_chars(buf.data(), w.ptr, back);
    if (back * unit == si) return shortest(back);
  }
  return shortest(v);
}

class Writer {
 public:
  static constexpr bool reading = false;
  explicit Writer(YAML::Emitter& e) : e_(e) {}

  void num(const char* key, double& v, double unit = 1.0, Check = kAny, Need = Need::Optional) {
    e_ << YAML::Key << key << YAML::Value << format(v, unit);
  }
  void vec(const char* key, Eigen::Vector3d& v, double unit = 1.0, Check = kAny) {
    e_ << YAML::Key << key << YAML::Value;
    row(v.transpose(), unit);
  }
  void mat(const char* key, Eigen::Matrix3d& m, double unit = 1.0, Check = kAny) {
    e_ << YAML::Key << key << YAML::Value << YAML::BeginSeq;
    for (int i = 0; i < 3; ++i) row(m.row(i), unit);
    e_ << YAML::EndSeq;
  }
  template <class T>
  void integer(const char* key, T& v, long long = 0, unsigned long long = 0) {
    e_ << YAML::Key << key << YAML::Value << v;
  }
  void text(const char* key, std::string& v, Need = Need::Optional) { e_ << YAML::Key << key << YAML::Value << v; }
  void names(const char* key, std::vector<std::string>& v, std::size_t, std::size_t) {
    e_ << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const std::string& n : v) e_ << n;
    e_ << YAML::EndSeq;
  }
  void boolean(const char* key, bool& v) { e_ << YAML::Key << key << YAML::Value << (v ? "true" : "false"); }
  template <class E>
  void choice(const char* key, E& v, Names<E> names, Need = Need::Optional) {
    for (const auto& [name, value] : names)
      if (value == v) e_ << YAML::Key << key << YAML::Value << name;
  }
  template <class F>
  void section(const char* key, F&& body, bool flow = false) {
    e_ << YAML::Key << key << YAML::Value;
    if (flow) e_ << YAML::Flow;
    e_ << YAML::BeginMap;
    body(*this);
    e_ << YAML::EndMap;
  }
  template <class F>
  void flow_section(const char* key, F&& body) {
    section(key, body, true);
  }
  template <class F>
  void section(const char* key, Need, F&& body) {
    section(key, body);
  }
  void segments(const char* key, std::vector<rotation::Segment>& segs) {
    e_ << YAML::Key << key << YAML::Value << YAML::BeginSeq;
    for (rotation::Segment& sg : segs) {
      e_ << YAML::Flow << YAML::BeginMap;
      segment_fields(*this, sg);
      e_ << YAML::EndMap;
    }
    e_ << YAML::EndSeq;
  }
  void require(bool, const char*, const std::string&) const {}

 private:
  void row(const Eigen::RowVector3d& r, double unit) {
    e_ << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < 3; ++i) e_ << format(r[i], unit);
    e_ << YAML::EndSeq;
  }
  YAML::Emitter& e_;
};

}  // namespace

namespace {

/// A file cut short (a copy or download that stopped) usually ends without a newline; when its
/// last line lies inside a structure (indented, a list item, or a key still waiting for its
/// value) it is refused, since YAML would read it as a complete, shorter file.
void check_not_truncated(const std::string& text, const std::string& origin) {
  if (text.empty() || text.back() == '\n') return;
  const std::size_t begin = text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1;
  const std::string last = text.substr(begin);
  const std::size_t first = last.find_first_not_of(" \t");  // npos: cut inside the next line's indentation
  std::string content = first == std::string::npos ? std::string() : last.substr(0, last.find(" #"));
  while (!content.empty() && (content.back() == ' ' || content.back() == '\t' || content.back() == '\r'))
    content.pop_back();
  const bool nested = first == std::string::npos || first > 0 || last[0] == '-' || (!content.empty() && content.back() == ':');
  if (!nested) return;
  const auto line = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
  throw ConfigError(origin + ":" + std::to_string(line) +
                    ": the file ends inside a structure without a final newline, so it looks truncated: '" +
                    last.substr(0, 80) + "' (complete the file, or end it with a newline if it is complete)");
}

}  // namespace

std::optional<AxisMap> parse_axes(const std::vector<std::string>& axes) {
  if (axes.size() != 3) return std::nullopt;
  AxisMap m;
  Eigen::Matrix3d r = Eigen::Matrix3d::Zero();
  bool used[3] = {false, false, false};
  for (int i = 0; i < 3; ++i) {
    std::string_view a = axes[static_cast<std::size_t>(i)];
    m.sign[i] = 1.0;
    if (!a.empty() && (a[0] == '-' || a[0] == '+')) {
      m.sign[i] = a[0] == '-' ? -1.0 : 1.0;
      a.remove_prefix(1);
    }
    if (a.size() != 1 || a[0] < 'x' || a[0] > 'z') return std::nullopt;
    m.index[i] = a[0] - 'x';
    if (used[m.index[i]]) return std::nullopt;
    used[m.index[i]] = true;
    r(i, m.index[i]) = m.sign[i];
  }
  if (!(r.determinant() > 0.0)) return std::nullopt;
  return m;
}

double angle_unit_rad(LogMapping::AngleUnit u) {
  switch (u) {
    case LogMapping::AngleUnit::Rad: return 1.0;
    case LogMapping::AngleUnit::Deg: return units::kDegToRad;
    case LogMapping::AngleUnit::Mrad: return 1e-3;
    case LogMapping::AngleUnit::Arcsec: return units::kArcsecToRad;
  }
  return 1.0;
}

double accel_unit_si(LogMapping::AccelUnit u) {
  switch (u) {
    case LogMapping::AccelUnit::MPerS:
    case LogMapping::AccelUnit::MPerS2: return 1.0;
    case LogMapping::AccelUnit::G: return units::kStandardGravity;
    case LogMapping::AccelUnit::MilliG: return 1e-3 * units::kStandardGravity;
    case LogMapping::AccelUnit::MicroG: return units::kMicroGToMPerS2;
  }
  return 1.0;
}

double time_unit_s(LogMapping::TimeUnit u) {
  switch (u) {
    case LogMapping::TimeUnit::S: return 1.0;
    case LogMapping::TimeUnit::Ms: return 1e-3;
    case LogMapping::TimeUnit::Us: return 1e-6;
    case LogMapping::TimeUnit::Ns: return 1e-9;
  }
  return 1.0;
}

Scenario parse_scenario(const std::string& yaml_text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(origin + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg + " (column " +
                      std::to_string(e.mark.column + 1) + ")");
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin + ": YAML error: " + e.what());
  }
  Scenario s;
  try {
    Reader reader(root, "", origin, YAML::Mark());
    scenario_schema(reader, s);
    reader.finish();
  } catch (const YAML::Exception& e) {  // not expected: every access is checked
    throw ConfigError(origin + ":" + std::to_string(e.mark.line + 1) + ": YAML error: " + e.msg);
  }
  s.nav.vertical.reference_height_m = s.sim.site.position.height_m;
  return s;
}

Scenario load_scenario(const std::string& path) {
  if (std::filesystem::is_directory(path))
    throw ConfigError(path + ": cannot read the scenario file: it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the scenario file: " + std::strerror(errno));
  std::string text;
  std::array<char, 64 * 1024> chunk{};
  while (in.read(chunk.data(), chunk.size()) || in.gcount() > 0) {
    text.append(chunk.data(), static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxScenarioBytes)
      throw ConfigError(path + ": the scenario file is larger than " + std::to_string(kMaxScenarioBytes) +
                        " bytes (not a rins scenario?)");
  }
  if (in.bad()) throw ConfigError(path + ": cannot read the scenario file");
  check_not_truncated(text, path);
  Scenario s = parse_scenario(text, path);
  s.source_path = path;
  return s;
}

std::string to_yaml(const Scenario& s) {
  Scenario copy = s;  // the schema binds non-const references
  YAML::Emitter e;
  e << YAML::Comment("Resolved configuration of scenario '" + s.name +
                     "': every key, defaults filled in, in the units of the key names.\n"
                     "Rotation segments are expanded (one entry per turn; times/alternate applied)." +
                     (s.source_path.empty() ? std::string() : "\nLoaded from: " + s.source_path));
  e << YAML::Newline << YAML::BeginMap;
  Writer w(e);
  scenario_schema(w, copy);
  e << YAML::EndMap;
  if (!e.good()) throw std::runtime_error("to_yaml: YAML emitter error: " + e.GetLastError());
  return std::string(e.c_str()) + "\n";
}

void write_resolved(const Scenario& s, const std::string& path) {
  const std::string text = to_yaml(s);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error(path + ": cannot open for writing: " + std::strerror(errno));
  out << text;
  out.close();
  if (!out) throw std::runtime_error(path + ": cannot write the resolved configuration");
}

}  // namespace rins::config
