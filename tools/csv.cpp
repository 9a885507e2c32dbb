#include "tools/csv.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "tools/finite.hpp"

namespace rins::tools {
namespace {

constexpr std::size_t kBufferBytes = 1 << 20;

std::string_view trim(std::string_view s) {
  const auto not_space = [](char c) { return c != ' ' && c != '\t'; };
  const auto b = std::find_if(s.begin(), s.end(), not_space);
  const auto e = std::find_if(s.rbegin(), std::string_view::reverse_iterator(b), not_space).base();
  return std::string_view(b, static_cast<std::size_t>(e - b));
}

/// Calls f(index, field) for every comma-separated field of `line`.
template <class F>
void for_each_field(std::string_view line, F&& f) {
  std::size_t index = 0;
  for (std::size_t start = 0;; ++index) {
    const std::size_t comma = line.find(',', start);
    const std::size_t end = comma == std::string_view::npos ? line.size() : comma;
    f(index, trim(line.substr(start, end - start)));
    if (comma == std::string_view::npos) return;
    start = comma + 1;
  }
}

std::string joined(std::span<const std::string_view> names) {
  std::string s;
  for (const auto& n : names) {
    if (!s.empty()) s += ',';
    s += n;
  }
  return s;
}

}  // namespace

std::string format_double(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// ---------------------------------------------------------------------------------------------
// CsvReader

CsvReader::CsvReader(std::string path, std::span<const std::string_view> required, bool allow_extra,
                     CsvReaderOptions options)
    : path_(std::move(path)), options_(options) {
  open();
  read_header(required, allow_extra);
}

CsvReader::CsvReader(std::string path, const CsvLayout& layout, CsvReaderOptions options)
    : path_(std::move(path)), options_(options), whitespace_(layout.whitespace) {
  open();
  if (layout.header) {
    read_header({}, /*allow_extra=*/true);
  } else {
    if (layout.names.empty()) throw std::logic_error("CsvLayout without a header needs the column names");
    columns_ = layout.names;
  }
}

void CsvReader::open() {
  if (!(options_.max_interval_ratio == 0.0 || options_.max_interval_ratio > 1.0))
    throw std::invalid_argument("CsvReaderOptions::max_interval_ratio must be 0 (off) or > 1");
  if (options_.gaps == GapPolicy::Bridge && options_.max_interval_ratio == 0.0)
    throw std::invalid_argument("--gaps bridge needs the interval check (--max-interval-ratio > 1, not 0): it finds the gaps");
  if (!(std::isfinite(options_.max_rate_deg_s) && options_.max_rate_deg_s >= 0.0))
    throw std::invalid_argument("--max-rate-deg-s must be a number >= 0 (0: no check)");
  if (!(std::isfinite(options_.max_specific_force_g) && options_.max_specific_force_g >= 0.0))
    throw std::invalid_argument("--max-specific-force-g must be a number >= 0 (0: no check)");
  file_.reset(std::fopen(path_.c_str(), "rb"));
  if (!file_) throw LogError(path_ + ": cannot open: " + std::strerror(errno));
  std::setvbuf(file_.get(), nullptr, _IONBF, 0);  // fread straight into buffer_
  std::error_code ec;
  file_size_ = std::filesystem::file_size(path_, ec);
  if (ec) file_size_ = 0;
  // a small file gets a small buffer (one byte more than the file: its end is found in one read)
  buffer_size_ = file_size_ > 0 && file_size_ < kBufferBytes ? static_cast<std::size_t>(file_size_) + 1 : kBufferBytes;
  buffer_ = std::make_unique_for_overwrite<char[]>(buffer_size_);
}

void CsvReader::set_time_column(std::size_t column, double scale_s, double offset_s) {
  if (column >= columns_.size()) throw std::logic_error(path_ + ": time column beyond the columns");
  time_column_ = column;
  time_scale_ = scale_s;
  time_offset_ = offset_s;
}

void CsvReader::fail(std::string_view reason) const { fail_at(line_, reason); }

void CsvReader::fail_at(std::size_t line, std::string_view reason) const {
  throw LogError(path_ + ":" + std::to_string(line) + ": " + std::string(reason));
}

bool CsvReader::read_line(std::string_view& out) {
  bool line_end = false;
  bool copied = false;  // the line spans buffer fills: it is gathered in text_
  std::size_t length = 0;
  const char* first = nullptr;
  while (!line_end && (buffer_pos_ < buffer_end_ || fill_buffer())) {
    const char* begin = buffer_.get() + buffer_pos_;
    const std::size_t available = buffer_end_ - buffer_pos_;
    const auto* newline = static_cast<const char*>(std::memchr(begin, '\n', available));
    const std::size_t n = newline != nullptr ? static_cast<std::size_t>(newline - begin) : available;
    if (n > kMaxCsvLineBytes - length)
      fail_at(line_ + 1, "line longer than " + std::to_string(kMaxCsvLineBytes) + " bytes (not a rins CSV log?)");
    if (newline != nullptr && !copied) {
      first = begin;  // the whole line is in the buffer: no copy
    } else {
      if (!copied) text_.clear();
      copied = true;
      text_.append(begin, n);
    }
    length += n;
    buffer_pos_ += n;
    if (newline != nullptr) {
      ++buffer_pos_;
      line_end = true;
    }
  }
  if (!line_end && length == 0) return false;
  if (copied) first = text_.data();
  ++line_;
  bytes_read_ += length + (line_end ? 1 : 0);
  if (length > 0 && first[length - 1] == '\r') --length;
  out = std::string_view(first, length);
  return true;
}

bool CsvReader::fill_buffer() {
  if (end_of_file_) return false;
  const std::size_t n = std::fread(buffer_.get(), 1, buffer_size_, file_.get());
  if (n < buffer_size_) {
    if (std::ferror(file_.get()) != 0) {
      const int error = errno;
      fail_at(line_ + 1, std::string("read error: ") + std::strerror(error));
    }
    end_of_file_ = true;
  }
  buffer_pos_ = 0;
  buffer_end_ = n;
  return n > 0;
}

void CsvReader::read_header(std::span<const std::string_view> required, bool allow_extra) {
  const std::string expected = required.empty() ? std::string("a header line of column names") : joined(required);
  std::string_view header;
  if (!read_line(header)) fail_at(1, "empty file, expected the header " + expected);
  if (header.starts_with("\xEF\xBB\xBF")) header.remove_prefix(3);  // UTF-8 byte order mark
  if (trim(header).empty()) fail("empty header line, expected " + expected);
  for_each_field(header, [&](std::size_t, std::string_view name) { columns_.emplace_back(name); });

  num_required_ = required.size();
  for (std::size_t i = 0; i < required.size(); ++i) {
    if (i < columns_.size() && columns_[i] == required[i]) continue;
    const auto it = std::find(columns_.begin(), columns_.end(), required[i]);
    if (it == columns_.end())
      fail("missing required column '" + std::string(required[i]) + "' (the header must start with " + expected + ")");
    fail("column '" + std::string(required[i]) + "' is column " + std::to_string(it - columns_.begin() + 1) +
         ", expected column " + std::to_string(i + 1) + " (the header must start with " + expected + ")");
  }
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    if (columns_[i].empty()) fail("column " + std::to_string(i + 1) + " has an empty name");
    if (i >= num_required_ && !allow_extra) fail("unexpected column '" + columns_[i] + "' (expected " + expected + ")");
    if (std::find(columns_.begin(), columns_.begin() + static_cast<std::ptrdiff_t>(i), columns_[i]) !=
        columns_.begin() + static_cast<std::ptrdiff_t>(i))
      fail("duplicate column '" + columns_[i] + "'");
  }
}

bool CsvReader::next(std::vector<double>& values) {
  std::string_view text;
  for (;;) {
    if (!read_line(text)) return false;  // blank lines at the end are fine
    if (trim(text).empty() || (whitespace_ && text.find_first_not_of(" \t,") == std::string_view::npos)) {
      if (blank_line_ == 0) blank_line_ = line_;
      continue;
    }
    if (blank_line_ != 0)
      fail_at(blank_line_, "blank line between rows (data follows on line " + std::to_string(line_) + ")");
    break;
  }
  values.resize(columns_.size());
  // the fast path parses a well-formed row in one pass; any anomaly is left to the careful
  // parsers, which give the reason
  if (!parse_fast(text, values.data())) {
    if (whitespace_)
      parse_row_whitespace(text, values);
    else
      parse_row(text, values);
  }
  const double t = values[time_column_] * time_scale_ + time_offset_;
  time_.check(t, columns_[time_column_], options_, [&](const std::string& why) { fail(why); });
  return true;
}

bool CsvReader::parse_fast(std::string_view text, double* values) const {
  const char* p = text.data();
  const char* const end = p + text.size();
  const std::size_t n = columns_.size();
  const auto blank = [](char c) { return c == ' ' || c == '\t'; };
  const auto separator = [&](char c) { return blank(c) || (whitespace_ && c == ','); };
  if (whitespace_)
    while (p != end && separator(*p)) ++p;
  for (std::size_t i = 0; i < n; ++i) {
    if (!whitespace_)
      while (p != end && blank(*p)) ++p;
    if (p == end) return false;
    if (*p == '+' && end - p > 1 && p[1] != '-' && p[1] != '+') ++p;
    double v = 0.0;
    const auto r = std::from_chars(p, end, v);
    if (r.ec != std::errc() || !std::isfinite(v)) return false;
    values[i] = v;
    p = r.ptr;
    if (whitespace_) {
      if (p != end && !separator(*p)) return false;
      while (p != end && separator(*p)) ++p;
    } else {
      while (p != end && blank(*p)) ++p;
      if (i + 1 < n) {
        if (p == end || *p != ',') return false;
        ++p;
      }
    }
  }
  return p == end;
}

void CsvReader::parse_row(std::string_view text, std::vector<double>& values) const {
  const auto n_fields = static_cast<std::size_t>(std::count(text.begin(), text.end(), ',')) + 1;
  if (n_fields != columns_.size())
    fail("expected " + std::to_string(columns_.size()) + " fields (one per header column), found " +
         std::to_string(n_fields));
  values.resize(columns_.size());
  for_each_field(text, [&](std::size_t i, std::string_view field) { values[i] = parse_field(field, i); });
}

void CsvReader::parse_row_whitespace(std::string_view text, std::vector<double>& values) const {
  std::vector<std::string_view> fields;
  const auto separator = [](char c) { return c == ' ' || c == '\t' || c == ','; };
  for (std::size_t i = 0; i < text.size();) {
    if (separator(text[i])) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < text.size() && !separator(text[j])) ++j;
    fields.push_back(text.substr(i, j - i));
    i = j;
  }
  if (fields.size() != columns_.size())
    fail("expected " + std::to_string(columns_.size()) + " fields (" + joined_names() + "), found " +
         std::to_string(fields.size()));
  values.resize(columns_.size());
  for (std::size_t i = 0; i < fields.size(); ++i) values[i] = parse_field(fields[i], i);
}

