#pragma once
// The scenario: everything a run needs, loaded from YAML (config/*.yaml) with validation.
// Units are converted at this edge: the structs hold SI values (rad, rad/s, m/s^2, m, s).
// The YAML keys carry their units (`rate_deg_s`, `gyro_arw_deg_per_sqrt_h`, ...); see
// config/README.md for every key, its unit and default.

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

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

struct Scenario {
  std::string name;
  std::string description;
  std::string source_path;        ///< file it was loaded from (empty if built in code)
  models::SimulatorConfig sim;    ///< site, rate, duration, seed, scheme, truth, noise, bump
  models::ImuParameters prior;    ///< "calibrated beforehand": what navigation compensates with
  NavConfig nav;
  filter::FilterConfig filter;    ///< the online calibration filter (section `filter`)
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
