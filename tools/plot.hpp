#pragma once
// The plot step of `rins plot DIR` and of `--plots`: runs the plotting script shipped with the CLI
// (tools/plot/rins_plot.py, Debian's python3-matplotlib, Agg backend) on an output folder, which
// writes DIR/plots/*.png and DIR/report.html. Plotting never changes the numerical outputs or the
// exit status of the command that asked for it: a missing python3 or matplotlib, or a failing
// script, gives one line on stderr.

#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "tools/cli_common.hpp"

namespace rins::tools::cli {

/// The plotting script: $RINS_PLOT_SCRIPT if set; else <directory of the rins executable>/../
/// share/rins/rins_plot.py (the install tree, `cmake --install`); else the source tree's
/// tools/plot/rins_plot.py (RINS_PLOT_SCRIPT_SOURCE, the build tree). Empty if none exists.
std::filesystem::path find_plot_script();

/// Runs the interpreter ($RINS_PYTHON; else /usr/bin/python3, the system's, where Debian's
/// python3-matplotlib is, if it exists; else `python3` on PATH) on the script with `dir`, the
/// `compare` folders and, for --plots, `--from-command <command>` (which words its messages).
/// Returns the script's exit status (0 figures written, 1 failed, 2 not a plottable folder,
/// 3 matplotlib missing; the script printed one line saying why), or -1 when the script could
/// not be run at all (no script, no interpreter, killed by a signal), after printing one line.
int run_plot_script(const std::filesystem::path& dir, const std::vector<std::string>& compare,
                    const std::string& from_command = {});

/// Adds --plots to the subcommand `sub`, whose output folder is `*out_dir` (an option of the
/// command: its value is read after parsing; the string must outlive the run).
void add_plots_flag(CLI::App& sub, const std::string* out_dir);

/// After the command `app` ran without an exception (whatever its exit status): the plot step on
/// its output folder if --plots was given. Never throws; its outcome does not change the status.
void plots_after_run(const CLI::App* app);

/// `rins plot DIR [--compare DIR2 ...]`.
Command add_plot(CLI::App& app);

}  // namespace rins::tools::cli