std::string CsvReader::joined_names() const {
  std::string s;
  for (const auto& c : columns_) s += (s.empty() ? "" : " ") + c;
  return s;
}

double CsvReader::parse_field(std::string_view field, std::size_t i) const {
  const auto bad = [&](const std::string& why) { fail("column '" + columns_[i] + "': " + why); };
  if (field.empty()) bad("empty field");
  const char* first = field.data();
  const char* last = field.data() + field.size();
  if (*first == '+' && field.size() > 1 && first[1] != '-' && first[1] != '+') ++first;
  double v = 0.0;
  const auto r = std::from_chars(first, last, v);
  if (r.ec == std::errc::invalid_argument) bad("not a number: '" + std::string(field) + "'");
  if (r.ec == std::errc::result_out_of_range) bad("number out of the range of double: '" + std::string(field) + "'");
  if (r.ptr != last) bad("not a number: '" + std::string(field) + "' (characters after the number)");
  if (std::isnan(v)) bad("NaN is not allowed");
  if (std::isinf(v)) bad("infinite value is not allowed");
  return v;
}

const char* gap_policy_name(GapPolicy p) { return p == GapPolicy::Bridge ? "bridge" : "reject"; }

GapPolicy parse_gap_policy(std::string_view name) {
  if (name == "reject") return GapPolicy::Reject;
  if (name == "bridge") return GapPolicy::Bridge;
  throw InputError("unknown gap policy '" + std::string(name) + "' (one of: reject, bridge)");
}

