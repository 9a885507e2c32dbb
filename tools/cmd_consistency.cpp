// rins consistency: Monte Carlo NEES/NIS consistency of the calibration filter
// (docs/DESIGN.md §3.4).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "filter/analysis/consistency.hpp"
#include "tools/commands.hpp"
#include "tools/monte_carlo.hpp"
#include "tools/processes.hpp"
#include "tools/plot.hpp"

namespace rins::tools::cli {
namespace {

constexpr const char* kNis = "nis";
constexpr const char* kWhiteness = "whiteness";

/// Every name --gate-blocks accepts, "all" expanded.
std::vector<std::string> gate_names(filter::LayoutKind layout) {
  std::vector<std::string> v;
  for (int c = 0; c < filter::nees_check_count(layout); ++c) v.emplace_back(filter::nees_check_name(layout, c));
  v.emplace_back(kNis);
  v.emplace_back(kWhiteness);
  return v;
}

std::vector<std::string> parse_gate(const std::string& text, filter::LayoutKind layout) {
  const std::vector<std::string> known = gate_names(layout);
  if (text == "all") return known;
  if (text == "none") return {};
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    if (std::find(known.begin(), known.end(), item) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InputError("--gate-blocks: unknown check '" + item + "' of layout " +
                       std::string(filter::layout_name(layout)) + " (all, none, or a comma list of: " + list + ")");
    }
    out.push_back(item);
  }
  return out;
}

void write_csv(const filter::ConsistencyResult& r, OutputFolder& dir) {
  std::vector<std::string> cols{"t"};
  for (int c = 0; c < r.checks; ++c)
    for (const char* suffix : {"", "_post", "_lower", "_upper"})
      cols.push_back(std::string(filter::nees_check_name(r.layout, c)) + suffix);
  CsvWriter nees(dir.temp("nees.csv").string(), cols);
  std::vector<double> row(cols.size());
  for (std::size_t k = 0; k < r.t.size(); ++k) {
    row[0] = r.t[k];
    for (std::size_t c = 0; c < static_cast<std::size_t>(r.checks); ++c) {
      row[1 + 4 * c] = r.at(filter::NeesAt::Prior).anees[k][c];
      row[2 + 4 * c] = r.at(filter::NeesAt::Posterior).anees[k][c];
      row[3 + 4 * c] = r.nees_bounds[c].lower;
      row[4 + 4 * c] = r.nees_bounds[c].upper;
    }
    nees.write_row(row);
  }
  nees.close();
  CsvWriter nis(dir.temp("nis.csv").string(), {"t", "nis", "nis_lower", "nis_upper"});
  for (std::size_t k = 0; k < r.nis_t.size(); ++k) {
    const double v[] = {r.nis_t[k], r.anis[k], r.nis_bounds.lower, r.nis_bounds.upper};
    nis.write_row(v);
  }
  nis.close();
}

struct Options {
  ScenarioOptions scenario;
  std::optional<filter::LayoutKind> layout;
  filter::ConsistencyOptions mc;
  double noise_scale = 1.0;
  std::optional<double> zupt_sigma_mm_s;
  std::string gate = "all";
  std::string nees_at = "prior";
  double min_fraction = 0.9;
  std::string out = "out/consistency";
  ExitCode exit_code = kOk;
};

void add_options(CLI::App& sub, Options& opt) {
  opt.scenario.add_to(sub, /*overrides=*/true);
  add_layout_option(sub, opt.layout);
  sub.get_option("--seed")->description("seed of the first run (run j has seed + j; default: run.seed)");
  sub.add_option("--runs", opt.mc.runs, "number of runs")->capture_default_str()->check(CLI::Range(2, 100000));
  sub.add_option("--noise-scale", opt.noise_scale,
                 "multiply the filter's process-noise densities and ZUPT sigma by K (mistuning check)")
      ->capture_default_str()
      ->check(bounded(1e-6, 1e6));
  sub.add_option("--zupt-sigma-mm-s", opt.zupt_sigma_mm_s, "override filter.zupt_sigma_mm_s (before --noise-scale)")
      ->check(bounded(1e-6, 1e6));
  sub.add_option("--gate-blocks", opt.gate,
                 "checks that decide the exit code: all, none, or a comma list of state, attitude, velocity, position, "
                 "gyro_bias, accel_bias, dbeta, lever_arm_y, lever_arm_z, nis, whiteness")
      ->capture_default_str();
  sub.add_option("--nees-at", opt.nees_at,
                 "gate on the NEES before (prior) or after (posterior) the ZUPT of each epoch; the simulated ZUPT is "
                 "noise-free, so the a-posteriori velocity NEES is far below its bounds for any ZUPT sigma")
      ->capture_default_str()
      ->check(CLI::IsMember({"prior", "posterior"}));
  sub.add_option("--min-fraction", opt.min_fraction,
                 "fraction of epochs inside the bounds a gated 'epochs' check (and the NIS, whiteness) needs")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  sub.add_option("--skip-s", opt.mc.skip_s, "epochs before this time are not counted")
      ->capture_default_str()
      ->check(bounded(0.0, config::kMaxDurationS));
  sub.add_option("--epoch-s", opt.mc.epoch_s, "evaluation grid, s (at least the sample interval)")
      ->capture_default_str()
      ->check(bounded(0.0, config::kMaxDurationS, true));
  sub.add_option("--lags", opt.mc.whiteness_lags, "whiteness: autocorrelation lags 1..L (ZUPT periods)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  sub.add_option("--threads", opt.mc.threads, "worker threads (0: one per core)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  sub.add_option("--out", opt.out, "output directory")->capture_default_str();
  sub.footer(
      "Tests. A NEES check is 'epochs' when its error decorrelates within the run: every state driven by process "
      "noise and K_eff, the effective number of independent epochs per run measured from the runs (the pooled "
      "per-epoch variance of the NEES over the variance of the runs' time-means), at least 9p(1-p)/(p-f)^2 for "
      "p = 0.95 and f = --min-fraction (171 for f = 0.9); it passes if the fraction of the epochs from --skip-s whose "
      "average NEES is inside its two-sided 95 % bounds is >= f. So do the NIS and (for the autocorrelations inside "
      "±1.96/√K) the whiteness. A check with a state of zero process noise ('constant': with the shipped tuning "
      "dbeta, lever_arm_y, lever_arm_z and the whole state) or with K_eff below that ('slow': e.g. a drift the "
      "scheme observes weakly, the unobservable position) keeps about one error draw per run, so its per-epoch "
      "fraction is a few correlated trials whatever --runs; it passes if the average NEES of the last epoch (an "
      "average of N independent chi-square variables) is inside its two-sided 99 % bounds and the time-mean average "
      "NEES is inside dof ± t(N-1, 99.5 %) times its standard error, the spread of the runs' own time-means over "
      "sqrt(N) (every correlation within a run is in it). Each line of the table names its test, figure and "
      "bounds.\n" +
      exit_status_line() + "\nExit status " + std::to_string(kInconsistent) +
      ": the filter is inconsistent: a gated check fails its test.");
}

/// The gated checks and those of them that failed.
struct Gate {
  std::vector<std::string> gated;
  double min_fraction = 0.9;
  std::vector<std::string> failed;
  /// "-" if `name` is not gated, else "ok" or "FAIL" (recorded with `why`).
  const char* operator()(const std::string& name, bool pass, const std::string& why) {
    const bool g = std::find(gated.begin(), gated.end(), name) != gated.end();
    if (g && !pass) failed.push_back(name + " (" + why + ")");
    return !g ? "-" : pass ? "ok" : "FAIL";
  }
};

std::string interval(const filter::Interval& b) { return "[" + fixed(b.lower, 3) + ", " + fixed(b.upper, 3) + "]"; }

/// The test of NEES check `c` and its figures against their bounds, as the table's last column says it.
std::string nees_verdict(const filter::ConsistencyResult& r, filter::NeesAt at, std::size_t c, double min_fraction) {
  const filter::NeesSeries& ns = r.at(at);
  if (filter::nees_test_applied(r, at, static_cast<int>(c), min_fraction) == filter::NeesTest::PerEpoch)
    return "inside " + fixed(ns.inside[c], 3) + (ns.inside[c] >= min_fraction ? " >= " : " < ") + fixed(min_fraction, 2);
  const bool last_ok = r.last_bounds[c].contains(ns.last[c]), mean_ok = ns.mean_band[c].contains(ns.mean[c]);
  return "last " + fixed(ns.last[c], 3) + (last_ok ? " in " : " NOT in ") + interval(r.last_bounds[c]) + ", mean " +
         fixed(ns.mean[c], 3) + (mean_ok ? " in " : " NOT in ") + interval(ns.mean_band[c]);
}

/// The checks, one a row: NEES of each block (`ns`, gated; `other`: at the other side of the ZUPTs), NIS, whiteness.
void print_table(std::ostream& os, const filter::ConsistencyResult& r, const filter::NeesSeries& ns,
                 const filter::NeesSeries& other, bool prior, Gate& gate) {
  const filter::NeesAt at = prior ? filter::NeesAt::Prior : filter::NeesAt::Posterior;
  os << pad("check", 13, true) << pad("dof", 4) << pad("mean", 10) << pad("lower", 10) << pad("upper", 10)
     << pad("inside", 8) << pad("below", 8) << pad("above", 8) << pad("last", 10) << pad(prior ? "after" : "before", 8)
     << pad("K_eff", 8) << pad("test", 10) << pad("gate", 6) << "  figure against its bounds\n";
  for (int c = 0; c < r.checks; ++c) {
    const std::size_t ci = static_cast<std::size_t>(c);
    const std::string name(filter::nees_check_name(r.layout, c));
    const std::string verdict = nees_verdict(r, at, ci, gate.min_fraction);
    const filter::NeesTest test = filter::nees_test_applied(r, at, c, gate.min_fraction);
    const bool pass = filter::nees_check_passes(r, at, c, gate.min_fraction);
    os << pad(name, 13, true) << pad(std::to_string(filter::nees_check_dof(r.layout, c)), 4) << pad(fixed(ns.mean[ci], 3), 10)
       << pad(fixed(r.nees_bounds[ci].lower, 3), 10) << pad(fixed(r.nees_bounds[ci].upper, 3), 10)
       << pad(fixed(ns.inside[ci], 3), 8) << pad(fixed(ns.below[ci], 3), 8) << pad(fixed(ns.above[ci], 3), 8)
       << pad(fixed(ns.last[ci], 3), 10) << pad(fixed(other.mean[ci], 3), 8)
       << pad(fixed(ns.keff[ci], 1), 8) << pad(filter::nees_test_name(test), 10) << pad(gate(name, pass, verdict), 6)
       << "  " << verdict << '\n';
  }
  const std::string nis_verdict = "inside " + fixed(r.nis_inside, 3) + (r.nis_inside >= gate.min_fraction ? " >= " : " < ") +
                                  fixed(gate.min_fraction, 2);
  os << pad(kNis, 13, true) << pad("3", 4) << pad(fixed(r.nis_mean, 3), 10) << pad(fixed(r.nis_bounds.lower, 3), 10)
     << pad(fixed(r.nis_bounds.upper, 3), 10) << pad(fixed(r.nis_inside, 3), 8) << pad(fixed(r.nis_below, 3), 8)
     << pad(fixed(r.nis_above, 3), 8) << pad("", 10) << pad("", 8) << pad("", 8) << pad("epochs", 10)
     << pad(gate(kNis, r.nis_inside >= gate.min_fraction, nis_verdict), 6) << "  " << nis_verdict << '\n';
  os << pad(kWhiteness, 13, true) << "  autocorrelation of the normalized ZUPT innovations, lags 1.." << r.lags << ": "
     << fixed(r.whiteness_inside, 3) << " inside +-" << fixed(r.whiteness_bound, 4) << " (1.96/sqrt K), mean rho(1) "
     << fixed(r.mean_rho1, 3) << "  "
     << gate(kWhiteness, r.whiteness_inside >= gate.min_fraction,
             "inside " + fixed(r.whiteness_inside, 3) + " < " + fixed(gate.min_fraction, 2))
     << '\n';
  os << "tests: epochs = fraction of the epochs whose ANEES is inside the per-epoch " << fixed(100 * r.confidence, 0)
     << " % bounds >= --min-fraction, for a check that decorrelates within the run (K_eff, independent epochs per "
        "run, >= "
     << fixed(filter::min_effective_epochs(r.confidence, gate.min_fraction), 0)
     << "); constant (a state with zero process noise) and slow (K_eff below that) = the last epoch's ANEES inside "
        "its two-sided "
     << fixed(100 * r.final_confidence, 0)
     << " % chi-square bounds and the time-mean ANEES inside dof +- t * its standard error from the runs' "
        "time-means\n";
}

/// A figure of summary.csv: empty where the runs gave none (NaN: no epoch to average).
CsvCell figure(double v) { return std::isnan(v) ? CsvCell() : CsvCell(v); }

/// DIR/summary.csv: the table's numbers.
void write_summary(const filter::ConsistencyResult& r, filter::NeesAt at, double min_fraction, OutputFolder& dir) {
  const filter::NeesSeries& ns = r.at(at);
  const filter::NeesSeries& other = r.at(at == filter::NeesAt::Prior ? filter::NeesAt::Posterior : filter::NeesAt::Prior);
  CsvWriter s(dir.temp("summary.csv").string(),
              {"check", "dof", "mean", "lower", "upper", "inside", "below", "above", "mean_other", "test", "last",
               "last_lower", "last_upper", "keff", "mean_se", "mean_lower", "mean_upper"});
  for (int c = 0; c < r.checks; ++c) {
    const std::size_t ci = static_cast<std::size_t>(c);
    s.write_cells({filter::nees_check_name(r.layout, c), static_cast<double>(filter::nees_check_dof(r.layout, c)), figure(ns.mean[ci]),
                   r.nees_bounds[ci].lower, r.nees_bounds[ci].upper, figure(ns.inside[ci]), figure(ns.below[ci]),
                   figure(ns.above[ci]), figure(other.mean[ci]), filter::nees_test_name(filter::nees_test_applied(r, at, c, min_fraction)),
                   figure(ns.last[ci]), r.last_bounds[ci].lower, r.last_bounds[ci].upper, figure(ns.keff[ci]),
                   figure(ns.mean_se[ci]), figure(ns.mean_band[ci].lower), figure(ns.mean_band[ci].upper)});
  }
  s.write_cells({"nis", 3.0, figure(r.nis_mean), r.nis_bounds.lower, r.nis_bounds.upper, figure(r.nis_inside),
                 figure(r.nis_below), figure(r.nis_above), CsvCell(), "epochs", CsvCell(), CsvCell(), CsvCell(), CsvCell(),
                 CsvCell(), CsvCell(), CsvCell()});
  s.write_cells({"whiteness", CsvCell(), figure(r.mean_rho1), -r.whiteness_bound, r.whiteness_bound,
                 figure(r.whiteness_inside), CsvCell(), CsvCell(), CsvCell(), CsvCell(), CsvCell(), CsvCell(),
                 CsvCell(), CsvCell(), CsvCell(), CsvCell(), CsvCell()});
  s.close();
}

ExitCode run(const Options& opt) {
  config::Scenario scenario = opt.scenario.load();
  if (opt.layout) scenario.filter.layout = *opt.layout;
  Gate gate{parse_gate(opt.gate, scenario.filter.layout), opt.min_fraction, {}};
  if (!(opt.mc.skip_s >= 0.0) || opt.mc.skip_s >= scenario.sim.duration_s)
    throw InputError("--skip-s must be >= 0 and shorter than the run (" + fixed(scenario.sim.duration_s, 1) + " s)");
  filter::SimulationSetup setup{scenario.sim, scenario.prior, scenario.filter};
  if (opt.zupt_sigma_mm_s) setup.filter.zupt_sigma_m_s = 1e-3 * *opt.zupt_sigma_mm_s;
  setup.filter = filter::scale_noise(setup.filter, opt.noise_scale);
  filter::ConsistencyOptions mc = opt.mc;
  mc.first_seed = scenario.sim.seed;
  // Under mpirun only rank 0 writes; a failure to set up its output waits for the gather, so that
  // no rank is left blocked in it.
  const Processes& procs = processes();
  std::optional<OutputFolder> out;
  std::exception_ptr early;
  if (procs.root()) try {
      out.emplace(opt.out, "consistency");
      write_resolved_beside(scenario, *out);
    } catch (...) {
      if (!procs.distributed()) throw;
      early = std::current_exception();
    }
  const filter::ConsistencyResult r = run_monte_carlo(setup, mc);
  if (early) std::rethrow_exception(early);
  if (!procs.root()) return kOk;  // a helper rank: its share of the runs, no output
  OutputFolder& folder = *out;
  const std::filesystem::path& dir = folder.dir();
  if (r.health_failures > 0)
    throw NumericalError("consistency: " + std::to_string(r.health_failures) +
                         " covariance health failures in the runs (a covariance entry not finite or a variance not > "
                         "0): the filter's covariance is no longer positive definite, so NEES and NIS mean nothing; "
                         "look at the filter's initial_sigma and noise values and at --noise-scale");
  write_csv(r, folder);

  const bool prior = opt.nees_at == "prior";
  const filter::NeesSeries& ns = r.at(prior ? filter::NeesAt::Prior : filter::NeesAt::Posterior);
  const filter::NeesSeries& other = r.at(prior ? filter::NeesAt::Posterior : filter::NeesAt::Prior);
  std::ostringstream os;
  os << "consistency of " << scenario.name << ": " << r.runs << " runs x " << fixed(scenario.sim.duration_s, 0)
     << " s (seeds " << mc.first_seed << ".." << mc.first_seed + static_cast<std::uint64_t>(r.runs) - 1
     << "), filter noise x" << opt.noise_scale << ", ZUPT sigma " << fixed(1e3 * setup.filter.zupt_sigma_m_s, 4)
     << " mm/s; epochs every " << mc.epoch_s << " s from " << mc.skip_s << " s, 95 % bounds of the average per epoch, 99 % of the last epoch's; NEES "
     << (prior ? "before" : "after") << " the epoch's ZUPT\n";
  print_table(os, r, ns, other, prior, gate);
  if (r.nis_excluded > 0)
    os << "NIS: " << r.nis_excluded << " grid epochs left out (ZUPT rejected by the gate in some run)\n";
  os << "wall time " << fixed(r.wall_s, 1) << " s; " << r.health_failures << " covariance health failures\n"
     << "  " << (dir / "nees.csv").string() << "\n  " << (dir / "nis.csv").string() << '\n';
  write_summary(r, prior ? filter::NeesAt::Prior : filter::NeesAt::Posterior, gate.min_fraction, folder);
  if (gate.failed.empty()) {
    os << "consistent: every gated check passes its test\n";
  } else {
    std::string list;
    for (const auto& f : gate.failed) list += (list.empty() ? "" : ", ") + f;
    os << "INCONSISTENT: " << list << '\n';
  }
  commit_and_print(folder, os.str(), {scenario.name});
  return gate.failed.empty() ? kOk : kInconsistent;
}

}  // namespace

Command add_consistency(CLI::App& app) {
  auto opt = std::make_shared<Options>();
  CLI::App* sub = add_command(
      app, "consistency",
      "Monte Carlo covariance consistency of the calibration filter: N seeded simulations of the scenario (truth and "
      "initial errors drawn from the filter's initial covariance, fresh noise), average NEES of the state and of each "
      "block, average NIS of the ZUPTs, innovation whiteness; write DIR/nees.csv, nis.csv, summary.csv");
  add_options(*sub, *opt);
  add_plots_flag(*sub, &opt->out);
  return {sub, [opt] { opt->exit_code = run(*opt); }, [opt] { return opt->exit_code; }};
}

}  // namespace rins::tools::cli
