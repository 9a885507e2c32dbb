#include "tools/cli_common.hpp"

#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <map>
#include <cstdio>
#include <iostream>
#include <memory>
#include <new>
#include <stdexcept>

#include "tools/csv.hpp"
#include "tools/finite.hpp"
#include "tools/plot.hpp"

namespace rins::tools::cli {
namespace {

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

ExitCode report(const char* what, ExitCode code) {
  std::cerr << "rins: error: " << what << '\n';
  return code;
}

}  // namespace

std::string exit_status_line() {
  std::string s = "Exit status:";
  for (const ExitCodeMeaning& e : kExitCodes)
    if (e.code <= kBadInput) s += std::string(e.code == kOk ? " " : "; ") + std::to_string(e.code) + " " + e.meaning;
  return s + ".";
}

std::string exit_status_table() {
  std::string s = "Exit status:\n";
  for (const ExitCodeMeaning& e : kExitCodes) s += "  " + std::to_string(e.code) + "  " + e.meaning + "\n";
  return s;
}

CLI::App* add_command(CLI::App& app, const std::string& name, const std::string& description) {
  CLI::App* sub = app.add_subcommand(name, description);
  sub->footer(exit_status_line());
  return sub;
}

void note(const std::string& message) { std::cerr << "rins: " << message << '\n'; }

void commit_and_print(OutputFolder& out, const std::string& text, std::vector<std::string> verbatim) {
  verbatim.push_back(out.dir().string());
  check_printed_text(text, "the printed result", verbatim);
  out.commit();
  std::cout << text << std::flush;
}

CLI::Option* add_layout_option(CLI::App& app, std::optional<filter::LayoutKind>& layout) {
  return app
      .add_option("--layout", layout, "error-state layout (overrides filter.layout): paper, full, full_gyro_scale, full_scale")
      ->transform(CLI::CheckedTransformer(std::map<std::string, filter::LayoutKind>{
          {"paper", filter::LayoutKind::Paper},
          {"full", filter::LayoutKind::Full},
          {"full_gyro_scale", filter::LayoutKind::FullGyroScale},
          {"full_scale", filter::LayoutKind::FullScale}}));
}

void ScenarioOptions::add_to(CLI::App& app, bool overrides) {
  app.add_option("--config", config, "scenario YAML file (default: " + std::string(kDefaultScenario) + ")");
  if (!overrides) return;
  app.add_option("--seed", seed, "random seed (overrides run.seed)");
  app.add_option("--duration-s", duration_s, "simulated duration in s (overrides run.duration_s)")
      ->check(bounded(0.0, config::kMaxDurationS, true));
}

config::Scenario ScenarioOptions::load(const std::filesystem::path& beside) const {
  const auto path = resolve_config(config, beside);
  note("scenario " + path.string());
  config::Scenario s = config::load_scenario(path.string());
  if (seed) s.sim.seed = *seed;
  if (duration_s) {
    if (!std::isfinite(*duration_s) || *duration_s <= 0.0) throw InputError("--duration-s must be a positive number");
    s.sim.duration_s = *duration_s;
  }
  return s;
}

void add_log_format_option(CLI::App& app, SampleSource& source, CLI::Option* log) {
  std::string names;
  for (const auto n : log_format_names()) names += (names.empty() ? "" : ", ") + std::string(n);
  app.add_option_function<std::string>(
         "--log-format", [&source](const std::string& name) { source.log_format.format = parse_log_format(name); },
         "format of the log: " + names + " (tools/README.md; csv-map: columns and units from the scenario's log: "
         "section); default rins-csv")
      ->type_name("NAME")
      ->check(CLI::IsMember(std::vector<std::string>(log_format_names().begin(), log_format_names().end())))
      ->needs(log);
}

void add_gap_options(CLI::App& app, CsvReaderOptions& reader, CLI::Option* log) {
  app.add_option_function<std::string>(
         "--gaps", [&reader](const std::string& name) { reader.gaps = parse_gap_policy(name); },
         "what a gap in the log (rows lost: an interval beyond --max-interval-ratio) does: reject refuses the log at "
         "its first gap (file:line); bridge continues across a gap of a whole number of missing intervals, up to "
         "--max-gap, propagating over it with the covariance inflated for the lost increments (docs/DESIGN.md 3.5), "
         "and reports every gap (gaps.csv); default reject")
      ->type_name("reject|bridge")
      ->check(CLI::IsMember({"reject", "bridge"}))
      ->needs(log);
  app.add_option_function<double>(
         "--max-gap",
         [&reader](double n) {
           if (!(n >= 0.0 && n <= 1e6 && n == std::floor(n)))
             throw CLI::ValidationError("--max-gap", "must be a whole number of missing samples >= 0, not " + format_double(n));
           reader.max_gap = static_cast<std::uint32_t>(n);
         },
         "--gaps bridge: the most samples a bridged gap may miss (a longer gap refuses the log); default 10")
      ->type_name("N")
      ->needs(log);
}

void use_log_mapping(SampleSource& source, const config::Scenario& scenario) { source.log_format.map = scenario.log; }

void LogOptions::add_to(CLI::App& app, bool required, const std::string& truth_help) {
  log = app.add_option("--log", source.log_path,
                       "IMU log (default format rins-csv: t,dtheta_x,dtheta_y,dtheta_z,dvel_x,dvel_y,dvel_z,enc_x,enc_z)");
  if (required) log->required();
  add_log_format_option(app, source, log);
  if (CLI::Option* config = app.get_option_no_throw("--config"))
    config->description("scenario YAML file (default: scenario.resolved.yaml beside the log if there is one, else " +
                        std::string(kDefaultScenario) + ")");
  app.add_option("--truth", source.truth_path, truth_help)->needs(log);
  app.add_option("--max-interval-ratio", source.reader.max_interval_ratio,
                 "reject a time interval longer than this many times the first interval (0: no check)")
      ->capture_default_str()
      ->check(bounded(0.0, 1e6))
      ->needs(log);
  add_gap_options(app, source.reader, log);
  app.add_option("--max-rate-deg-s", source.reader.max_rate_deg_s,
                 "reject a sample whose gyro or encoder rate exceeds this, deg/s (0: no check)")
      ->capture_default_str()
      ->check(bounded(0.0, 1e6))
      ->needs(log);
  app.add_option("--max-specific-force-g", source.reader.max_specific_force_g,
                 "reject a sample whose specific force exceeds this, g (0: no check)")
      ->capture_default_str()
      ->check(bounded(0.0, 1e6))
      ->needs(log);
}

config::Scenario LogOptions::load(const ScenarioOptions& scenario) const {
  const auto dir = std::filesystem::path(source.log_path).parent_path();
  return scenario.load(dir.empty() ? "." : dir);
}

void LogOptions::simulation_only(CLI::App& app) const {
  for (const char* name : {"--seed", "--duration-s"}) {
    CLI::Option* o = app.get_option(name);
    o->excludes(log)->description(o->get_description() + "; simulation only");
  }
}

std::pair<config::Scenario, SampleSource> LogOptions::resolve(const ScenarioOptions& scenario) const {
  if (log->count() > 0) {
    std::pair<config::Scenario, SampleSource> out{load(scenario), source};
    use_log_mapping(out.second, out.first);
    return out;
  }
  std::pair<config::Scenario, SampleSource> out{scenario.load(), SampleSource{}};
  out.second.simulation = out.first.sim;
  return out;
}

Command add_scenario_command(CLI::App& app, const std::string& name, const std::string& description,
                             const std::string& default_out,
                             std::function<void(const config::Scenario&, OutputFolder&)> work) {
  struct Options {
    ScenarioOptions scenario;
    std::string out;
  };
  auto opt = std::make_shared<Options>();
  opt->out = default_out;
  CLI::App* sub = add_command(app, name, description);
  opt->scenario.add_to(*sub, /*overrides=*/true);
  sub->add_option("--out", opt->out, "output directory")->capture_default_str();
  return {sub, [opt, name, work = std::move(work)] {
            const config::Scenario scenario = opt->scenario.load();
            OutputFolder out(opt->out, name);
            work(scenario, out);
            out.commit();
          }};
}

std::filesystem::path resolve_config(const std::string& given, const std::filesystem::path& beside) {
  namespace fs = std::filesystem;
  if (!given.empty()) {
    if (!fs::is_regular_file(given)) throw InputError(given + ": configuration file not found");
    return given;
  }
  if (!beside.empty() && fs::is_regular_file(beside / kResolvedScenarioFile)) return beside / kResolvedScenarioFile;
  if (fs::is_regular_file(kDefaultScenario)) return kDefaultScenario;
  const fs::path in_source = fs::path(RINS_SOURCE_DIR) / kDefaultScenario;
  if (fs::is_regular_file(in_source)) return in_source;
  throw InputError(std::string("default scenario ") + kDefaultScenario +
                   " not found (looked in the current directory and in " + RINS_SOURCE_DIR + "); give --config FILE");
}

CLI::Validator bounded(double lo, double hi, bool lo_open) {
  const std::string range = std::string(lo_open ? "(" : "[") + format_double(lo) + ", " + format_double(hi) + "]";
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        double v = 0.0;
        const char* first = text.data();
        const char* last = first + text.size();
        if (first != last && *first == '+') ++first;
        const auto r = std::from_chars(first, last, v);
        if (r.ec != std::errc() || r.ptr != last || !std::isfinite(v))
          return "expected a finite number in " + range + ", got " + text;
        if (lo_open ? !(v > lo) : !(v >= lo)) return "must lie in " + range + ", got " + text;
        if (!(v <= hi)) return "must lie in " + range + ", got " + text;
        return {};
      },
      "in " + range);
}

