#pragma once
// rins-bin: the binary IMU log (tools/README.md gives the layout byte by byte). Little-endian
// throughout: a header (magic "RINSBIN\0", format version, header size, nominal sample rate,
// records per block, the column names and units, a CRC-32 of the header), then blocks of
// fixed-size records of IEEE 754 binary64 values (one per column) each followed by the CRC-32
// (zlib's) of its bytes, then an end record (a block of 0 records with the total count). The
// columns are those of the CSV log (t, dtheta_x..z, dvel_x..z, enc_x, enc_z) and may be followed
// by extra named columns.
//
// The reader reads blocks in large chunks straight into memory and copies records out (no
// per-field parsing); every bad input is a LogError `<file>:offset <byte>: <reason>`.

#include <cstdint>
#include <cstdio>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "tools/csv.hpp"

namespace rins::tools {

inline constexpr char kBinMagic[8] = {'R', 'I', 'N', 'S', 'B', 'I', 'N', '\0'};
inline constexpr std::uint32_t kBinVersion = 1;
/// Records per checksum block written by BinLogWriter.
inline constexpr std::uint32_t kBinBlockRecords = 4096;
/// Bounds the reader puts on a header (against a corrupt one asking for absurd memory).
inline constexpr std::uint32_t kBinMaxColumns = 1024;
inline constexpr std::uint32_t kBinMaxBlockRecords = 1u << 20;
inline constexpr std::size_t kBinMaxBlockBytes = 64u << 20;

/// Streaming reader of a rins-bin file: the header, then one record at a time, each block's
/// checksum verified before any of its records is returned. Checks: magic, version, header
/// size and checksum, column count and names (the `required` columns first, then uniquely named
/// extras), record checksums, a truncated block or a missing end record, the end record's count,
/// finite values, and the time column (strictly increasing, CsvReaderOptions::max_interval_ratio).
class BinLogReader {
 public:
  BinLogReader(std::string path, std::span<const std::string_view> required, CsvReaderOptions options = {});
  BinLogReader(const BinLogReader&) = delete;
  BinLogReader& operator=(const BinLogReader&) = delete;

  /// The next record (num_columns() values, valid until the next call); nullptr at the end.
  const double* next();

  const std::string& path() const { return path_; }
  const std::vector<std::string>& columns() const { return columns_; }
  const std::vector<std::string>& units() const { return units_; }
  double sample_rate_hz() const { return rate_hz_; }
  /// Byte offset of the record last returned (of the header before the first).
  std::uint64_t offset() const { return record_offset_; }
  std::uint64_t bytes_read() const { return consumed_; }
  std::uint64_t file_size() const { return file_size_; }
  const CsvReaderOptions& options() const { return options_; }
  /// Missing samples between the record last returned and the one before it (GapPolicy::Bridge).
  std::uint32_t gap() const { return time_.gap(); }
  /// Records returned so far (the one last returned is record records()).
  std::uint64_t records() const { return records_; }
  /// Throws LogError `<file>:offset <offset()>: <reason> (record <n>)`.
  [[noreturn]] void fail(const std::string& reason) const;
  /// The same for the record `record` at byte `offset` (record 0: the header).
  [[noreturn]] void fail_record(std::uint64_t offset, std::uint64_t record, const std::string& reason) const;
  [[noreturn]] void fail_at(std::uint64_t offset, const std::string& reason) const;

 private:
  void read_header(std::span<const std::string_view> required);
  bool load_block();
  std::size_t read_bytes(char* out, std::size_t n);

  struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  std::string path_;
  CsvReaderOptions options_;
  std::unique_ptr<std::FILE, FileCloser> file_;  // closed also when the constructor throws
  std::uint64_t file_size_ = 0;
  std::vector<std::string> columns_, units_;
  double rate_hz_ = 0.0;
  std::uint32_t block_records_ = 0;
  std::size_t record_bytes_ = 0;
  std::vector<char> block_;          // the records of the current block, verified
  std::vector<double> record_;       // the record returned
  std::size_t block_count_ = 0, block_pos_ = 0;  // records in the block, next one
  std::uint64_t block_offset_ = 0;   // file offset of the current block
  std::uint64_t consumed_ = 0;       // bytes of the file read
  std::uint64_t record_offset_ = 0;
  std::uint64_t records_ = 0;
  bool ended_ = false;
  TimeCheck time_;
};

/// Writes a rins-bin file: `columns` (name, unit) in order; records of columns.size() values.
class BinLogWriter {
 public:
  /// Throws std::runtime_error if the file cannot be created.
  BinLogWriter(std::string path, const std::vector<std::pair<std::string, std::string>>& columns, double rate_hz,
               std::uint32_t block_records = kBinBlockRecords);
  ~BinLogWriter();
  BinLogWriter(const BinLogWriter&) = delete;
  BinLogWriter& operator=(const BinLogWriter&) = delete;
  /// One record; throws NumericalError for a non-finite value (never written).
  void write(std::span<const double> values);
  /// Writes the last block and the end record; throws std::runtime_error if a write failed.
  void close();

 private:
  void flush_block();
  std::string path_;
  std::FILE* file_ = nullptr;
  std::vector<std::string> names_;
  std::uint32_t block_records_;
  std::vector<char> block_;
  std::size_t in_block_ = 0;
  std::uint64_t records_ = 0;
};

}  // namespace rins::tools
