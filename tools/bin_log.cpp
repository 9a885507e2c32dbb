#include "tools/bin_log.hpp"

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "tools/finite.hpp"

namespace rins::tools {
namespace {

static_assert(std::endian::native == std::endian::little || std::endian::native == std::endian::big);

constexpr std::size_t kFixedHeaderBytes = 32;  // magic .. block_records
constexpr std::size_t kMaxNameBytes = 256;

std::uint32_t crc32_of(const char* data, std::size_t n, std::uint32_t crc = 0) {
  uLong c = crc;
  while (n > 0) {  // zlib takes uInt lengths
    const auto chunk = static_cast<uInt>(std::min<std::size_t>(n, 1u << 30));
    c = ::crc32(c, reinterpret_cast<const Bytef*>(data), chunk);
    data += chunk;
    n -= chunk;
  }
  return static_cast<std::uint32_t>(c);
}

template <class T>
T load_le(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  if constexpr (std::endian::native == std::endian::big) {
    if constexpr (sizeof(T) == 8) {
      std::uint64_t u;
      std::memcpy(&u, &v, 8);
      u = __builtin_bswap64(u);
      std::memcpy(&v, &u, 8);
    } else if constexpr (sizeof(T) == 4) {
      v = static_cast<T>(__builtin_bswap32(static_cast<std::uint32_t>(v)));
    } else if constexpr (sizeof(T) == 2) {
      v = static_cast<T>(__builtin_bswap16(static_cast<std::uint16_t>(v)));
    }
  }
  return v;
}

template <class T>
void store_le(std::vector<char>& out, T v) {
  if constexpr (std::endian::native == std::endian::big) {
    char b[sizeof v];
    std::memcpy(b, &v, sizeof v);
    std::reverse(b, b + sizeof v);
    out.insert(out.end(), b, b + sizeof v);
  } else {
    const char* b = reinterpret_cast<const char*>(&v);
    out.insert(out.end(), b, b + sizeof v);
  }
}

std::string joined(std::span<const std::string_view> names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ",") + std::string(n);
  return s;
}

}  // namespace

// ---- reader ---------------------------------------------------------------------------------

BinLogReader::BinLogReader(std::string path, std::span<const std::string_view> required, CsvReaderOptions options)
    : path_(std::move(path)), options_(options) {
  if (!(options_.max_interval_ratio == 0.0 || options_.max_interval_ratio > 1.0))
    throw std::invalid_argument("CsvReaderOptions::max_interval_ratio must be 0 (off) or > 1");
  if (options_.gaps == GapPolicy::Bridge && options_.max_interval_ratio == 0.0)
    throw std::invalid_argument("--gaps bridge needs the interval check (--max-interval-ratio > 1, not 0): it finds the gaps");
  file_.reset(std::fopen(path_.c_str(), "rb"));
  if (!file_) throw LogError(path_ + ": cannot open: " + std::strerror(errno));
  std::setvbuf(file_.get(), nullptr, _IONBF, 0);  // blocks are read whole, straight into memory
  std::error_code ec;
  file_size_ = std::filesystem::file_size(path_, ec);
  if (ec) file_size_ = 0;
  read_header(required);
}

void BinLogReader::fail(const std::string& reason) const { fail_record(record_offset_, records_, reason); }

void BinLogReader::fail_record(std::uint64_t offset, std::uint64_t record, const std::string& reason) const {
  fail_at(offset, reason + (record > 0 ? " (record " + std::to_string(record) + ")" : ""));
}

void BinLogReader::fail_at(std::uint64_t offset, const std::string& reason) const {
  throw LogError(path_ + ":offset " + std::to_string(offset) + ": " + reason);
}

std::size_t BinLogReader::read_bytes(char* out, std::size_t n) {
  const std::size_t got = n == 0 ? 0 : std::fread(out, 1, n, file_.get());
  if (got < n && std::ferror(file_.get()) != 0) fail_at(consumed_ + got, std::string("read error: ") + std::strerror(errno));
  consumed_ += got;
  return got;
}

