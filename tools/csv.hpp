#pragma once
// Plain numeric CSV files, the way every rins log is stored (docs/DESIGN.md §5): one header line of
// column names, then rows of numbers, time `t` (s) in the first column, strictly increasing.
// The reader streams (one row in memory, at most kMaxCsvLineBytes long) and rejects bad input
// with `<file>:<line>: <reason>`; it never skips a row. The writer buffers and prints shortest round-trip decimals, so a value
// read back is bit-identical to the value written.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace rins::tools {

/// Bad input given by the user (a file, a value on the command line): the command line exits
/// with status 2 on it.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A problem in a log file. The message reads `<file>:<line>: <reason>` (line 1 = header),
/// naming the column when one is at fault.
class LogError : public InputError {
 public:
  using InputError::InputError;
};

/// A number that the computation made non-finite or physically absurd, where a result was
/// expected (tools/finite.hpp): the inputs passed their checks (those of the readers and of the
/// scenario, whose failures are InputError), what failed is the computation with them. The
/// command line exits with status 1 on it; the message says what became non-finite, where (a
/// file and column, or a time and a log line) and what to look at.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
/// The longest line a reader accepts, in bytes before its LF (the CR of a CRLF counts). A longer
/// line is refused with LogError `<file>:<line>: line longer than N bytes (not a rins CSV log?)`
/// as soon as that many bytes have come without a line end: a file without line ends (a binary
/// file, a log of another program) is never read into memory whole.
inline constexpr std::size_t kMaxCsvLineBytes = 64 * 1024;

/// What a reader does with a gap (rows lost from a log: an interval longer than
/// CsvReaderOptions::max_interval_ratio times the nominal one): `--gaps reject|bridge`.
enum class GapPolicy : std::uint8_t {
  Reject,  ///< refuse the log at the row after the first gap (LogError `<file>:<line>`)
  Bridge,  ///< accept a gap of a whole number of missing intervals, up to max_gap of them
};
/// "reject", "bridge".
const char* gap_policy_name(GapPolicy p);
/// Throws InputError naming the allowed names.
GapPolicy parse_gap_policy(std::string_view name);
/// Bridge: an interval is a whole number n of nominal intervals when |dt / nominal − n| is at
/// most this (timestamp jitter); otherwise the step is irregular and refused.
inline constexpr double kGapStepTolerance = 0.05;

struct CsvReaderOptions {
  /// A time interval longer than this many times the nominal interval (the first interval of
  /// the file) is a time jump (lost samples): rejected, or bridged (see `gaps`). 0 switches the
  /// check off (and with it the gap detection: GapPolicy::Bridge needs it on).
  double max_interval_ratio = 1.5;
  /// Reject: a time jump is refused. Bridge: an interval of n nominal intervals (within
  /// kGapStepTolerance) is a gap of n − 1 missing samples, accepted when n − 1 <= max_gap and
  /// reported by the reader's gap(); a longer gap or a step that is not a whole number of
  /// intervals is refused with `<file>:<line>`.
  GapPolicy gaps = GapPolicy::Reject;
  std::uint32_t max_gap = 10;  ///< missing samples a bridged gap may have at most
  /// IMU logs: a sample whose mean angular rate (|dtheta|/dt of a gyro, or an encoder's step/dt)
  /// exceeds this is physically implausible and rejected, deg/s. 0 switches the check off.
  double max_rate_deg_s = 1000.0;
  /// IMU logs: likewise for the mean specific force |dvel|/dt of an accelerometer, in g (9.80665
  /// m/s²). 0 switches the check off.
  double max_specific_force_g = 50.0;
};

/// The strictly increasing time of a log, checked row by row (CsvReaderOptions::max_interval_ratio,
/// gaps, max_gap): backwards, repeated and jumping times are refused through `fail` with the
/// messages of CsvReader; under GapPolicy::Bridge a jump of n whole nominal intervals (n − 1 <=
/// max_gap) is accepted as a gap of n − 1 missing samples (gap()). `name` names the time column;
/// times are in s. The nominal interval is the file's first one.
class TimeCheck {
 public:
  template <class Fail>
  void check(double t, const std::string& name, const CsvReaderOptions& o, Fail&& fail) {
    gap_ = 0;
    if (rows_ > 0) {
      const double dt = t - t_prev_;
      if (dt <= 0.0) fail(problem(t, name, o));
      if (rows_ > 1 && o.max_interval_ratio > 0.0 && dt > o.max_interval_ratio * nominal_dt_) {
        if (o.gaps == GapPolicy::Reject) fail(problem(t, name, o));
        const double n = dt / nominal_dt_;
        const double whole = std::round(n);
        if (!(std::abs(n - whole) <= kGapStepTolerance) || !(whole - 1.0 <= static_cast<double>(o.max_gap)))
          fail(problem(t, name, o));
        gap_ = static_cast<std::uint32_t>(whole) - 1;
      }
      if (rows_ == 1) nominal_dt_ = dt;
    }
    t_prev_ = t;
    ++rows_;
  }
  /// The message for a time `t` that failed the check.
  std::string problem(double t, const std::string& name, const CsvReaderOptions& o) const;
  double nominal_dt() const { return nominal_dt_; }
  /// Missing samples before the row last checked (0: none; only under GapPolicy::Bridge).
  std::uint32_t gap() const { return gap_; }