std::string TimeCheck::problem(double t, const std::string& name, const CsvReaderOptions& o) const {
  const double dt = t - t_prev_;
  if (dt < 0.0)
    return "time goes backwards: " + name + " = " + format_double(t) + " s after " + format_double(t_prev_) + " s";
  if (dt == 0.0) return "time repeated: " + name + " = " + format_double(t) + " s as on the previous row";
  const double n = dt / nominal_dt_;
  const double whole = std::round(n);
  const bool regular = std::abs(n - whole) <= kGapStepTolerance;
  const std::string head = "time jump: interval " + format_double(dt) + " s after " + name + " = " +
                           format_double(t_prev_) + " s is " + format_double(n) + " times the nominal interval " +
                           format_double(nominal_dt_) + " s (limit " + format_double(o.max_interval_ratio) + ")";
  const std::string missing = format_double(whole - 1.0) + " missing sample" + (whole == 2.0 ? "" : "s");
  if (o.gaps == GapPolicy::Reject)
    return head + (regular ? ": a gap of " + missing + "; --gaps reject refuses gaps (--gaps bridge continues across "
                                                        "a gap of up to --max-gap missing samples)"
                           : "");
  if (!regular)
    return head + ": not a whole number of intervals (within " + format_double(kGapStepTolerance) +
           "), an irregular step --gaps bridge cannot bridge";
  return head + ": a gap of " + missing + " is longer than --max-gap " + std::to_string(o.max_gap);
}

// ---------------------------------------------------------------------------------------------
// CsvWriter

