// rins run: simulate a scenario and navigate its log against the truth, in one go.

#include <sstream>

#include "tools/commands.hpp"

namespace rins::tools::cli {

Command add_run(CLI::App& app) {
  return add_scenario_command(
      app, "run",
      "Simulate the scenario (default: the paper's experiment) and navigate its log against the truth: "
      "DIR/imu.csv, truth.csv, nav.csv, scenario.resolved.yaml",
      "out/run", [](const config::Scenario& scenario, OutputFolder& out) {
        SimulateSummary sim;
        {
          Progress progress("simulate");
          sim = simulate_to_files(scenario, out, progress.callback());
        }
        std::ostringstream text;
        print_summary(text, sim);
        NavigateInputs in;  // the log and truth just written, not yet committed
        in.log_path = out.temp("imu.csv").string();
        in.truth_path = out.temp("truth.csv").string();
        in.out_dir = out.dir();
        NavigateSummary nav;
        {
          Progress progress("navigate");
          nav = navigate_log(scenario, in, out, progress.callback());
        }
        print_summary(text, nav);
        commit_and_print(out, text.str());
      });
}

}  // namespace rins::tools::cli
