// rins: the command line of the estimation engine (docs/DESIGN.md §6), git-style subcommands.

#include "tools/commands.hpp"
#include "tools/plot.hpp"

int main(int argc, char** argv) {
  using namespace rins::tools::cli;
  CLI::App app{"rins: estimation engine for dual-axis rotational inertial navigation systems", "rins"};
  app.set_version_flag("--version", std::string("rins ") + RINS_VERSION);
  app.require_subcommand(0, 1);
  const std::vector<Command> commands = {add_simulate(app), add_navigate(app), add_run(app),
                                         add_calibrate(app), add_fit(app), add_smooth(app), add_allan(app), add_consistency(app), add_observability(app),
                                         add_tune(app), add_study(app), add_plot(app), add_convert(app)};
  app.footer(exit_status_table() + "Run 'rins <command> --help' for the options of a command.");
  return run_main(app, commands, argc, argv);
}