CsvWriter::CsvWriter(std::string path, const std::vector<std::string>& columns)
    : path_(std::move(path)), buffer_(kBufferBytes), num_columns_(columns.size()), columns_(columns) {
  file_ = std::fopen(path_.c_str(), "wb");
  if (file_ == nullptr) throw std::runtime_error(path_ + ": cannot create: " + std::strerror(errno));
  std::setvbuf(file_, nullptr, _IONBF, 0);  // the rows are gathered in buffer_ and written from there
  std::string header;
  for (const auto& c : columns) {
    if (!header.empty()) header += ',';
    header += c;
  }
  header += '\n';
  append(header.data(), header.size());
}

CsvWriter::~CsvWriter() {
  if (file_ == nullptr) return;
  flush_buffer();
  std::fclose(file_);
}

void CsvWriter::flush_buffer() {
  if (used_ == 0) return;
  if (std::fwrite(buffer_.data(), 1, used_, file_) != used_ && write_errno_ == 0) write_errno_ = errno != 0 ? errno : EIO;
  used_ = 0;
}

void CsvWriter::append(const char* data, std::size_t n) {
  if (n > buffer_.size() - used_) flush_buffer();
  if (n > buffer_.size()) {
    if (std::fwrite(data, 1, n, file_) != n && write_errno_ == 0) write_errno_ = errno != 0 ? errno : EIO;
    return;
  }
  std::memcpy(buffer_.data() + used_, data, n);
  used_ += n;
}

void CsvWriter::check_size(std::size_t n) const {
  if (n != num_columns_)
    throw std::logic_error(path_ + ": row of " + std::to_string(n) + " values for " + std::to_string(num_columns_) +
                           " columns");
  if (file_ == nullptr) throw std::logic_error(path_ + ": write after close");
}

void CsvWriter::refuse(std::size_t column, double value, const std::string& row_label) const {
  const char* what = std::isnan(value) ? "nan" : value > 0 ? "inf" : "-inf";
  throw NumericalError(shown_path(path_) + ": column '" + columns_[column] + "' would be " + what + " in row " +
                       std::to_string(rows_ + 1) + row_label + ": a non-finite number is never written");
}

void CsvWriter::write_row(std::span<const double> values) {
  check_size(values.size());
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]))
      refuse(i, values[i], i == 0 ? "" : " (" + columns_[0] + " = " + format_double(values[0]) + ")");
  // formatted in place in buffer_: at most kMaxNumberChars per value with its separator
  constexpr std::size_t kMaxNumberChars = 32;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (buffer_.size() - used_ < kMaxNumberChars + 1) flush_buffer();
    char* p = buffer_.data() + used_;
    if (i > 0) *p++ = ',';
    p = std::to_chars(p, buffer_.data() + buffer_.size(), values[i]).ptr;
    used_ = static_cast<std::size_t>(p - buffer_.data());
  }
  if (used_ == buffer_.size()) flush_buffer();  // (only a row of no values: else the check left room)
  buffer_[used_++] = '\n';
  ++rows_;
}

void CsvWriter::write_cells(std::span<const CsvCell> cells) {
  check_size(cells.size());
  const auto label = [&]() -> std::string {
    const CsvCell& c = cells[0];
    if (c.kind == CsvCell::Kind::Number) return " (" + columns_[0] + " = " + format_double(c.number) + ")";
    if (c.kind == CsvCell::Kind::Text) return " (" + columns_[0] + " = " + std::string(c.text) + ")";
    return "";
  };
  std::string line;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const CsvCell& c = cells[i];
    if (i > 0) line += ',';
    if (c.kind == CsvCell::Kind::Number) {
      if (!std::isfinite(c.number)) refuse(i, c.number, i == 0 ? "" : label());
      line += format_double(c.number);
    } else if (c.kind == CsvCell::Kind::Text) {
      if (c.text.find_first_of(",\"\r\n") == std::string_view::npos) {
        line += c.text;
      } else {  // RFC 4180: quoted, quotes doubled
        line += '"';
        for (const char ch : c.text) line += ch == '"' ? std::string("\"\"") : std::string(1, ch);
        line += '"';
      }
    }
  }
  line += '\n';
  append(line.data(), line.size());
  ++rows_;
}

void CsvWriter::close() {
  if (file_ == nullptr) return;
  flush_buffer();
  const bool write_failed = write_errno_ != 0 || std::ferror(file_) != 0;
  const bool close_failed = std::fclose(file_) != 0;
  const int error = write_errno_ != 0 ? write_errno_ : errno;
  file_ = nullptr;
  if (write_failed || close_failed) throw std::runtime_error(path_ + ": write failed: " + std::strerror(error));
}

}  // namespace rins::tools