void BinLogReader::read_header(std::span<const std::string_view> required) {
  char fixed[kFixedHeaderBytes];
  const std::size_t got = read_bytes(fixed, sizeof fixed);
  if (got < sizeof kBinMagic || std::memcmp(fixed, kBinMagic, sizeof kBinMagic) != 0)
    fail_at(0, "not a rins-bin log: bad magic (expected the 8 bytes \"RINSBIN\\0\"; a CSV log needs --log-format rins-csv)");
  if (got < sizeof fixed) fail_at(got, "truncated header (" + std::to_string(got) + " bytes)");
  const auto version = load_le<std::uint32_t>(fixed + 8);
  if (version != kBinVersion)
    fail_at(8, "format version " + std::to_string(version) + " is not supported (this rins reads version " +
                   std::to_string(kBinVersion) + ")");
  const auto header_bytes = load_le<std::uint32_t>(fixed + 12);
  rate_hz_ = load_le<double>(fixed + 16);
  const auto n_columns = load_le<std::uint32_t>(fixed + 24);
  block_records_ = load_le<std::uint32_t>(fixed + 28);
  const std::uint64_t max_header = kFixedHeaderBytes + std::uint64_t{kBinMaxColumns} * (4 + 2 * kMaxNameBytes) + 4;
  if (header_bytes < kFixedHeaderBytes + 4 || header_bytes > max_header)
    fail_at(12, "header size " + std::to_string(header_bytes) + " bytes is not plausible");
  if (!(std::isfinite(rate_hz_) && rate_hz_ >= 0.0 && rate_hz_ <= 1e6))
    fail_at(16, "sample rate " + format_double(rate_hz_) + " Hz is not within [0, 1e6]");
  if (n_columns < required.size() || n_columns > kBinMaxColumns)
    fail_at(24, std::to_string(n_columns) + " columns: expected " + std::to_string(required.size()) + " to " +
                    std::to_string(kBinMaxColumns));
  if (block_records_ == 0 || block_records_ > kBinMaxBlockRecords ||
      std::uint64_t{block_records_} * n_columns * 8 > kBinMaxBlockBytes)
    fail_at(28, std::to_string(block_records_) + " records per block is not plausible");

  std::vector<char> header(header_bytes);
  std::memcpy(header.data(), fixed, sizeof fixed);
  if (read_bytes(header.data() + sizeof fixed, header_bytes - sizeof fixed) < header_bytes - sizeof fixed)
    fail_at(consumed_, "truncated header (it declares " + std::to_string(header_bytes) + " bytes)");
  const auto stored = load_le<std::uint32_t>(header.data() + header_bytes - 4);
  if (crc32_of(header.data(), header_bytes - 4) != stored)
    fail_at(header_bytes - 4, "header checksum mismatch (the header is corrupt)");

  std::size_t p = kFixedHeaderBytes;
  const std::size_t end = header_bytes - 4;
  const auto text = [&](const char* what) {
    if (end - p < 2) fail_at(p, std::string("header ends inside a column ") + what);
    const auto n = load_le<std::uint16_t>(header.data() + p);
    p += 2;
    if (n > kMaxNameBytes || end - p < n) fail_at(p - 2, std::string("column ") + what + " length " + std::to_string(n) + " is not plausible");
    std::string s(header.data() + p, n);
    p += n;
    return s;
  };
  for (std::uint32_t i = 0; i < n_columns; ++i) {
    columns_.push_back(text("name"));
    units_.push_back(text("unit"));
    if (columns_.back().empty()) fail_at(p, "column " + std::to_string(i + 1) + " has an empty name");
    if (std::find(columns_.begin(), columns_.end() - 1, columns_.back()) != columns_.end() - 1)
      fail_at(p, "duplicate column '" + columns_.back() + "'");
  }
  if (p != end) fail_at(p, "header has " + std::to_string(end - p) + " bytes after the column table");
  for (std::size_t i = 0; i < required.size(); ++i)
    if (columns_[i] != required[i])
      fail_at(kFixedHeaderBytes, "column " + std::to_string(i + 1) + " is '" + columns_[i] + "', expected '" +
                                     std::string(required[i]) + "' (the columns must start with " + joined(required) + ")");
  record_bytes_ = 8 * columns_.size();
  record_.resize(columns_.size());
  record_offset_ = consumed_;  // before the first record: where the records begin
}

