#pragma once
// The scenario: everything a run needs, loaded from YAML (config/*.yaml) with validation.
// Units are converted at this edge: the structs hold SI values (rad, rad/s, m/s^2, m, s).
// The YAML keys carry their units (`rate_deg_s`, `gyro_arw_deg_per_sqrt_h`, ...); see
// config/README.md for every key, its unit and default.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "filter/calibration_filter.hpp"
#include "models/simulator.hpp"
#include "nav/initial_state.hpp"
#include "nav/strapdown.hpp"

namespace rins::config {

/// Raised for any problem with a configuration file; the message names the file, the key
/// (as a dotted path, e.g. `truth.accel.bias_ug`), the line when known, and the reason.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The longest run a scenario describes (run.duration_s and every other duration), s: 31 days.
inline constexpr double kMaxDurationS = 31.0 * 86400.0;

/// How the navigation starts (nav.initial).
using InitialConditions = nav::InitialErrors;

struct NavConfig {
  nav::VerticalChannel vertical;  ///< reference height defaults to the site height
  InitialConditions initial;
};

/// How `--log-format csv-map` reads a CSV log of another program (section `log`; config/README.md).
/// The defaults read a rins CSV log.
struct LogMapping {
  enum class Kind { Increments, Rates };          ///< per-sample increments, or rates (per s)
  enum class AngleUnit { Rad, Deg, Mrad, Arcsec };  ///< of angles (increments, encoders) or rates (per s)
  enum class AccelUnit { MPerS, MPerS2, G, MilliG, MicroG };  ///< g units: g·s for increments, g for rates
  enum class TimeUnit { S, Ms, Us, Ns };
  std::string time = "t";                           ///< column of the sample time
  TimeUnit time_unit = TimeUnit::S;
  double time_offset_s = 0.0;                       ///< added to the time after its conversion to s
  std::vector<std::string> gyro{"dtheta_x", "dtheta_y", "dtheta_z"};  ///< 3 columns, the log's axes
  std::vector<std::string> accel{"dvel_x", "dvel_y", "dvel_z"};       ///< 3 columns, the log's axes
  Kind kind = Kind::Increments;
  AngleUnit gyro_unit = AngleUnit::Rad;
  AccelUnit accel_unit = AccelUnit::MPerS;
  /// s axis i = sign · log axis: "x", "-y", ... (a proper rotation: a signed permutation of
  /// determinant +1; with encoders, x and z must stay ±x and ±z).
  std::vector<std::string> axes{"x", "y", "z"};
  std::vector<std::string> encoders{"enc_x", "enc_z"};  ///< [θx, θz] columns, or none: a fixed IMU (0)
  AngleUnit encoder_unit = AngleUnit::Rad;
};

/// LogMapping::axes as indices and signs: s_i = sign[i] · log_{index[i]}; nullopt if not a proper
/// signed permutation.
struct AxisMap {
  int index[3] = {0, 1, 2};
  double sign[3] = {1.0, 1.0, 1.0};
};
std::optional<AxisMap> parse_axes(const std::vector<std::string>& axes);
/// SI value per unit: rad per unit of angle, m/s per unit of velocity (increments) or m/s² per unit
/// of specific force (rates), s per unit of time.
double angle_unit_rad(LogMapping::AngleUnit u);
double accel_unit_si(LogMapping::AccelUnit u);
double time_unit_s(LogMapping::TimeUnit u);

struct Scenario {
  std::string name;
  std::string description;
  std::string source_path;        ///< file it was loaded from (empty if built in code)
  models::SimulatorConfig sim;    ///< site, rate, duration, seed, scheme, truth, noise, bump
  models::ImuParameters prior;    ///< "calibrated beforehand": what navigation compensates with
  NavConfig nav;
  filter::FilterConfig filter;    ///< the online calibration filter (section `filter`)
  LogMapping log;                 ///< columns and units of a csv-map log (section `log`)
};

/// The largest scenario file load_scenario accepts, in bytes: a larger file (or an endless one
/// such as a device) is refused with a ConfigError naming it, read no further than one chunk
/// beyond this size.
inline constexpr std::size_t kMaxScenarioBytes = 16 * 1024 * 1024;

/// Load and validate a scenario file. Throws ConfigError.
Scenario load_scenario(const std::string& path);
/// Parse from a YAML string (`origin` names it in messages). Throws ConfigError.
Scenario parse_scenario(const std::string& yaml_text, const std::string& origin);

/// The resolved configuration (every key, defaults filled in, in the file's units) as YAML.
std::string to_yaml(const Scenario& s);
/// Write to_yaml(s) to `path`. Throws std::runtime_error naming the path on failure.
void write_resolved(const Scenario& s, const std::string& path);

}  // namespace rins::config
