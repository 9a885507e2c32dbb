// rins simulate: the truth simulator over a scenario, to an IMU log and a truth file.

#include <iomanip>
#include <iostream>
#include <sstream>

#include "tools/commands.hpp"

namespace rins::tools::cli {

void print_summary(std::ostream& os, const SimulateSummary& s) {
  os << "simulated " << s.samples << " samples (+ the initial epoch t0): " << s.duration_s << " s at " << s.rate_hz
     << " Hz in " << std::fixed << std::setprecision(3) << s.wall_s << std::defaultfloat << " s wall time\n"
     << "  log        " << s.imu_path.string() << '\n'
     << "  truth      " << s.truth_path.string() << '\n'
     << "  scenario   " << s.resolved_path.string() << '\n';
}

Command add_simulate(CLI::App& app) {
  return add_scenario_command(
      app, "simulate", "Simulate a scenario: write DIR/imu.csv (IMU log), DIR/truth.csv and DIR/scenario.resolved.yaml",
      "out/simulate", [](const config::Scenario& scenario, OutputFolder& out) {
        SimulateSummary s;
        {
          Progress progress("simulate");
          s = simulate_to_files(scenario, out, progress.callback());
        }
        std::ostringstream text;
        print_summary(text, s);
        commit_and_print(out, text.str());
      });
}

}  // namespace rins::tools::cli