std::string fmt(double v, const char* printf_format) {
  char buf[64];
  std::snprintf(buf, sizeof buf, printf_format, v + 0.0);
  return buf;
}

std::string fixed(double v, int decimals) {
  if (std::isnan(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v + 0.0);
  return buf;
}

std::string pad(std::string_view s, std::size_t width, bool left) {
  std::size_t cols = 0;
  for (const char c : s) cols += (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  const std::string fill(width > cols ? width - cols : 0, ' ');
  return left ? std::string(s) + fill : fill + std::string(s);
}

Progress::Progress(std::string label) : label_(std::move(label)), enabled_(::isatty(STDERR_FILENO) == 1) {}

Progress::~Progress() {
  if (shown_) std::fputs("\r\033[K", stderr);
}

void Progress::update(double fraction) {
  if (!enabled_) return;
  if (fraction >= 1.0) {  // done: clear the line for what follows
    if (shown_) std::fputs("\r\033[K", stderr);
    shown_ = false;
    return;
  }
  const double t = now_s();
  if (t - last_s_ < 0.25) return;
  last_s_ = t;
  std::fprintf(stderr, "\r%s %3.0f%%", label_.c_str(), 100.0 * fraction);
  std::fflush(stderr);
  shown_ = true;
}

ExitCode exit_code_of(const std::exception_ptr& failure) {
  try {
    std::rethrow_exception(failure);
  } catch (const InputError&) {  // bad options and files
    return kBadInput;
  } catch (const config::ConfigError&) {
    return kBadInput;
  } catch (const std::invalid_argument&) {  // a value the engine refuses (filter, simulator, scheme)
    return kBadInput;
  } catch (const NumericalError&) {  // a computed value became non-finite or absurd (tools/finite.hpp)
    return kInternal;
  } catch (...) {  // numerical and runtime failures: std::runtime_error and the rest
    return kInternal;
  }
}

int run_main(CLI::App& app, const std::vector<Command>& commands, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);  // --help, --version
    report(e.what(), kBadInput);
    std::cerr << "Run 'rins --help' for usage.\n";
    return kBadInput;
  }
  try {
    for (const auto& c : commands)
      if (c.app->parsed()) {
        c.run();
        plots_after_run(c.app);  // --plots: after every output is written; never changes the status
        return c.status ? c.status() : kOk;
      }
    std::cout << app.help();
    return report("no command given", kBadInput);
  } catch (const std::bad_alloc&) {  // say it in words (a scenario too large for the machine, mostly)
    return report("out of memory (std::bad_alloc): the run needs more memory than this machine gives it", kInternal);
  } catch (const std::exception& e) {  // bad input 2, the rest 1 (exit_code_of)
    return report(e.what(), exit_code_of(std::current_exception()));
  }
}

}  // namespace rins::tools::cli
