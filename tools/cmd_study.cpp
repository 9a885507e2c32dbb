// rins study: the Monte Carlo of `rins consistency` over a list of scenarios (rotation schemes,
// sensor grades), one summary table: per scenario and state group what the calibration leaves
// (RMS error over the runs at the end), what the filter says it leaves (RMS σ), and the NEES
// verdict (docs/DESIGN.md §3.4). Runs under mpirun like consistency.

#include <cmath>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "filter/analysis/consistency.hpp"
#include "tools/commands.hpp"
#include "tools/monte_carlo.hpp"
#include "tools/processes.hpp"

namespace rins::tools::cli {
namespace {

/// Display unit of a NEES check's states, by the block's name; SI for a block this table does not know.
struct DisplayUnit {
  const char* label;
  double si;  ///< one display unit in SI
};
DisplayUnit display_unit(std::string_view check) {
  constexpr double kArcsec = 4.84813681109536e-6, kDegPerH = 4.84813681109536e-6, kUg = 9.80665e-6;
  if (check == "attitude" || check == "dbeta" || check == "installation") return {"arcsec", kArcsec};
  if (check == "velocity") return {"mm/s", 1e-3};
  if (check == "position") return {"m", 1.0};
  if (check == "gyro_bias") return {"deg/h", kDegPerH};
  if (check == "accel_bias") return {"ug", kUg};
  if (check.starts_with("lever")) return {"mm", 1e-3};
  if (check == "gyro_scale") return {"ppm", 1e-6};
  if (check == "accel_scale") return {"ppm", 1e-6};
  return {"SI", 1.0};
}

struct Options {
  std::vector<std::string> configs;
  filter::ConsistencyOptions mc;
  std::optional<double> duration_s;
  double min_fraction = 0.9;
  std::string out = "out/study";
  ExitCode exit_code = kOk;
};

/// RMS over the components of block `check` (1-based block of `layout`) of `v`.
double block_rms(const std::vector<double>& v, filter::LayoutKind layout, int check) {
  const filter::Block b = filter::with_layout(layout, [&]<class L>(L) { return L::blocks.at(static_cast<std::size_t>(check - 1)); });
  double s = 0.0;
  for (int i = b.idx; i < b.idx + b.dof; ++i) s += v.at(static_cast<std::size_t>(i)) * v[static_cast<std::size_t>(i)];
  return std::sqrt(s / b.dof);
}

ExitCode run(const Options& opt) {
  const Processes& procs = processes();
  std::vector<config::Scenario> scenarios;
  for (const std::string& c : opt.configs) {
    ScenarioOptions so;
    so.config = c;
    so.duration_s = opt.duration_s;
    scenarios.push_back(so.load());
  }
  std::optional<OutputFolder> out;
  std::exception_ptr early;  // under mpirun, reported after the collective runs (see consistency)
  if (procs.root()) try {
      out.emplace(opt.out, "study");
    } catch (...) {
      if (!procs.distributed()) throw;
      early = std::current_exception();
    }
  std::vector<filter::ConsistencyResult> results;
  for (const config::Scenario& s : scenarios) {
    filter::ConsistencyOptions mc = opt.mc;
    mc.first_seed = s.sim.seed;
    results.push_back(run_monte_carlo({s.sim, s.prior, s.filter}, mc));
  }
  if (early) std::rethrow_exception(early);
  if (!procs.root()) return kOk;

  CsvWriter csv(out->temp("study.csv").string(),
                {"scenario", "check", "dof", "unit", "rms_error", "rms_sigma", "error_over_sigma", "mean_anees", "keff",
                 "test", "passes"});
  std::ostringstream os;
  os << "study: " << scenarios.size() << " scenarios x " << opt.mc.runs << " runs; per state group at the end of the run: "
     << "RMS error over the runs, RMS of the filter's sigma, their ratio, and the NEES test of rins consistency "
     << "(before the ZUPTs, --min-fraction " << fixed(opt.min_fraction, 2) << ")\n";
  os << pad("scenario", 24, true) << pad("group", 12, true) << pad("unit", 7, true) << pad("RMS error", 12)
     << pad("RMS sigma", 12) << pad("ratio", 7) << pad("ANEES/dof", 10) << pad("test", 10) << pad("NEES", 6) << '\n';
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    const filter::ConsistencyResult& r = results[i];
    const filter::NeesAt at = filter::NeesAt::Prior;
    int failed = 0;
    for (int c = 1; c < r.checks; ++c) {
      const std::string name(filter::nees_check_name(r.layout, c));
      const DisplayUnit u = display_unit(name);
      const double err = block_rms(r.final_rms_error, r.layout, c) / u.si,
                   sig = block_rms(r.final_rms_sigma, r.layout, c) / u.si;
      const filter::NeesTest test = filter::nees_test_applied(r, at, c, opt.min_fraction);
      const bool pass = filter::nees_check_passes(r, at, c, opt.min_fraction);
      failed += !pass;
      const double anees = r.at(at).mean[static_cast<std::size_t>(c)] / filter::nees_check_dof(r.layout, c);
      os << pad(scenarios[i].name, 24, true) << pad(name, 12, true) << pad(u.label, 7, true) << pad(fmt(err), 12)
         << pad(fmt(sig), 12) << pad(fixed(err / sig, 2), 7) << pad(fixed(anees, 3), 10)
         << pad(filter::nees_test_name(test), 10) << pad(pass ? "ok" : "FAIL", 6) << '\n';
      csv.write_cells({scenarios[i].name, name, static_cast<double>(filter::nees_check_dof(r.layout, c)), std::string_view(u.label),
                       err, sig, err / sig, r.at(at).mean[static_cast<std::size_t>(c)],
                       r.at(at).keff[static_cast<std::size_t>(c)], filter::nees_test_name(test),
                       std::string_view(pass ? "yes" : "no")});
    }
    const bool nis_ok = r.nis_inside >= opt.min_fraction, white_ok = r.whiteness_inside >= opt.min_fraction;
    os << pad(scenarios[i].name, 24, true) << "NIS inside " << fixed(r.nis_inside, 3) << (nis_ok ? "" : " (FAIL)")
       << ", whiteness " << fixed(r.whiteness_inside, 3) << (white_ok ? "" : " (FAIL)") << "; "
       << (failed + !nis_ok + !white_ok == 0 ? "consistent" : "INCONSISTENT") << '\n';
  }
  csv.close();
  os << "  " << (out->dir() / "study.csv").string() << '\n';
  commit_and_print(*out, os.str());
  return kOk;
}

}  // namespace

