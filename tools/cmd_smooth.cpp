// rins smooth: the iterated offline smoother (docs/DESIGN.md §3.3; filter/offline/smoother.hpp)
// over a simulation of the scenario (default) or a log — the best offline calibration, with the
// CHOLMOD batch solver's figures per iteration.

#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "tools/commands.hpp"
#include "tools/offline.hpp"

namespace rins::tools::cli {
namespace {

void print(std::ostream& os, const SmoothRun& run, const SmoothOptions& o, const std::filesystem::path& dir) {
  const filter::IteratedSmoothing& r = run.result;
  char line[320];
  const auto put = [&](const char* fmt, auto... args) {
    std::snprintf(line, sizeof line, fmt, args...);
    os << line;
  };
  put("smoothed calibration over t = %.3f to %.3f s (%zu samples, %zu steps, %zu ZUPTs); biases at the end, "
      "residuals to the prior\n",
      run.t0, run.t1, run.samples, r.steps, r.zupts);
  print_calibration_table(os, run.table, run.have_truth);
  if (o.kind == filter::SmootherKind::Rts)
    put("smoother: RTS, %d iterations\n", r.iterations);
  else if (o.kind == filter::SmootherKind::FixedPoint)
    put("smoother: fixed point (the forward filter augmented with the initial states, nothing kept per epoch), "
        "%d iterations\n", r.iterations);
  else
    put("smoother: batch least squares, CHOLMOD %s LLᵀ, natural ordering (epochs in time, the constants last: "
        "no fill outside the band and the last rows), %d iterations\n",
        o.method == filter::BatchMethod::Supernodal ? "supernodal" : "simplicial", r.iterations);
  put("%9s %12s %12s %12s %8s %10s %9s %11s %9s\n", "iteration", "correction", "unknowns", "nnz(J)", "fill",
      "assemble s", "analyse s", "factorize s", "solve s");
  for (std::size_t i = 0; i < r.correction_norms.size(); ++i) {
    if (i < r.solver_stats.size()) {
      const auto& st = r.solver_stats[i];
      put("%9zu %12.3e %12zu %12zu %8.3f %10.2f %9.2f %11.2f %9.2f\n", i + 1, r.correction_norms[i], st.unknowns,
          st.nnz_matrix, st.nnz_factor / static_cast<double>(st.nnz_matrix), st.assemble_s, st.analyse_s,
          st.factorize_s, st.solve_s);
    } else {
      put("%9zu %12.3e\n", i + 1, r.correction_norms[i]);
    }
  }
  put("(correction: size of the iteration's correction in prior σ; fill: nnz(L)/nnz(J))\n");
  put("%.1f s wall time, peak resident memory %.0f MB\n", run.wall_s, peak_rss_bytes() / 1e6);
  os << "  calibration  " << (dir / "calibration.yaml").string() << '\n'
     << "  iterations   " << (dir / "smoother.csv").string() << '\n'
     << "  scenario     " << (dir / kResolvedScenarioFile).string() << '\n';
}

void write_outputs(const SmoothRun& run, const config::Scenario& scenario, OutputFolder& dir) {
  write_calibration_yaml(dir.temp("calibration.yaml"), run.result.calibration_end,
                         "rins smooth: the smoothed calibration (biases at t = " + format_double(run.t1) +
                             " s), as the prior: section of a scenario (paste it there)");
  CsvWriter csv(dir.temp("smoother.csv").string(),
                {"iteration", "correction", "unknowns", "nnz_J", "nnz_L", "assemble_s", "analyse_s", "factorize_s",
                 "solve_s"});
  const filter::IteratedSmoothing& r = run.result;
  for (std::size_t i = 0; i < r.correction_norms.size(); ++i) {
    const filter::BatchStats st = i < r.solver_stats.size() ? r.solver_stats[i] : filter::BatchStats{};
    const double row[] = {static_cast<double>(i + 1), r.correction_norms[i], static_cast<double>(st.unknowns),
                          static_cast<double>(st.nnz_matrix), st.nnz_factor, st.assemble_s, st.analyse_s,
                          st.factorize_s, st.solve_s};
    csv.write_row(row);
  }
  csv.close();
  write_resolved_beside(scenario, dir);
}

}  // namespace

Command add_smooth(CLI::App& app) {
  struct Options {
    ScenarioOptions scenario;
    LogOptions log;
    std::string out = "out/smooth";
    SmoothOptions smooth;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = add_command(
      app, "smooth",
      "The iterated offline smoother over the scenario simulated on the fly (default: the paper's experiment) or a "
      "log: the fixed-point smoother run while the linear model is recorded (or the whole run as one sparse "
      "least-squares problem solved with CHOLMOD, or the RTS smoother), "
      "re-linearized about the smoothed trajectory; print the calibration table and the solver's figures; write "
      "DIR/calibration.yaml, smoother.csv, scenario.resolved.yaml");
  opt->scenario.add_to(*sub, /*overrides=*/true);
  opt->log.add_to(*sub, /*required=*/false,
                  "truth CSV with the log's times: truth column (parameters from the scenario)");
  opt->log.simulation_only(*sub);
  sub->add_option("--out", opt->out, "output directory")->capture_default_str();
  const std::map<std::string, filter::SmootherKind> kinds{{"fixed-point", filter::SmootherKind::FixedPoint},
                                                          {"batch", filter::SmootherKind::Batch},
                                                          {"rts", filter::SmootherKind::Rts}};
  const std::map<std::string, filter::BatchMethod> methods{
      {"supernodal", filter::BatchMethod::Supernodal},
      {"simplicial", filter::BatchMethod::Simplicial}};
  sub->add_option("--method", opt->smooth.kind,
                  "fixed-point (streamed, no per-epoch memory), batch (CHOLMOD sparse least squares) or rts")
      ->transform(CLI::CheckedTransformer(kinds, CLI::ignore_case))
      ->default_str("fixed-point");
  sub->add_option("--cholmod", opt->smooth.method, "CHOLMOD factorization: supernodal or simplicial")
      ->transform(CLI::CheckedTransformer(methods, CLI::ignore_case))
      ->default_str("supernodal");
  sub->add_option("--iterations", opt->smooth.iterations,
                  "re-linearizations at most (stops earlier when the correction is below 1e-4 prior σ)")
      ->check(CLI::Range(1, 20))
      ->capture_default_str();
  return {sub, [opt] {
            const auto [scenario, source] = opt->log.resolve(opt->scenario);
            OutputFolder out(opt->out, "smooth");
            SmoothRun run;
            {
              Progress progress("smooth");
              run = smooth_source(scenario, source, opt->smooth, progress.callback());
            }
            write_outputs(run, scenario, out);
            std::ostringstream text;
            print(text, run, opt->smooth, opt->out);
            commit_and_print(out, text.str());
          }};
}

}  // namespace rins::tools::cli