bool BinLogReader::load_block() {
  block_offset_ = consumed_;
  char count_bytes[4];
  const std::size_t got = read_bytes(count_bytes, 4);
  if (got < 4)
    fail_at(block_offset_, got == 0 ? "the file ends without the end record (truncated after " + std::to_string(records_) + " records)"
                                    : "truncated block header");
  const auto count = load_le<std::uint32_t>(count_bytes);
  if (count == 0) {  // the end record: the total count and its checksum
    char tail[12];
    if (read_bytes(tail, sizeof tail) < sizeof tail) fail_at(block_offset_, "truncated end record");
    std::uint32_t crc = crc32_of(count_bytes, 4);
    crc = crc32_of(tail, 8, crc);
    if (crc != load_le<std::uint32_t>(tail + 8)) fail_at(block_offset_, "end record checksum mismatch");
    const auto total = load_le<std::uint64_t>(tail);
    if (total != records_)
      fail_at(block_offset_, "the end record counts " + std::to_string(total) + " records, the file holds " +
                                 std::to_string(records_));
    char extra;
    if (read_bytes(&extra, 1) != 0) fail_at(consumed_ - 1, "bytes after the end record");
    ended_ = true;
    return false;
  }
  if (count > block_records_)
    fail_at(block_offset_, "block of " + std::to_string(count) + " records, more than the header's " +
                               std::to_string(block_records_));
  const std::size_t n = count * record_bytes_ + 4;
  const auto truncated = [&](std::uint64_t at) {
    fail_at(at, "truncated record: the block at offset " + std::to_string(block_offset_) + " declares " +
                    std::to_string(count) + " records and the file ends inside it");
  };
  if (file_size_ > consumed_ && n > file_size_ - consumed_) truncated(file_size_);  // before allocating for it
  block_.resize(n);
  if (read_bytes(block_.data(), n) < n) truncated(consumed_);
  std::uint32_t crc = crc32_of(count_bytes, 4);
  crc = crc32_of(block_.data(), n - 4, crc);
  if (crc != load_le<std::uint32_t>(block_.data() + n - 4))
    fail_at(block_offset_, "block checksum mismatch (records " + std::to_string(records_ + 1) + " to " +
                               std::to_string(records_ + count) + " are corrupt)");
  block_count_ = count;
  block_pos_ = 0;
  return true;
}

const double* BinLogReader::next() {
  if (ended_) return nullptr;
  if (block_pos_ == block_count_ && !load_block()) return nullptr;
  const char* p = block_.data() + block_pos_ * record_bytes_;
  record_offset_ = block_offset_ + 4 + block_pos_ * record_bytes_;
  ++block_pos_;
  ++records_;
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(record_.data(), p, record_bytes_);
  } else {
    for (std::size_t i = 0; i < record_.size(); ++i) record_[i] = load_le<double>(p + 8 * i);
  }
  for (std::size_t i = 0; i < record_.size(); ++i)
    if (!std::isfinite(record_[i])) fail("column '" + columns_[i] + "': a value that is not finite");
  time_.check(record_[0], columns_[0], options_, [&](const std::string& why) { fail(why); });
  return record_.data();
}

// ---- writer ---------------------------------------------------------------------------------

