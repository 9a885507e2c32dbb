#pragma once
// The `rins` subcommands, one file each (cmd_<name>.cpp).

#include <iosfwd>
#include <vector>

#include "tools/cli_common.hpp"
#include "tools/calibrate.hpp"
#include "tools/pipeline.hpp"

namespace rins::tools::cli {

Command add_simulate(CLI::App& app);
Command add_navigate(CLI::App& app);
Command add_run(CLI::App& app);
Command add_calibrate(CLI::App& app);
Command add_fit(CLI::App& app);
Command add_smooth(CLI::App& app);
Command add_allan(CLI::App& app);
Command add_consistency(CLI::App& app);
Command add_observability(CLI::App& app);
Command add_tune(CLI::App& app);
Command add_study(CLI::App& app);
Command add_convert(CLI::App& app);

/// Result summaries on stdout.
void print_summary(std::ostream& os, const SimulateSummary& s);
void print_summary(std::ostream& os, const NavigateSummary& s);
void print_summary(std::ostream& os, const CalibrateSummary& s);
/// The calibration table: parameter, truth, estimate, ±3σ, error/σ, unit.
void print_calibration_table(std::ostream& os, const std::vector<filter::CalibrationRow>& table, bool have_truth);

}  // namespace rins::tools::cli
