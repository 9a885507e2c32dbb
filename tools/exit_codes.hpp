#pragma once
// The exit codes of `rins`: one definition for the commands, the exception mapping of run_main
// and the table of `rins --help`.

#include <string>

namespace rins::tools::cli {

enum ExitCode : int {
  kOk = 0,               ///< the command did what it was asked
  kInternal = 1,         ///< a runtime failure that is not a bad input: a solver, the optimizer, a write, a
                         ///< computed value that became non-finite or absurd (NumericalError)
  kBadInput = 2,         ///< bad usage or bad input: the command line, an option value, a scenario or log file
  kInconsistent = 3,     ///< rins consistency: a gated check of the filter is outside its bounds
  kModelDoesNotFit = 4,  ///< rins calibrate: the filter's error model does not fit the data (outputs written)
};

/// An exit code and what it means, for the help text.
struct ExitCodeMeaning {
  ExitCode code;
  const char* meaning;
};

inline constexpr ExitCodeMeaning kExitCodes[] = {
    {kOk, "ok"},
    {kInternal, "internal or numerical failure (a solver, the optimizer, a write, a result that became non-finite; not a bad input)"},
    {kBadInput, "bad usage or bad input (an option value, a scenario or log file)"},
    {kInconsistent, "rins consistency: the filter is inconsistent"},
    {kModelDoesNotFit, "rins calibrate: the error model does not fit the data (every output still written)"},
};

/// One line for the footer of every command: the codes any command may return (0, 1, 2).
std::string exit_status_line();
/// The whole table, a line a code, for `rins --help`.
std::string exit_status_table();

}  // namespace rins::tools::cli