BinLogWriter::BinLogWriter(std::string path, const std::vector<std::pair<std::string, std::string>>& columns,
                           double rate_hz, std::uint32_t block_records)
    : path_(std::move(path)), block_records_(block_records) {
  if (block_records_ == 0 || block_records_ > kBinMaxBlockRecords)
    throw std::logic_error("BinLogWriter: block_records out of range");
  std::vector<char> h;
  h.insert(h.end(), kBinMagic, kBinMagic + sizeof kBinMagic);
  store_le<std::uint32_t>(h, kBinVersion);
  store_le<std::uint32_t>(h, 0);  // header size, filled in below
  store_le<double>(h, rate_hz);
  store_le<std::uint32_t>(h, static_cast<std::uint32_t>(columns.size()));
  store_le<std::uint32_t>(h, block_records_);
  for (const auto& [name, unit] : columns) {
    if (name.size() > kMaxNameBytes || unit.size() > kMaxNameBytes)
      throw std::logic_error("BinLogWriter: column name or unit longer than 256 bytes");
    store_le<std::uint16_t>(h, static_cast<std::uint16_t>(name.size()));
    h.insert(h.end(), name.begin(), name.end());
    store_le<std::uint16_t>(h, static_cast<std::uint16_t>(unit.size()));
    h.insert(h.end(), unit.begin(), unit.end());
    names_.push_back(name);
  }
  const auto size = static_cast<std::uint32_t>(h.size() + 4);
  std::vector<char> size_bytes;
  store_le<std::uint32_t>(size_bytes, size);
  std::memcpy(h.data() + 12, size_bytes.data(), 4);
  store_le<std::uint32_t>(h, crc32_of(h.data(), h.size()));
  file_ = std::fopen(path_.c_str(), "wb");
  if (file_ == nullptr) throw std::runtime_error(path_ + ": cannot create: " + std::strerror(errno));
  std::fwrite(h.data(), 1, h.size(), file_);
  block_.reserve(4 + block_records_ * 8 * names_.size() + 4);
}

BinLogWriter::~BinLogWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

void BinLogWriter::write(std::span<const double> values) {
  if (values.size() != names_.size())
    throw std::logic_error(path_ + ": record of " + std::to_string(values.size()) + " values for " +
                           std::to_string(names_.size()) + " columns");
  if (file_ == nullptr) throw std::logic_error(path_ + ": write after close");
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]))
      throw NumericalError(shown_path(path_) + ": column '" + names_[i] + "' would be non-finite in record " +
                           std::to_string(records_ + 1) + ": a non-finite number is never written");
  if (in_block_ == 0) block_.assign(4, '\0');  // the count, filled in when the block is full
  for (const double v : values) store_le<double>(block_, v);
  ++in_block_;
  ++records_;
  if (in_block_ == block_records_) flush_block();
}

void BinLogWriter::flush_block() {
  if (in_block_ == 0) return;
  std::vector<char> count;
  store_le<std::uint32_t>(count, static_cast<std::uint32_t>(in_block_));
  std::memcpy(block_.data(), count.data(), 4);
  store_le<std::uint32_t>(block_, crc32_of(block_.data(), block_.size()));
  std::fwrite(block_.data(), 1, block_.size(), file_);
  in_block_ = 0;
}

void BinLogWriter::close() {
  if (file_ == nullptr) return;
  flush_block();
  std::vector<char> end;
  store_le<std::uint32_t>(end, 0);
  store_le<std::uint64_t>(end, records_);
  store_le<std::uint32_t>(end, crc32_of(end.data(), end.size()));
  std::fwrite(end.data(), 1, end.size(), file_);
  const bool write_failed = std::ferror(file_) != 0;
  const bool close_failed = std::fclose(file_) != 0;
  file_ = nullptr;
  if (write_failed || close_failed) throw std::runtime_error(path_ + ": write failed: " + std::strerror(errno));
}

}  // namespace rins::tools
