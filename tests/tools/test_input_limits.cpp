// Input size limits of the readers (issue 13): a CSV line longer than tools::kMaxCsvLineBytes and a
// scenario file larger than config::kMaxScenarioBytes are refused with the file (and the line)
// named, without reading the whole input into memory; the chunked CSV reader keeps every line,
// CRLF and byte of a log larger than its buffer.

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "config/scenario.hpp"
#include "tools/csv.hpp"
#include "tools/log_io.hpp"

namespace fs = std::filesystem;
using namespace rins;

namespace {

constexpr const char* kHeader = "t,dtheta_x,dtheta_y,dtheta_z,dvel_x,dvel_y,dvel_z,enc_x,enc_z";
constexpr const char* kRowTail = ",1e-6,-2e-6,3e-6,0.0001,-0.0002,0.49,0.1,-0.2";

fs::path test_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = fs::path(RINS_BINARY_DIR) / "test_tmp" / "input_limits" /
                       (std::string(info->test_suite_name()) + "." + info->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// Writes `head`, then `fill_bytes` copies of `fill`, in pieces of 1 MiB (the test itself never
/// holds the file in memory).
std::string write_file(const fs::path& path, const std::string& head, std::size_t fill_bytes, char fill) {
  std::ofstream out(path, std::ios::binary);
  out << head;
  const std::string piece(1 << 20, fill);
  for (std::size_t left = fill_bytes; left > 0;) {
    const std::size_t n = std::min(left, piece.size());
    out.write(piece.data(), static_cast<std::streamsize>(n));
    left -= n;
  }
  out.close();
  EXPECT_TRUE(out.good()) << path;
  return path.string();
}

/// Peak resident memory of this process so far, bytes.
long peak_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss * 1024L;  // kilobytes on Linux
}

std::string imu_error(const std::string& path) {
  try {
    tools::read_imu_log(path);
  } catch (const tools::LogError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no LogError for " << path;
  return {};
}

constexpr long kMiB = 1024L * 1024L;
constexpr std::size_t kHugeLine = 100u * 1024u * 1024u;

}  // namespace

// ---- CSV line length ----------------------------------------------------------------------------

TEST(CsvLineLimit, AHundredMegabyteLineIsRefusedNamingFileAndLineInLittleMemory) {
  // a valid header and first row, then 100 MB of digits without a line end
  const std::string path =
      write_file(test_dir() / "no_newline.csv", std::string(kHeader) + "\n0" + kRowTail + "\n", kHugeLine, '7');
  const long before = peak_rss_bytes();
  const std::string message = imu_error(path);
  const long grown = peak_rss_bytes() - before;
  EXPECT_NE(message.find(path + ":3: line longer than " + std::to_string(tools::kMaxCsvLineBytes) +
                         " bytes (not a rins CSV log?)"),
            std::string::npos)
      << message;
  std::printf("peak memory grew by %.1f MiB reading the 100 MB line\n", static_cast<double>(grown) / kMiB);
  EXPECT_LT(grown, 50 * kMiB);
  fs::remove(path);
}

TEST(CsvLineLimit, AFileWithoutAnyLineEndIsRefusedAtTheHeader) {
  const std::string path = write_file(test_dir() / "binary.bin", "", kHugeLine, '\0');
  const long before = peak_rss_bytes();
  const std::string message = imu_error(path);
  EXPECT_LT(peak_rss_bytes() - before, 50 * kMiB);
  EXPECT_NE(message.find(path + ":1: line longer than"), std::string::npos) << message;
  fs::remove(path);
}

TEST(CsvLineLimit, ALineOfExactlyTheLimitIsAccepted) {
  // a row padded with spaces (allowed around a field) to exactly the limit, then one byte more
  const std::string row = "0.05" + std::string(kRowTail);
  const std::string at_limit = std::string(tools::kMaxCsvLineBytes - row.size(), ' ') + row;
  ASSERT_EQ(at_limit.size(), tools::kMaxCsvLineBytes);
  const std::string head = std::string(kHeader) + "\n0" + kRowTail + "\n";
  const fs::path dir = test_dir();
  EXPECT_EQ(tools::read_imu_log(write_file(dir / "at.csv", head + at_limit + "\n", 0, ' ')).size(), 2u);
  EXPECT_EQ(tools::read_imu_log(write_file(dir / "at_eof.csv", head + at_limit, 0, ' ')).size(), 2u);
  const std::string over = write_file(dir / "over.csv", head + " " + at_limit + "\n", 0, ' ');
  EXPECT_NE(imu_error(over).find(over + ":3: line longer than"), std::string::npos);
  // the CR of a CRLF line end counts
  const std::string crlf = write_file(dir / "crlf.csv", head + at_limit + "\r\n", 0, ' ');
  EXPECT_NE(imu_error(crlf).find(crlf + ":3: line longer than"), std::string::npos);
}

TEST(CsvLineLimit, ALogLargerThanTheBufferKeepsEveryLineAndByte) {
  // rows across many 1 MiB buffer refills, CRLF and LF mixed, no line end after the last row
  std::string text = "\xEF\xBB\xBF" + std::string(kHeader) + "\r\n";
  const int n = 40000;
  for (int i = 0; i < n; ++i) {
    text += std::to_string(0.05 * i) + kRowTail;
    if (i + 1 < n) text += i % 3 == 0 ? "\r\n" : "\n";
  }
  ASSERT_GT(text.size(), 2u << 20);
  const std::string path = write_file(test_dir() / "big.csv", text, 0, ' ');
  tools::ImuLogReader reader(path);
  models::ImuSample s;
  int rows = 0;
  while (reader.next(s)) {
    ASSERT_EQ(s.t, std::stod(std::to_string(0.05 * rows))) << rows;
    ASSERT_EQ(s.dvel.z(), 0.49);
    ASSERT_EQ(s.enc_z, -0.2);
    ++rows;
  }
  EXPECT_EQ(rows, n);
  EXPECT_EQ(reader.csv().line(), static_cast<std::size_t>(n + 1));
  EXPECT_EQ(reader.csv().bytes_read(), text.size());
  EXPECT_EQ(reader.csv().file_size(), text.size());
}

TEST(CsvLineLimit, ADirectoryIsAReadErrorNamingIt) {
  const std::string dir = test_dir().string();
  const std::string message = imu_error(dir);
  EXPECT_NE(message.find(dir + ":1: read error"), std::string::npos) << message;
}

// ---- scenario file size -------------------------------------------------------------------------

TEST(ScenarioSizeLimit, ALargerFileIsRefusedNamingIt) {
  // a valid YAML document (one comment line) just over the limit
  const std::string path =
      write_file(test_dir() / "huge.yaml", "#", config::kMaxScenarioBytes, 'x');
  try {
    config::load_scenario(path);
    ADD_FAILURE() << "no ConfigError";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": the scenario file is larger than " +
                                          std::to_string(config::kMaxScenarioBytes) + " bytes"),
              std::string::npos)
        << e.what();
  }
  fs::remove(path);
}

TEST(ScenarioSizeLimit, AnEndlessFileIsReadNoFurtherThanTheLimit) {
  if (!fs::exists("/dev/zero")) GTEST_SKIP() << "no /dev/zero";
  const long before = peak_rss_bytes();
  EXPECT_THROW(config::load_scenario("/dev/zero"), config::ConfigError);
  EXPECT_LT(peak_rss_bytes() - before, 3 * static_cast<long>(config::kMaxScenarioBytes));
}
