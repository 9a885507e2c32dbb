// rins observability: covariance analysis of the calibration states under rotation schemes.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "filter/analysis/observability.hpp"
#include "filter/offline/report.hpp"
#include "tools/commands.hpp"
#include "tools/plot.hpp"
#include "models/units.hpp"

namespace rins::tools::cli {
namespace {

/// The schemes compared by default: the paper's, the X-locked contrast, a 16-position scheme.
constexpr const char* kDefaultSchemes[] = {"config/zhang2015.yaml", "config/zhang2015-x-locked.yaml",
                                           "config/sixteen-position.yaml"};

std::filesystem::path find_shipped(const std::string& rel) {
  if (std::filesystem::is_regular_file(rel)) return rel;
  const auto in_source = std::filesystem::path(RINS_SOURCE_DIR) / rel;
  if (std::filesystem::is_regular_file(in_source)) return in_source;
  throw InputError(rel + " not found (looked in the current directory and in " + RINS_SOURCE_DIR +
                   "); give --config FILE");
}

/// Report unit of a calibration state and the factor SI → unit.
std::pair<const char*, double> unit_of(const filter::CalState& state) {
  const filter::ReportUnit u = filter::report_unit(state);
  return {u.name, 1.0 / u.si};
}

}  // namespace

Command add_observability(CLI::App& app) {
  struct Options {
    std::vector<std::string> configs;
    std::optional<double> duration_s;
    std::optional<filter::LayoutKind> layout;
    std::string out = "out/observability";
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = add_command(
      app, "observability",
      "Degree of observability of every calibration state under one or more rotation schemes (covariance analysis: "
      "the filter over a noise-free simulation of each scenario): sigma0, sigma_T, sigma_T/sigma0 and the class "
      "(observable < 0.1 <= weak <= 0.5 < unobservable), side by side; write DIR/observability.csv");
  sub->add_option("--config", opt->configs,
                  "scenario YAML file, repeatable (default: config/zhang2015.yaml, config/zhang2015-x-locked.yaml, "
                  "config/sixteen-position.yaml)");
  sub->add_option("--duration-s", opt->duration_s, "simulated duration in s (overrides run.duration_s)")
      ->check(bounded(0.0, config::kMaxDurationS, true));
  add_layout_option(*sub, opt->layout);
  sub->add_option("--out", opt->out, "output directory")->capture_default_str();
  add_plots_flag(*sub, &opt->out);
  return {sub, [opt] {
            std::vector<std::filesystem::path> paths;
            for (const auto& c : opt->configs) paths.push_back(resolve_config(c));
            if (paths.empty())
              for (const char* c : kDefaultSchemes) paths.push_back(find_shipped(c));
            OutputFolder folder(opt->out, "observability");
            std::vector<std::string> names;
            std::vector<filter::ObservabilityResult> results;
            for (const auto& p : paths) {
              note("scenario " + p.string());
              config::Scenario s = config::load_scenario(p.string());
              if (opt->duration_s) s.sim.duration_s = *opt->duration_s;
              if (opt->layout) s.filter.layout = *opt->layout;
              if (!results.empty() && s.filter.layout != results.front().layout)
                throw InputError(p.string() + ": filter.layout '" + std::string(filter::layout_name(s.filter.layout)) +
                                 "' differs from the first scenario's '" +
                                 std::string(filter::layout_name(results.front().layout)) +
                                 "': the table compares one layout (give --layout)");
              names.push_back(s.name);
              results.push_back(filter::analyze_observability({s.sim, s.prior, s.filter}));
              if (results.back().health_failures > 0)
                throw NumericalError("observability of " + p.string() + ": " +
                                     std::to_string(results.back().health_failures) +
                                     " covariance health failures (a covariance entry not finite or a variance not "
                                     "> 0): the covariance analysis means nothing; look at the filter's "
                                     "initial_sigma and noise values in the scenario");
            }
            const auto csv_path = folder.final_path("observability.csv");
            CsvWriter csv(folder.temp("observability.csv").string(),
                          {"scheme", "state", "unit", "sigma0", "sigma_T", "ratio", "eta", "class"});
            std::ostringstream os;
            os << "observability by covariance analysis over " << fmt(results.front().duration_s, "%.0f")
               << " s: sigma_T (report unit), sigma_T/sigma0, class (observable < " << filter::kObservableRatio
               << " <= weak <= " << filter::kUnobservableRatio << " < unobservable)\n";
            constexpr std::size_t kCol = 30;
            os << pad("state", 15, true) << pad("unit", 7, true) << pad("sigma0", 9);
            for (const auto& n : names) os << "  " << pad(n, kCol - 2, true);
            os << '\n';
            for (std::size_t si = 0; si < results.front().states.size(); ++si) {
              const auto [unit, k] = unit_of(results.front().states[si].state);
              os << pad(std::string(results.front().states[si].name), 15, true) << pad(unit, 7, true)
                 << pad(fmt(k * results.front().states[si].sigma0, "%.4g"), 9);
              for (std::size_t j = 0; j < results.size(); ++j) {
                const filter::StateObservability& st = results[j].states[si];
                os << "  " << pad(fmt(k * st.sigma_T, "%.3g"), 9) << pad(fmt(st.ratio(), "%.3f"), 7) << "  "
                   << pad(filter::to_string(st.klass()), kCol - 20, true);
                csv.write_cells({names[j], st.name, unit, k * st.sigma0, k * st.sigma_T, st.ratio(), st.eta(),
                                 filter::to_string(st.klass())});
              }
              os << '\n';
            }
            for (int which = 0; which < 2; ++which) {
              os << pad(which == 0 ? "corr(dbeta_ax, accel_bias_x)" : "corr(dbeta_ay, accel_bias_y)", 31, true);
              for (const auto& r : results)
                os << "  " << pad(fmt(which == 0 ? r.corr_dbeta_ax_accel_x : r.corr_dbeta_ay_accel_y, "%+.3f"), 9)
                   << std::string(kCol - 11, ' ');
              os << '\n';
            }
            for (std::size_t j = 0; j < results.size(); ++j) {
              csv.write_cells({names[j], "corr_dbeta_ax_accel_x", CsvCell(), CsvCell(), CsvCell(),
                               results[j].corr_dbeta_ax_accel_x, CsvCell(), CsvCell()});
              csv.write_cells({names[j], "corr_dbeta_ay_accel_y", CsvCell(), CsvCell(), CsvCell(),
                               results[j].corr_dbeta_ay_accel_y, CsvCell(), CsvCell()});
            }
            csv.close();
            os << "  " << csv_path.string() << '\n';
            commit_and_print(folder, os.str(), names);
          }};
}

}  // namespace rins::tools::cli
