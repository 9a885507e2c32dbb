// rins tune: choose the filter's noise parameters by maximizing the innovation log-likelihood of a
// log or of the scenario simulated on the fly (filter/analysis/tuning.hpp); write the tuned scenario.

#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <numbers>
#include <sstream>

#include "filter/analysis/tuning.hpp"
#include "models/earth.hpp"
#include "tools/commands.hpp"
#include "tools/processes.hpp"
#include "tools/plot.hpp"
#include "tools/finite.hpp"
#include "models/units.hpp"

namespace rins::tools::cli {
namespace {

using filter::TuneParam;

/// A parameter in the units of its `filter:` key (config/scenario.cpp).
struct Unit {
  const char* key;    ///< YAML key, also the trace column
  const char* label;
  double si;          ///< SI value of one unit
};

Unit unit(TuneParam p) {
  constexpr double deg = units::kDegToRad, deg_h = units::kDegPerHourToRadPerS, ug = units::kMicroGToMPerS2;
  switch (p) {
    case TuneParam::gyro_arw: return {"gyro_arw_deg_per_sqrt_h", "deg/√h", deg / 60.0};
    case TuneParam::accel_vrw: return {"accel_vrw_ug_per_sqrt_hz", "µg/√Hz", ug};
    case TuneParam::gyro_bias_rw: return {"gyro_bias_rw_deg_per_h_per_sqrt_h", "deg/h/√h", deg_h / 60.0};
    case TuneParam::accel_bias_rw: return {"accel_bias_rw_ug_per_sqrt_s", "µg/√s", ug};
    case TuneParam::zupt_sigma: return {"zupt_sigma_mm_s", "mm/s", 1e-3};
    case TuneParam::dbeta_rw: return {"dbeta_rw_arcsec_per_sqrt_h", "arcsec/√h", deg / 3600.0 / 60.0};
    case TuneParam::lever_arm_rw: return {"lever_arm_rw_mm_per_sqrt_h", "mm/√h", 1e-3 / 60.0};
  }
  return {"?", "?", 1.0};
}

std::vector<TuneParam> parse_params(const std::string& list) {
  std::vector<TuneParam> out;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');) {
    const auto p = filter::parse_tune_param(item);
    if (!p) {
      std::string names;
      for (const TuneParam q : filter::kAllTuneParams) names += (names.empty() ? "" : ", ") + std::string(filter::name(q));
      throw InputError("--params: unknown parameter '" + item + "' (known: " + names + ")");
    }
    out.push_back(*p);
  }
  if (out.empty()) throw InputError("--params: no parameter given");
  return out;
}

/// NAME=VALUE[:SIGMA_LN], VALUE in the units of the parameter's key.
filter::LogPrior parse_prior(const std::string& text) {
  const auto eq = text.find('='), colon = text.find(':');
  const auto p = filter::parse_tune_param(text.substr(0, eq));
  if (eq == std::string::npos || !p) throw InputError("--prior '" + text + "': expected NAME=VALUE[:SIGMA_LN]");
  try {
    filter::LogPrior prior{*p, std::stod(text.substr(eq + 1, colon - eq - 1)) * unit(*p).si, 0.3};
    if (colon != std::string::npos) prior.sigma_ln = std::stod(text.substr(colon + 1));
    if (!(prior.centre > 0.0) || !(prior.sigma_ln > 0.0) || !std::isfinite(prior.centre) || !std::isfinite(prior.sigma_ln))
      throw std::invalid_argument("not positive");
    return prior;
  } catch (const std::exception&) {
    throw InputError("--prior '" + text + "': VALUE and SIGMA_LN must be numbers > 0");
  }
}

struct Options {
  ScenarioOptions scenario;
  std::optional<filter::LayoutKind> layout;
  SampleSource source;
  std::string out = "out/tune";
  std::string params = "arw,vrw,gyro_bias_rw,accel_bias_rw,zupt";
  std::string algorithm = "bobyqa";
  std::vector<std::string> priors;
  double start_scale = 1.0;
  double base_velocity_mm_s = 0.0;
  filter::TuneOptions tune;
};

void add_options(CLI::App& sub, Options& opt) {
  opt.scenario.add_to(sub, /*overrides=*/true);
  add_layout_option(sub, opt.layout);
  CLI::Option* log = sub.add_option("--log", opt.source.log_path, "IMU log (CSV) of a run; default: simulate the scenario");
  add_log_format_option(sub, opt.source, log);
  sub.get_option("--config")
      ->description("scenario YAML file (default: scenario.resolved.yaml beside the log if there is one, else " +
                    std::string(kDefaultScenario) + ")");
  sub.add_option("--max-interval-ratio", opt.source.reader.max_interval_ratio,
                 "reject a time interval longer than this many times the first interval (0: no check)")
      ->capture_default_str()
      ->check(bounded(0.0, 1e6))
      ->needs(log);
  add_gap_options(sub, opt.source.reader, log);
  sub.add_option("--params", opt.params, "parameters to tune, comma-separated, of: arw, vrw, gyro_bias_rw, "
                                         "accel_bias_rw, zupt, dbeta_rw, lever_arm_rw")
      ->capture_default_str();
  sub.add_option("--start-scale", opt.start_scale, "multiply the starting values of the tuned parameters by K")
      ->capture_default_str()
      ->check(bounded(1e-6, 1e6));
  sub.add_option("--max-evals", opt.tune.max_evals, "evaluations (filter runs) of the search; the Hessian adds 2n²")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  sub.add_option("--algorithm", opt.algorithm, "NLopt derivative-free method: bobyqa, sbplx, neldermead")
      ->capture_default_str()
      ->check(CLI::IsMember({"bobyqa", "sbplx", "neldermead"}));
  sub.add_option("--bound-decades", opt.tune.bound_decades, "search within the start ± this many decades")
      ->capture_default_str()
      ->check(bounded(0.0, 10.0, true));
  sub.add_option("--prior", opt.priors,
                 "Gaussian prior on ln p, NAME=VALUE[:SIGMA_LN] (VALUE in the key's units, e.g. from rins allan; "
                 "SIGMA_LN default 0.3); repeatable");
  sub.add_option("--threads", opt.tune.threads, "parallel filter runs of the curvature probe and the Hessian")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  sub.add_option("--base-velocity-noise-mm-s", opt.base_velocity_mm_s,
                 "simulation only: add a white base velocity of this σ per axis (gives the ZUPT noise a truth)")
      ->excludes(log)
      ->check(bounded(0.0, 1e6));
  sub.add_flag("!--no-hessian", opt.tune.hessian, "skip the finite-difference Hessian (no σ)");
  sub.add_option("--out", opt.out, "output directory")->capture_default_str();
  for (const char* name : {"--seed", "--duration-s"}) sub.get_option(name)->excludes(log);
}

/// The search options from the command line.
filter::TuneOptions tune_options(const Options& opt) {
  filter::TuneOptions o = opt.tune;
  o.params = parse_params(opt.params);
  o.algorithm = opt.algorithm == "sbplx"        ? filter::TuneAlgorithm::sbplx
                : opt.algorithm == "neldermead" ? filter::TuneAlgorithm::neldermead
                                                : filter::TuneAlgorithm::bobyqa;
  for (const std::string& p : opt.priors) o.priors.push_back(parse_prior(p));
  return o;
}

/// What is tuned: the scenario, the run in memory (with the added base velocity), the start.
struct Problem {
  config::Scenario scenario;
  SampleSource source;
  bool simulated = false;
  double jitter = 0.0;  ///< σ of the added base velocity, m/s
  filter::FilterConfig start;
  filter::TuningRun run;
};

/// The scenario's filter with the tuned parameters × --start-scale (each must be > 0).
filter::FilterConfig start_config(const config::Scenario& scenario, const filter::TuneOptions& o, double start_scale) {
  filter::FilterConfig start = scenario.filter;
  for (const TuneParam p : o.params) {
    if (!(filter::value(start, p) > 0.0))
      throw InputError(std::string("tune: the starting ") + unit(p).key +
                       " of the scenario is 0; give it a value > 0 to tune it (the search is over its log)");
    filter::value(start, p) *= start_scale;
  }
  return start;
}

/// Reads the log or simulates the scenario into memory.
void read_run(Problem& pb) {
  std::vector<Eigen::Quaterniond> attitudes;
  {
    Progress progress("read");
    refuse_bridge(pb.source, "rins tune", "its likelihood replays the samples through filters that do not bridge yet");
    SampleStream stream(pb.source);
    pb.run.first = stream.sample();
    pb.run.initial = initial_nav_state(pb.scenario, pb.run.first);
    pb.run.prior = pb.scenario.prior;
    pb.run.site = pb.scenario.sim.site.position;
    while (stream.next()) {
      pb.run.samples.push_back(stream.sample());
      if (pb.simulated) attitudes.push_back(stream.truth()->q_s_n);
      if (stream.count() % kProgressEvery == 0) progress.update(stream.fraction());
    }
  }
  if (pb.run.samples.empty()) throw InputError("tune: the run has no samples after the initial epoch");
  if (pb.jitter > 0.0) filter::add_base_velocity_noise(pb.run.samples, attitudes, pb.jitter, pb.scenario.sim.seed + 1);
}

Problem load_problem(const Options& opt, const filter::TuneOptions& o) {
  Problem pb;
  pb.source = opt.source;
  pb.simulated = pb.source.simulated();
  const auto log_dir = std::filesystem::path(pb.source.log_path).parent_path();
  pb.scenario = opt.scenario.load(pb.simulated ? std::filesystem::path() : log_dir.empty() ? "." : log_dir);
  if (opt.layout) pb.scenario.filter.layout = *opt.layout;
  if (pb.simulated) pb.source.simulation = pb.scenario.sim;
  use_log_mapping(pb.source, pb.scenario);
  pb.start = start_config(pb.scenario, o, opt.start_scale);
  pb.jitter = opt.base_velocity_mm_s * 1e-3;
  return pb;
}

/// The search, with its trace in DIR/tune_trace.csv, one row per filter run, in the units of the keys.
/// A filter run that failed (its covariance turned unhealthy or its likelihood is not finite)
/// has no log-likelihood: its cells in the trace are empty.
CsvCell likelihood_cell(double v) { return std::isfinite(v) ? CsvCell(v) : CsvCell(); }

filter::TuneResult search(const Problem& pb, const filter::TuneOptions& o, OutputFolder& out) {
  std::vector<std::string> columns{"evaluation", "stage"};
  for (const TuneParam p : o.params) columns.emplace_back(unit(p).key);
  columns.insert(columns.end(), {"log_likelihood", "objective"});
  CsvWriter trace(out.temp("tune_trace.csv").string(), columns);
  const int expected = o.max_evals + (o.hessian ? 2 * static_cast<int>(o.params.size() * o.params.size()) : 0);
  Progress progress("tune");
  std::vector<CsvCell> row;
  const filter::TuneResult r = filter::tune(pb.run, pb.start, o, [&](const filter::TuneEvaluation& e) {
    row.assign({static_cast<double>(e.index), std::string_view(e.stage)});
    for (std::size_t i = 0; i < e.values.size(); ++i) row.emplace_back(e.values[i] / unit(o.params[i]).si);
    row.push_back(likelihood_cell(e.log_likelihood));
    row.push_back(likelihood_cell(e.objective));
    trace.write_cells(row);
    progress.update(std::min(1.0, e.index / static_cast<double>(expected)));
  });
  trace.close();
  return r;
}

/// DIR/tuned.yaml: the scenario with the tuned filter.
std::filesystem::path write_tuned(const config::Scenario& scenario, const filter::TuneResult& r,
                                  OutputFolder& out) {
  config::Scenario tuned = scenario;
  tuned.filter = r.config;
  tuned.description = "tuned by rins tune (" + std::to_string(r.evaluations) + " evaluations); " + scenario.description;
  write_yaml_file(out.temp("tuned.yaml").string(), config::to_yaml(tuned), out.final_path("tuned.yaml").string());
  return out.final_path("tuned.yaml");
}

/// The table of start and tuned values (and, simulated, the truth).
void print_table(std::ostream& os, const Problem& pb, const filter::TuneResult& r) {
  os << "parameter     " << pad("start", 11) << pad("tuned", 11) << pad("σ(ln)", 8)
     << (pb.simulated ? pad("truth", 11) + pad("tuned/truth", 13) : "") << "  unit\n";
  for (std::size_t i = 0; i < r.params.size(); ++i) {
    const TuneParam p = r.params[i];
    const Unit u = unit(p);
    std::string name = filter::name(p);
    name.resize(std::max<std::size_t>(name.size(), 14), ' ');
    os << name << pad(fmt(r.start[i] / u.si), 11) << pad(fmt(r.values[i] / u.si), 11)
       << pad(std::isnan(r.sigma_ln[i]) ? "-" : fmt(r.sigma_ln[i], "%.3f"), 8);
    if (pb.simulated) {
      const double t = filter::truth_equivalent(pb.scenario.sim.noise, p, pb.jitter);
      os << pad(t > 0.0 ? fmt(t / u.si) : "none", 11) << pad(t > 0.0 ? fmt(r.values[i] / t, "%.3f") : "-", 13);
    }
    os << "  " << u.label << (r.at_bound[i] ? "  (at a bound)" : "") << '\n';
  }
}

void print(std::ostream& os, const Options& opt, const Problem& pb, const filter::TuneOptions& o,
           const filter::TuneResult& r, double wall, const std::filesystem::path& out,
           const std::filesystem::path& tuned_path) {
  os << "tune: " << pb.run.samples.size() << " samples, " << (pb.simulated ? "simulated" : pb.source.log_path)
     << ", start ×" << fmt(opt.start_scale) << ", " << opt.algorithm << '\n';
  print_table(os, pb, r);
  os << "log-likelihood: start " << fmt(r.start_log_likelihood, "%.3f") << ", tuned " << fmt(r.log_likelihood, "%.3f")
     << (o.priors.empty() ? "" : ", with the prior " + fmt(r.objective, "%.3f")) << '\n'
     << "evaluations: " << r.evaluations << " + " << r.hessian_evaluations << " (Hessian); " << r.stop_reason << "; "
     << fmt(wall, "%.1f") << " s wall time\n";
  for (std::size_t i = 0; i < r.params.size(); ++i)
    if (!r.at_bound[i] && (std::isnan(r.sigma_ln[i]) || r.sigma_ln[i] > 1.0) && o.hessian)
      os << "note: " << filter::name(r.params[i])
         << " is not identified by this run (flat likelihood): fix it, or give it a --prior\n";
    else if (r.at_bound[i])
      os << "note: " << filter::name(r.params[i]) << " ended at a bound of the search (--bound-decades)\n";
  if (pb.simulated)
    os << "truth: ARW, VRW as simulated; bias random walks sqrt(2σ²/τ) of the Gauss–Markov biases; "
       << (pb.jitter > 0.0 ? "ZUPT: the σ of the added base velocity"
                           : "ZUPT: none (the simulated base is perfectly still; the likelihood drives the "
                             "ZUPT σ down until it no longer matters, below about 1 µm/s)")
       << '\n';
  os << "  tuned scenario  " << tuned_path.string() << '\n'
     << "  trace           " << (out / "tune_trace.csv").string() << '\n';
}

void run_here(const Options& opt) {
  filter::TuneOptions o = tune_options(opt);
  const Processes& procs = processes();
  if (procs.distributed()) {  // under mpirun: the points of each batch spread over the ranks
    o.process = procs.rank();
    o.processes = procs.size();
    o.share = [&procs](const std::vector<double>& mine) { return procs.all_gather(mine); };
  }
  Problem pb = load_problem(opt, o);
  if (!procs.root()) {  // a helper rank: the same search, its share of the evaluations, no output
    read_run(pb);
    filter::tune(pb.run, pb.start, o);
    return;
  }
  OutputFolder folder(opt.out, "tune");
  const std::filesystem::path& out = folder.dir();
  const WallClock clock;
  read_run(pb);
  note("tuning " + std::to_string(o.params.size()) + " parameters over " + std::to_string(pb.run.samples.size()) +
       " samples (" + fmt(pb.run.samples.back().t - pb.run.first.t, "%.1f") + " s), ZUPT gate off");
  const filter::TuneResult r = search(pb, o, folder);
  for (std::size_t i = 0; i < r.params.size(); ++i)
    if (!std::isfinite(r.values[i]) || !(r.values[i] > 0.0))
      throw NumericalError("tune: the tuned " + std::string(unit(r.params[i]).key) + " is " + fmt(r.values[i]) +
                           ", not a number > 0");
  if (!std::isfinite(r.log_likelihood) || !std::isfinite(r.objective))
    throw NumericalError("tune: the filter fails at the tuned values (log-likelihood " + fmt(r.log_likelihood) +
                         "): its covariance turned unhealthy or its likelihood is not finite");
  const std::filesystem::path tuned_path = write_tuned(pb.scenario, r, folder);
  const double wall = clock.seconds();
  std::ostringstream text;
  print(text, opt, pb, o, r, wall, out, tuned_path);
  commit_and_print(folder, text.str(), {pb.source.log_path});
}

/// run_here; under mpirun a failure on one rank ends every rank (the others would wait for it).
void run(const Options& opt) {
  const Processes& procs = processes();
  if (!procs.distributed()) return run_here(opt);
  try {
    run_here(opt);
  } catch (const std::exception& e) {
    std::cerr << "rins: error: " << e.what() << " (rank " << procs.rank() << ")\n" << std::flush;
    procs.abort(exit_code_of(std::current_exception()));
  }
}

}  // namespace

Command add_tune(CLI::App& app) {
  auto opt = std::make_shared<Options>();
  CLI::App* sub = add_command(
      app, "tune",
      "Choose the filter's noise parameters by maximizing the innovation log-likelihood of a log or of the scenario "
      "simulated on the fly (ZUPT gate off while tuning): print start and tuned values; write DIR/tuned.yaml (the "
      "scenario with the tuned filter noise) and DIR/tune_trace.csv");
  add_options(*sub, *opt);
  add_plots_flag(*sub, &opt->out);
  return {sub, [opt] { run(*opt); }};
}

}  // namespace rins::tools::cli
