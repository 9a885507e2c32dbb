// tools::CsvWriter (tools/csv.hpp): the bytes of a file are the header and, per row, the shortest
// round-trip decimals of std::to_chars joined by commas, also across the fills of its buffer
// (rows far beyond its 1 MiB in total, and rows wider than it); the values read back bit-exactly;
// a write that fails is reported at close with the file's name.

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "tools/csv.hpp"

namespace fs = std::filesystem;
using rins::tools::CsvReader;
using rins::tools::CsvReaderOptions;
using rins::tools::CsvWriter;

namespace {

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The text a row must have, formatted value by value on its own.
std::string expected_row(const std::vector<double>& row) {
  std::string line;
  for (std::size_t i = 0; i < row.size(); ++i) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, row[i]);
    if (i > 0) line += ',';
    line.append(buf, r.ptr);
  }
  return line + '\n';
}

/// Finite doubles of every magnitude (random bits), with the hardest cases for the width of a
/// number: the longest decimals, subnormals, signed zero.
std::vector<double> values(std::mt19937_64& rng, std::size_t n) {
  std::vector<double> v(n);
  for (double& x : v) {
    do {
      const std::uint64_t bits = rng();
      std::memcpy(&x, &bits, sizeof x);
    } while (!std::isfinite(x));
  }
  const double special[] = {-std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::lowest(),
                            -2.2250738585072014e-308, -0.0, 0.1, -1.2345678901234567e-300};
  for (std::size_t i = 0; i < std::size(special) && i < n; ++i) v[i * (n / std::size(special))] = special[i];
  return v;
}

TEST(CsvWriter, BytesAreToCharsRowsAcrossBufferFills) {
  const fs::path dir = fs::temp_directory_path() / "rins_test_csv_writer";
  fs::create_directories(dir);
  const fs::path path = dir / "rows.csv";
  std::mt19937_64 rng(7);
  const std::vector<std::string> columns{"t", "a", "b", "c", "d", "e", "f", "g", "h", "i", "j"};
  std::string expected = "t,a,b,c,d,e,f,g,h,i,j\n";
  std::vector<std::vector<double>> rows;
  {
    CsvWriter w(path.string(), columns);
    for (int r = 0; r < 20000; ++r) {  // about 4 MB: several fills of the buffer
      std::vector<double> row = values(rng, columns.size());
      row[0] = r;  // the time increases (for the reader)
      w.write_row(row);
      expected += expected_row(row);
      rows.push_back(std::move(row));
    }
    w.close();
  }
  ASSERT_GT(expected.size(), std::size_t{3} << 20);
  EXPECT_EQ(read_bytes(path), expected);
  CsvReaderOptions o;
  o.max_interval_ratio = 0.0;
  CsvReader reader(path.string(), std::vector<std::string_view>{}, /*allow_extra=*/true, o);
  std::vector<double> back;
  for (const auto& row : rows) {
    ASSERT_TRUE(reader.next(back));
    for (std::size_t i = 0; i < row.size(); ++i) {
      EXPECT_EQ(std::signbit(back[i]), std::signbit(row[i]));
      EXPECT_EQ(back[i], row[i]) << "row " << reader.line() << " column " << i;
    }
  }
  EXPECT_FALSE(reader.next(back));
  fs::remove_all(dir);
}

TEST(CsvWriter, RowWiderThanTheBuffer) {
  const fs::path dir = fs::temp_directory_path() / "rins_test_csv_writer_wide";
  fs::create_directories(dir);
  const fs::path path = dir / "wide.csv";
  std::mt19937_64 rng(11);
  const std::size_t n = 60000;  // about 1.4 MB in one row
  std::vector<std::string> columns;
  std::string expected;
  for (std::size_t i = 0; i < n; ++i) {
    columns.push_back("c" + std::to_string(i));
    expected += (i > 0 ? "," : "") + columns.back();
  }
  expected += '\n';
  std::vector<std::vector<double>> rows{values(rng, n), values(rng, n)};
  {
    CsvWriter w(path.string(), columns);
    for (const auto& row : rows) {
      w.write_row(row);
      expected += expected_row(row);
    }
    w.close();
  }
  EXPECT_EQ(read_bytes(path), expected);
  fs::remove_all(dir);
}

TEST(CsvWriter, FailedWriteIsReportedAtClose) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  CsvWriter w("/dev/full", {"t", "x"});
  for (int r = 0; r < 100000; ++r) w.write_row(std::vector<double>{static_cast<double>(r), 0.5});
  try {
    w.close();
    FAIL() << "close() did not report the failed write";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/full: write failed: No space left on device"), std::string::npos)
        << e.what();
  }
}

}  // namespace