 private:
  std::size_t rows_ = 0;
  double t_prev_ = 0.0;
  double nominal_dt_ = 0.0;
  std::uint32_t gap_ = 0;
};

/// How a text log lays out its fields, beyond the default (a header line, comma-separated fields,
/// time in s in column 0).
struct CsvLayout {
  /// false: no header line; `names` name the columns (one per field of every row), line 1 is data.
  bool header = true;
  std::vector<std::string> names;
  /// true: fields are separated by any run of spaces, tabs and commas (leading and trailing ones
  /// ignored), as KF-GINS and PSINS text files are; false: by single commas.
  bool whitespace = false;
};

/// Streaming reader of a numeric CSV file. Checks, for every file:
/// - header: the `required` columns first, in this order, then (if `allow_extra`) further
///   uniquely named columns;
/// - every row: as many fields as header columns, no empty field, every field a finite number
///   in full (std::from_chars, nothing after the number; spaces around a field are allowed);
/// - time (column 0): strictly increasing and without jumps (CsvReaderOptions);
/// - no blank line between rows (blank lines at the end of the file are allowed);
/// - no line longer than kMaxCsvLineBytes.
/// Lines end in LF or CRLF (the last one may have no line end); a UTF-8 byte order mark before
/// the header is skipped. The file is read in chunks of a buffer of at most 1 MiB; a row is
/// parsed in place in that buffer (std::from_chars, no allocation per row). A CsvLayout gives
/// headerless and whitespace-separated files (the same checks, the same messages).
class CsvReader {
 public:
  /// Opens the file and reads the header. Throws LogError.
  CsvReader(std::string path, std::span<const std::string_view> required, bool allow_extra,
            CsvReaderOptions options = {});
  /// A file laid out as `layout` says (with a header: no required column, any names). Throws LogError.
  CsvReader(std::string path, const CsvLayout& layout, CsvReaderOptions options = {});

  /// The time checks use column `column` (default 0), converted to s as raw * scale + offset.
  /// Call before the first next().
  void set_time_column(std::size_t column, double scale_s = 1.0, double offset_s = 0.0);

  /// Reads the next row into `values` (one per column). Returns false at the end of the file.
  /// Throws LogError.
  bool next(std::vector<double>& values);

  const std::string& path() const { return path_; }
  const std::vector<std::string>& columns() const { return columns_; }
  std::size_t num_required() const { return num_required_; }
  /// Line number (1-based) of the row last returned by next() (1 = header).
  std::size_t line() const { return line_; }
  const CsvReaderOptions& options() const { return options_; }
  /// Missing samples between the row last returned and the one before it (GapPolicy::Bridge).
  std::uint32_t gap() const { return time_.gap(); }
  double nominal_dt() const { return time_.nominal_dt(); }
  /// Bytes consumed so far and the size of the file, for progress reports.
  std::uint64_t bytes_read() const { return bytes_read_; }
  std::uint64_t file_size() const { return file_size_; }

  /// Throws LogError `<file>:<line>: <reason>` for the current line.
  [[noreturn]] void fail(std::string_view reason) const;
  [[noreturn]] void fail_at(std::size_t line, std::string_view reason) const;

 private:
  void open();
  bool read_line(std::string_view& out);
  bool fill_buffer();
  void read_header(std::span<const std::string_view> required, bool allow_extra);
  bool parse_fast(std::string_view text, double* values) const;
  void parse_row(std::string_view text, std::vector<double>& values) const;
  void parse_row_whitespace(std::string_view text, std::vector<double>& values) const;
  double parse_field(std::string_view field, std::size_t column) const;
  std::string joined_names() const;

