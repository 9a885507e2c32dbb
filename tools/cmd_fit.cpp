// rins fit: the paper's backward, velocity-based batch calibration (Zhang et al. 2015 §4;
// filter/offline/paper_fit.hpp) over a simulation of the scenario (default) or a log.

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>

#include "filter/offline/paper_fit.hpp"
#include "tools/commands.hpp"
#include "tools/csv.hpp"
#include "tools/offline.hpp"
#include "models/units.hpp"

namespace rins::tools::cli {
namespace {


void write_outputs(FitRun& run, const config::Scenario& scenario, OutputFolder& dir) {
  run.periods_path = dir.final_path("fit_periods.csv");
  CsvWriter periods(
      dir.temp("fit_periods.csv").string(),
      {"period",  "z_down",  "t_start",  "t_end",       "samples",         "fitted",         "omega_r_deg_s",
       "bx_E_ug", "by_E_ug", "C_E_m_s2", "D_E_m_s",     "bx_N_ug",         "by_N_ug",        "C_N_m_s2",
       "D_N_m_s", "bx_ug",   "by_ug",    "sigma_bx_ug", "sigma_by_ug",     "slope_up_ug",    "has_step",
       "A_x",     "B_x",     "A_y",      "B_y",         "dbeta_ax_arcsec", "dbeta_ay_arcsec"});
  for (const filter::PeriodFit& p : run.result.periods) {
    const auto trend = [&](const filter::AxisFit& a, int j) { return p.fitted ? a.trend[j] : 0.0; };
    const double row[] = {static_cast<double>(p.index),
                          p.z_down ? 1.0 : 0.0,
                          p.t_start,
                          p.t_end,
                          static_cast<double>(p.samples),
                          p.fitted ? 1.0 : 0.0,
                          p.omega_r / units::kDegToRad,
                          p.east.bias.x() / units::kMicroGToMPerS2,
                          p.east.bias.y() / units::kMicroGToMPerS2,
                          trend(p.east, 1),
                          trend(p.east, 0),
                          p.north.bias.x() / units::kMicroGToMPerS2,
                          p.north.bias.y() / units::kMicroGToMPerS2,
                          trend(p.north, 1),
                          trend(p.north, 0),
                          p.bias.x() / units::kMicroGToMPerS2,
                          p.bias.y() / units::kMicroGToMPerS2,
                          std::sqrt(p.bias_cov(0, 0)) / units::kMicroGToMPerS2,
                          std::sqrt(p.bias_cov(1, 1)) / units::kMicroGToMPerS2,
                          p.slope_up / units::kMicroGToMPerS2,
                          p.has_step ? 1.0 : 0.0,
                          p.eq21.A_x,
                          p.eq21.B_x,
                          p.eq21.A_y,
                          p.eq21.B_y,
                          p.dbeta_ax / units::kArcsecToRad,
                          p.dbeta_ay / units::kArcsecToRad};
    periods.write_row(row);
  }
  periods.close();
  run.final_path = dir.final_path("fit.csv");
  std::vector<std::string> columns{"name", "unit", "estimate", "sigma"};
  if (run.have_truth) columns.emplace_back("truth");
  CsvWriter file(dir.temp("fit.csv").string(), columns);
  for (const filter::CalibrationRow& r : run.table) {
    if (run.have_truth)
      file.write_cells({r.name, r.unit, r.estimate, r.sigma, r.truth ? CsvCell(*r.truth) : CsvCell()});
    else
      file.write_cells({r.name, r.unit, r.estimate, r.sigma});
  }
  file.close();
  run.resolved_path = write_resolved_beside(scenario, dir);
}

void print(std::ostream& os, const FitRun& run, const filter::FitOptions& o) {
  const filter::FitResult& r = run.result;
  char line[256];
  const auto put = [&](const char* fmt, auto... args) {
    std::snprintf(line, sizeof line, fmt, args...);
    os << line;
  };
  put("paper fit (Zhang et al. 2015 Eq 21-23) over t = %.3f to %.3f s, %zu samples, %.3f s wall time\n", run.t0, run.t1,
      run.samples, run.wall_s);
  put("per period: v_k = b_x Int(C_s^n e_x)_k dt + b_y Int(C_s^n e_y)_k dt + trend of order %d (+ Z-turn lever arms),\n"
      "k = E, N; b = equivalent accelerometer bias in s [ug]; C, D: trend slope [mm/s/s] and offset [mm/s]\n",
      o.trend_order);
  put("%6s %4s %8s %8s | %8s %8s %8s %8s | %8s %8s %8s %8s | %8s %8s %7s %7s\n", "period", "Z", "t0", "t1", "bx_E",
      "by_E", "C_E", "D_E", "bx_N", "by_N", "C_N", "D_N", "bx", "by", "sig_bx", "sig_by");
  for (const filter::PeriodFit& p : r.periods) {
    put("%6d %4s %8.1f %8.1f", p.index, p.z_down ? "down" : "up", p.t_start, p.t_end);
    if (!p.fitted) {
      os << "   (too little Z turn to fit)\n";
      continue;
    }
    for (const filter::AxisFit* a : {&p.east, &p.north})
      put(" | %8.3f %8.3f %8.4f %8.2f", a->bias.x() / units::kMicroGToMPerS2, a->bias.y() / units::kMicroGToMPerS2, 1e3 * a->trend[1],
          1e3 * a->trend[0]);
    put(" | %8.3f %8.3f %7.3f %7.3f\n", p.bias.x() / units::kMicroGToMPerS2, p.bias.y() / units::kMicroGToMPerS2,
        std::sqrt(p.bias_cov(0, 0)) / units::kMicroGToMPerS2, std::sqrt(p.bias_cov(1, 1)) / units::kMicroGToMPerS2);
  }
  put("Table 1 form, Z-down periods (%s; A_x = 2dbeta_ax g/w, B_x = -2dbeta_ay g/w, A_y = -2dbeta_ay g/w, "
      "B_y = -2dbeta_ax g/w) [m/s]:\n",
      o.bias_calibrated_z_up ? "nabla' = -b_D, the prior bias calibrated with Z up" : "nabla' = b_U - b_D");
  put("%6s %6s %9s %9s %9s %9s %10s %10s\n", "test", "period", "A_x", "B_x", "A_y", "B_y", "dbeta_ax", "dbeta_ay");
  int test = 0;
  for (const filter::PeriodFit& p : r.periods)
    if (p.has_step)
      put("%6d %6d %9.5f %9.5f %9.5f %9.5f %10.3f %10.3f\n", ++test, p.index, p.eq21.A_x, p.eq21.B_x, p.eq21.A_y,
          p.eq21.B_y, p.dbeta_ax / units::kArcsecToRad, p.dbeta_ay / units::kArcsecToRad);
  put("stages: %zu X turns; sigma: periods x%.2f (E vs N fits), dbeta x%.2f (Birge, %d dof), lever arms from %d dof\n",
      r.stages.size(), r.period_inflation, r.dbeta_birge, r.dbeta_dof, r.lever_dof);
  os << "final values (residuals to the prior: the correction to add to it"
     << (run.have_truth ? "; truth = true - prior" : "") << "):\n";
  if (run.have_truth)
    put("%-14s %10s %10s %10s %9s  unit\n", "parameter", "truth", "estimate", "sigma", "error/sig");
  else
    put("%-14s %10s %10s  unit\n", "parameter", "estimate", "sigma");
  for (const filter::CalibrationRow& row : run.table) {
    const int d = row.unit == "deg" || row.unit == "ug" ? 2 : 3;
    char truth[32] = "", ratio[32] = "";
    if (row.truth) {
      std::snprintf(truth, sizeof truth, " %10.*f", d, *row.truth);
      std::snprintf(ratio, sizeof ratio, " %9.2f", row.sigma > 0.0 ? *row.error() / row.sigma : 0.0);
    }
    put("%-14s%s %10.*f %10.*f%s  %s\n", row.name.c_str(), truth, d, row.estimate, d, row.sigma, ratio,
        row.unit.c_str());
  }
  if (!r.dbeta_valid)
    os << "dbeta: not determined (needs a fitted Z-down period and, unless the bias was calibrated with Z up, a Z-up "
          "one)\n";
  if (!r.lever_valid)
    os << "lever arms: not determined (needs an X turn with rest before and after and fitted periods)\n";
  if (const std::string g = gap_summary_line(run.gaps); !g.empty()) os << g << '\n';
  os << "  periods    " << run.periods_path.string() << '\n'
     << "  final      " << run.final_path.string() << '\n'
     << "  scenario   " << run.resolved_path.string() << '\n';
  if (run.gaps.policy == GapPolicy::Bridge && run.gaps.log) os << "  gaps       " << (run.final_path.parent_path() / "gaps.csv").string() << '\n';
}

}  // namespace

Command add_fit(CLI::App& app) {
  struct Options {
    ScenarioOptions scenario;
    LogOptions log;
    std::string out = "out/fit";
    int trend_order = filter::FitOptions{}.trend_order;
    bool z_up = false;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = add_command(
      app, "fit",
      "The paper's batch calibration (Zhang et al. 2015 Eq 21-23) from the free-inertial velocity error of the "
      "scenario simulated on the fly (default: the paper's experiment) or of a log: print the per-period fits in "
      "Table 1's form and the final values; write DIR/fit_periods.csv, fit.csv, scenario.resolved.yaml");
  opt->scenario.add_to(*sub, /*overrides=*/true);
  opt->log.add_to(*sub, /*required=*/false,
                  "truth CSV with the log's times: truth column (parameters from the scenario)");
  opt->log.simulation_only(*sub);
  sub->add_option("--out", opt->out, "output directory")->capture_default_str();
  sub->add_option("--trend-order", opt->trend_order, "polynomial trend per period (1: the paper's C t + D)")
      ->check(CLI::Range(0, 5))
      ->capture_default_str();
  sub->add_flag(
      "--bias-calibrated-z-up", opt->z_up,
      "the prior accelerometer bias is the Z-up equivalent bias (paper 3.1): dbeta from the Z-down periods alone");
  return {sub, [opt] {
            const auto [scenario, source] = opt->log.resolve(opt->scenario);
            OutputFolder out(opt->out, "fit");
            filter::FitOptions o = filter::fit_options_for(scenario.sim.site);
            o.trend_order = opt->trend_order;
            o.bias_calibrated_z_up = opt->z_up;
            FitRun run;
            {
              Progress progress("fit");
              run = fit_source(scenario, source, o, progress.callback());
            }
            write_outputs(run, scenario, out);
            write_gaps_csv(run.gaps, out);
            std::ostringstream text;
            print(text, run, o);
            commit_and_print(out, text.str());
          }};
}

}  // namespace rins::tools::cli
