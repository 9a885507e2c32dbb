#pragma once
// What the `rins` subcommands share: scenario options and their resolution, progress on
// stderr, and the mapping of failures to exit codes (tools/exit_codes.hpp; messages read
// `rins: error: <message>`).

#include <CLI/CLI.hpp>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "config/scenario.hpp"
#include "tools/exit_codes.hpp"
#include "tools/pipeline.hpp"

namespace rins::tools::cli {

/// The shipped default scenario, relative to the source tree.
inline constexpr const char* kDefaultScenario = "config/zhang2015.yaml";

/// A subcommand: its CLI11 app and what to do when it is chosen.
struct Command {
  Command(CLI::App* a, std::function<void()> r, std::function<ExitCode()> s = {})
      : app(a), run(std::move(r)), status(std::move(s)) {}
  CLI::App* app = nullptr;
  std::function<void()> run;
  std::function<ExitCode()> status;  ///< the exit status after a successful run (empty: kOk)
};

/// Adds a subcommand with the common footer.
CLI::App* add_command(CLI::App& app, const std::string& name, const std::string& description);

/// --config, --seed, --duration-s: which scenario, with command-line overrides.
struct ScenarioOptions {
  std::string config;
  std::optional<std::uint64_t> seed;
  std::optional<double> duration_s;

  /// Adds --config (and, if `overrides`, --seed and --duration-s) to `app`.
  void add_to(CLI::App& app, bool overrides);
  /// Loads the scenario (see resolve_config) and applies the overrides; reports the file on stderr.
  /// `beside`: a directory whose scenario.resolved.yaml is preferred to the default scenario.
  config::Scenario load(const std::filesystem::path& beside = {}) const;
};

/// --log-format NAME (needs `log`): the format of the log in `source` (tools/log_io.hpp LogFormat).
void add_log_format_option(CLI::App& app, SampleSource& source, CLI::Option* log);
/// The log's format with, for csv-map, the scenario's `log:` section.
void use_log_mapping(SampleSource& source, const config::Scenario& scenario);

/// --gaps reject|bridge and --max-gap N (need `log`) into `reader` (CsvReaderOptions::gaps,
/// max_gap). An unknown policy or a negative N is bad usage (exit 2).
void add_gap_options(CLI::App& app, CsvReaderOptions& reader, CLI::Option* log);

/// --log, --log-format, --truth, --max-interval-ratio, --gaps, --max-gap: a recorded run to read, and the scenario beside it.
struct LogOptions {
  SampleSource source;         ///< log_path, truth_path and the reader options
  CLI::Option* log = nullptr;  ///< the --log option

  /// Adds the options to `app` and rewords the --config of `scenario` (already added) to name the
  /// resolved scenario beside the log.
  void add_to(CLI::App& app, bool required, const std::string& truth_help);
  /// The scenario: --config, else the resolved scenario beside the log, else the default.
  config::Scenario load(const ScenarioOptions& scenario) const;
  /// For a command that simulates without --log: --seed and --duration-s (added with
  /// `scenario`) exclude --log and say "simulation only".
  void simulation_only(CLI::App& app) const;
  /// The scenario and the samples: the log (scenario as load()), else the scenario's simulation.
  std::pair<config::Scenario, SampleSource> resolve(const ScenarioOptions& scenario) const;
};

/// A command over one scenario, with --config, --seed, --duration-s and --out DIR (default
/// `default_out`): `work` gets the loaded scenario and the output folder (opened before the
/// work, committed after it if `work` did not).
Command add_scenario_command(CLI::App& app, const std::string& name, const std::string& description,
                             const std::string& default_out,
                             std::function<void(const config::Scenario&, OutputFolder&)> work);

/// The configuration file to use: `given` if not empty (it must exist); else the resolved
/// scenario in `beside` if there is one; else config/zhang2015.yaml relative to the current
/// directory, or else to the source tree (RINS_SOURCE_DIR). Throws InputError.
std::filesystem::path resolve_config(const std::string& given, const std::filesystem::path& beside = {});

/// A CLI11 check that a number option lies in [lo, hi] ((lo, hi] when `lo_open`): a value outside
/// is bad usage (exit 2) with a message naming the bounds, before any work.
CLI::Validator bounded(double lo, double hi, bool lo_open = false);

/// --layout paper|full|full_gyro_scale|full_scale into `layout` (overrides the scenario's filter.layout).
CLI::Option* add_layout_option(CLI::App& app, std::optional<filter::LayoutKind>& layout);

/// Text of the result tables. One number through a printf format (−0 printed as 0).
std::string fmt(double v, const char* printf_format = "%.4g");
/// `v` with `decimals` decimals; "-" for NaN.
std::string fixed(double v, int decimals);
/// `s` padded to `width` columns, right-aligned (or left-aligned), counting UTF-8 characters
/// (±, σ, µ, √ take one column).
std::string pad(std::string_view s, std::size_t width, bool left = false);

/// Progress of long work on stderr, only when stderr is a terminal; at most a few updates a second.
class Progress {
 public:
  explicit Progress(std::string label);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void update(double fraction);
  ProgressFn callback() {
    return [this](double f) { update(f); };
  }

 private:
  std::string label_;
  bool enabled_;
  bool shown_ = false;
  double last_s_ = -1.0;
};

/// A note on stderr: `rins: <message>`.
void note(const std::string& message);

/// The end of a command that writes an output folder: its printed result `text` is checked for a
/// non-finite number (check_printed_text; occurrences of the folder's path and of `verbatim`,
/// text the user gave such as a scenario name, are not looked into), then the folder is
/// committed, then `text` goes to stdout. A refused result (NumericalError, exit 1) leaves the
/// folder as it was.
void commit_and_print(OutputFolder& out, const std::string& text, std::vector<std::string> verbatim = {});

/// The exit status of a failure, as run_main maps it: 2 for bad input (InputError, ConfigError,
/// std::invalid_argument), 1 for a numerical failure (NumericalError: a computed value became
/// non-finite or absurd) and for any other std::exception.
ExitCode exit_code_of(const std::exception_ptr& failure);

/// Parses the command line and runs the chosen command, mapping exceptions to exit codes.
int run_main(CLI::App& app, const std::vector<Command>& commands, int argc, char** argv);

}  // namespace rins::tools::cli