Command add_study(CLI::App& app) {
  auto opt = std::make_shared<Options>();
  CLI::App* sub = add_command(
      app, "study",
      "Which rotation scheme? The Monte Carlo of rins consistency over several scenarios (seeds run.seed + j): one "
      "table of what the calibration leaves per state group at the end of the run (RMS error over the runs), what "
      "the filter says (RMS sigma), and the NEES verdict; write DIR/study.csv");
  sub->add_option("scenarios", opt->configs, "scenario YAML files")->required();
  sub->add_option("--runs", opt->mc.runs, "runs per scenario")->capture_default_str()->check(CLI::Range(2, 100000));
  sub->add_option("--duration-s", opt->duration_s, "simulated duration in s (overrides run.duration_s)")
      ->check(bounded(0.0, config::kMaxDurationS, true));
  sub->add_option("--min-fraction", opt->min_fraction, "as in rins consistency")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--threads", opt->mc.threads, "worker threads (0: one per core)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  sub->add_option("--out", opt->out, "output directory")->capture_default_str();
  sub->footer("The verdicts are those of rins consistency with its defaults (see its --help); the exit status is 0 "
              "whatever they are: a study reports.\n" +
              exit_status_line());
  return {sub, [opt] { opt->exit_code = run(*opt); }, [opt] { return opt->exit_code; }};
}

}  // namespace rins::tools::cli