  std::string path_;
  CsvReaderOptions options_;
  struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  std::unique_ptr<std::FILE, FileCloser> file_;
  std::unique_ptr<char[]> buffer_;               // bytes read from the file (not zeroed),
  std::size_t buffer_size_ = 0;                  // 1 MiB or the file's size + 1 if smaller;
  std::size_t buffer_pos_ = 0, buffer_end_ = 0;  // those not yet consumed: [pos, end)
  bool end_of_file_ = false;
  std::vector<std::string> columns_;
  std::size_t num_required_ = 0;
  std::size_t line_ = 0;
  std::size_t blank_line_ = 0;  // first blank line not yet followed by data (0 = none)
  std::string text_;             // a line that spans two buffer fills
  std::uint64_t bytes_read_ = 0, file_size_ = 0;
  bool whitespace_ = false;
  std::size_t time_column_ = 0;
  double time_scale_ = 1.0, time_offset_ = 0.0;
  TimeCheck time_;
};

/// One cell of a row of CsvWriter::write_cells: a number, a text (in double quotes, quotes
/// doubled, if it has a comma, a quote or a line break) or nothing (an empty cell: no value).
struct CsvCell {
  enum class Kind { Number, Text, Empty } kind = Kind::Empty;
  double number = 0.0;
  std::string_view text;
  CsvCell() = default;
  CsvCell(double v) : kind(Kind::Number), number(v) {}  // NOLINT: implicit, for brace lists
  CsvCell(std::string_view t) : kind(Kind::Text), text(t) {}  // NOLINT
  CsvCell(const char* t) : kind(Kind::Text), text(t) {}  // NOLINT
  CsvCell(const std::string& t) : kind(Kind::Text), text(t) {}  // NOLINT
};

/// Which rows of a time series a decimated file keeps: the first, then the first at or after each
/// time of the grid t0 + k/rate (rate 0: every row). The caller writes the series' last row too,
/// when it was not kept (states.csv, the navigation files).
class RowGrid {
 public:
  explicit RowGrid(double rate_hz) : period_(rate_hz > 0.0 ? 1.0 / rate_hz : 0.0) {}
  /// Whether the row at t (s, increasing from call to call) is kept.
  bool keep(double t) {
    if (!started_) {
      started_ = true;
      t0_ = t;
    } else if (period_ > 0.0 && t < t0_ + static_cast<double>(k_) * period_ - 1e-6 * period_) {
      return false;
    }
    k_ = period_ > 0.0 ? static_cast<std::uint64_t>(std::floor((t - t0_) / period_ + 1e-6)) + 1 : 0;
    return true;
  }

 private:
  double period_;
  double t0_ = 0.0;
  bool started_ = false;
  std::uint64_t k_ = 0;  // index of the next grid time
};

/// Buffered CSV writer of numbers in shortest round-trip form (std::to_chars straight into a 1 MiB
/// buffer, written to the file whenever it fills: no allocation per row). It never writes a non-finite
/// number (issue 13: no silent garbage): write_row and write_cells throw NumericalError naming
/// the file, the column and the row (by its first cell: the time, mostly) instead.
class CsvWriter {
 public:
  /// Creates (truncates) the file and writes the header. Throws std::runtime_error naming it.
  CsvWriter(std::string path, const std::vector<std::string>& columns);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  /// One row; values.size() must equal the number of columns (std::logic_error). Throws
  /// NumericalError, writing nothing of the row, if a value is NaN or infinite.
  void write_row(std::span<const double> values);
  /// One row of numbers, texts and empty cells; as write_row otherwise.
  void write_cells(std::span<const CsvCell> cells);
  void write_cells(std::initializer_list<CsvCell> cells) {
    write_cells(std::span<const CsvCell>(cells.begin(), cells.size()));
  }
  /// Flush and close; throws std::runtime_error if anything failed to reach the file.
  void close();

  const std::string& path() const { return path_; }
  std::size_t num_columns() const { return num_columns_; }

 private:
  [[noreturn]] void refuse(std::size_t column, double value, const std::string& row_label) const;
  void check_size(std::size_t n) const;
  void append(const char* data, std::size_t n);
  void flush_buffer();  // writes buffer_[0, used_) to the file; a failure is kept for close()

  std::string path_;
  std::FILE* file_ = nullptr;  // unbuffered: every write is a whole buffer_
  std::vector<char> buffer_;
  std::size_t used_ = 0;
  int write_errno_ = 0;  // of the first failed write
  std::size_t num_columns_ = 0;
  std::vector<std::string> columns_;
  std::size_t rows_ = 0;
};

/// Shortest decimal text that reads back to exactly `v` (std::to_chars).
std::string format_double(double v);

}  // namespace rins::tools
