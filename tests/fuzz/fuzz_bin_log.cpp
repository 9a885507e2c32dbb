// Fuzz target: the rins-bin reader (tools::ImuLogReader with --log-format rins-bin). Each input is
// read two ways: (1) as the file itself — the header and checksum checks must refuse any damage
// with LogError `<file>:offset N: ...`; (2) as the payload of a well-formed file built from it
// (byte 0: extra columns 0..3, byte 1: records per block 1..16, the rest: record values, the
// non-finite ones replaced by 0), whose checksums are right, so that the record, time and
// plausibility checks are reached. Expected outcomes: the log reads to its end, or LogError.
// On success the reader consumed the whole file and returned finite samples in increasing time.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "fuzz_input_file.hpp"
#include "fuzz_log_reader.hpp"
#include "tools/log_io.hpp"

namespace {

void read_log(const std::string& path, rins::tools::CsvReaderOptions options) {
  try {
    rins::tools::ImuLogReader reader(path, {rins::tools::LogFormat::RinsBin, {}}, options);
    rins::fuzz::read_whole_log(reader);
  } catch (const rins::tools::LogError&) {
    // bad input, reported with file:offset
  }
}

void read_both(const std::string& path) {
  read_log(path, {});
  read_log(path, rins::fuzz::checks_off());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  read_both(rins::fuzz::input_file(data, size));
  if (size < 2) return 0;
  // (2) a well-formed file around the bytes
  const std::size_t extras = data[0] % 4;
  const auto block = static_cast<std::uint32_t>(1 + data[1] % 16);
  std::vector<std::pair<std::string, std::string>> columns = {
      {"t", "s"},       {"dtheta_x", "rad"}, {"dtheta_y", "rad"}, {"dtheta_z", "rad"}, {"dvel_x", "m/s"},
      {"dvel_y", "m/s"}, {"dvel_z", "m/s"},  {"enc_x", "rad"},    {"enc_z", "rad"}};
  for (std::size_t i = 0; i < extras; ++i) columns.emplace_back("x" + std::to_string(i), "");
  const std::size_t n = columns.size();
  std::vector<double> values((size - 2) / 8);
  if (!values.empty()) std::memcpy(values.data(), data + 2, values.size() * 8);
  for (double& v : values)
    if (!std::isfinite(v)) v = 0.0;
  const std::string path = rins::fuzz::input_file(nullptr, 0);
  {
    rins::tools::BinLogWriter w(path, columns, 20.0, block);
    for (std::size_t r = 0; r + n <= values.size(); r += n) w.write(std::span<const double>(values).subspan(r, n));
    w.close();
  }
  read_both(path);
  return 0;
}
