#pragma once
// No silent garbage (issue 13): every number `rins` prints or writes is finite, or the command
// fails. The output edge refuses a non-finite number (CsvWriter::write_row for every CSV file,
// check_yaml_text for every YAML file, check_printed_text for the result on stdout), and the
// commands check the health of what they compute as they go (the navigation solution, the
// filter's estimate and covariance, the offline results): both throw NumericalError, which the
// command line maps to exit status 1. A refused run commits nothing (tools/output_folder.hpp).

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

#include "models/imu_model.hpp"
#include "nav/strapdown.hpp"
#include "tools/csv.hpp"  // NumericalError

namespace rins::tools {

/// A non-finite number found in a text: its offset and length; length 0 when there is none.
struct NonFiniteToken {
  std::size_t offset = 0, length = 0;
  explicit operator bool() const { return length > 0; }
};

/// The first token of `text` that spells a non-finite number: nan, inf or infinity in any
/// case, with an optional sign and an optional leading '.' (YAML's .nan, .inf), optionally
/// followed by glibc's "(payload)", standing on its own: not part of a word, a number or a path
/// component (the characters on either side are not letters, digits, '_', '.', '/' or '\\').
NonFiniteToken find_non_finite(std::string_view text);

/// Throws NumericalError "<what>, line N: non-finite number '<token>' in: <the line>" if `text`
/// (the result a command is about to print) has a non-finite number. Occurrences of the
/// `verbatim` strings (text the user gave: a scenario name, a path) are not looked into.
void check_printed_text(std::string_view text, const std::string& what,
                        std::span<const std::string> verbatim = {});

/// Throws NumericalError "<what>:<line>: <key path>: non-finite number '<value>'" if the YAML
/// document `text` has a plain scalar that spells a non-finite number (the value of a free-text
/// key, `name` or `description`, excepted). Comments are not looked into.
void check_yaml_text(std::string_view text, const std::string& what);

/// Writes `text` to `path` after check_yaml_text(text, shown) (`shown`: the name for messages,
/// e.g. the final path of a temporary). Throws std::runtime_error if it cannot write.
void write_yaml_file(const std::string& path, const std::string& text, const std::string& shown);

/// Every entry of the parameters finite; else NumericalError "<what>: <field> is <value>".
void check_finite(const models::ImuParameters& p, const std::string& what);

/// Bound of the speed of a navigation solution of a base at rest (a bump of the base included):
/// beyond it the solution has diverged and its numbers mean nothing, m/s.
inline constexpr double kMaxSpeedAtRestMs = 1000.0;

/// The navigation state is finite (attitude, velocity, position) and its speed within
/// kMaxSpeedAtRestMs; else an empty string, else what is wrong ("velocity is nan", "speed 1234.5
/// m/s is beyond ..."). The caller adds where.
std::string nav_state_problem(const nav::NavState& x);

/// The name a message gives a file: a temporary of an output folder (`DIR/.<name>.tmp.<pid>`)
/// is shown as the final `DIR/<name>`; any other path as it is.
std::string shown_path(const std::string& path);

}  // namespace rins::tools
