// rins navigate: free-inertial navigation of an IMU log with the scenario's prior calibration.

#include <iomanip>
#include <iostream>
#include <memory>
#include <cmath>
#include <numbers>
#include <optional>
#include <sstream>

#include "tools/commands.hpp"
#include "tools/plot.hpp"
#include "tools/align.hpp"
#include "tools/log_io.hpp"
#include "models/units.hpp"

namespace rins::tools::cli {
namespace {


}  // namespace

void print_summary(std::ostream& os, const NavigateSummary& s) {
  const auto flags = os.flags();
  os << std::fixed << "navigated " << s.rows << " rows, " << std::setprecision(3) << s.t1 - s.t0 << " s (t = " << s.t0
     << " to " << s.t1 << " s) in " << s.wall_s << " s wall time\n";
  if (s.have_truth) {
    const Eigen::Vector3d max_phi = s.max_abs_attitude_error_rad / units::kArcsecToRad;
    const Eigen::Vector3d final_phi = s.final_attitude_error_rad / units::kArcsecToRad;
    os << std::setprecision(3) << "  horizontal velocity error   max " << 1e3 * s.max_horizontal_velocity_error_m_s
       << " mm/s, final " << 1e3 * s.final_horizontal_velocity_error_m_s << " mm/s\n"
       << std::setprecision(2) << "  attitude error (E, N, U)    max |phi| " << max_phi.x() << ", " << max_phi.y()
       << ", " << max_phi.z() << " arcsec; final " << final_phi.x() << ", " << final_phi.y() << ", " << final_phi.z()
       << " arcsec\n"
       << std::setprecision(3) << "  horizontal position error   final " << s.final_horizontal_position_error_m
       << " m\n";
  } else {
    const nav::NavState& f = s.final_state;
    const Eigen::Vector3d drift = models::position_difference_enu(f.position, s.initial_state.position);
    os << std::setprecision(4) << "  final velocity (E, N, U)    " << f.v_n.x() << ", " << f.v_n.y() << ", "
       << f.v_n.z() << " m/s\n"
       << std::setprecision(8) << "  final position              lat " << f.position.lat_rad / units::kDegToRad << " deg, lon "
       << f.position.lon_rad / units::kDegToRad << " deg, h " << std::setprecision(3) << f.position.height_m << " m\n"
       << "  drift from the start (E, N) " << drift.x() << ", " << drift.y() << " m\n";
  }
  os << "  " << gap_summary_line(s.gaps) << '\n';
  os << "  solution   " << s.nav_path.string();
  if (s.rows_written != s.rows) os << " (" << s.rows_written << " rows: --nav-rate-hz " << format_double(s.rows_rate_hz) << ")";
  os << '\n' << "  scenario   " << s.resolved_path.string() << '\n';
  if (!s.gaps_path.empty()) os << "  gaps       " << s.gaps_path.string() << '\n';
  os.flags(flags);
}

Command add_navigate(CLI::App& app) {
  struct Options {
    ScenarioOptions scenario;
    LogOptions log;
    std::string out = "out/navigate";
    std::optional<double> align_s;
    double rows_rate_hz = 0.0;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = add_command(
      app, "navigate",
      "Free-inertial navigation of an IMU log with the scenario's prior calibration: write DIR/nav.csv (with the "
      "errors when a truth is given) and DIR/scenario.resolved.yaml");
  opt->scenario.add_to(*sub, /*overrides=*/false);
  opt->log.add_to(*sub, /*required=*/true, "truth CSV with the log's times: adds the errors to nav.csv");
  sub->add_option("--out", opt->out, "output directory")->capture_default_str();
  sub->add_option("--align", opt->align_s,
                  "the site attitude is not known: align over the first S seconds at rest (coarse, then the fine "
                  "ZUPT/gyrocompassing filter; the gimbals may turn) and navigate from there with the aligned "
                  "attitude and compensation; prints heading, pitch, roll with 1 sigma");
  sub->add_option("--nav-rate-hz", opt->rows_rate_hz,
                  "rows of nav.csv per second (0: every sample; the printed figures are over every sample either way)")
      ->capture_default_str()
      ->check(bounded(0.0, 10000.0));
  add_plots_flag(*sub, &opt->out);
  return {sub, [opt] {
            const config::Scenario scenario = opt->log.load(opt->scenario);
            NavigateInputs in{opt->log.source.log_path, opt->log.source.truth_path, opt->out, opt->log.source.reader,
                              opt->log.source.log_format, std::nullopt, opt->rows_rate_hz};
            if (opt->align_s && !(*opt->align_s > 0.0 && std::isfinite(*opt->align_s)))
              throw InputError("--align: S must be a number of seconds > 0 (got " + format_double(*opt->align_s) + ")");
            OutputFolder out(opt->out, "navigate");
            NavigateSummary s;
            std::optional<AlignmentSummary> aligned;
            {
              Progress progress("navigate");
              if (opt->align_s) {
                aligned = align_source(scenario, log_source(scenario, in), *opt->align_s);
                in.start = navigation_start(*aligned);
              }
              s = navigate_log(scenario, in, out, progress.callback());
            }
            std::ostringstream text;
            if (aligned) print_alignment(text, *aligned);
            print_summary(text, s);
            commit_and_print(out, text.str());
          }};
}

}  // namespace rins::tools::cli
