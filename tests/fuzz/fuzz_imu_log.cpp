// Fuzz target: the IMU log reader (tools::ImuLogReader, the reader behind every --log), on any
// bytes as a file. Expected outcomes: the log reads to its end, or LogError (bad input, exit 2).
// Anything else (another exception, a crash, a sanitizer report) is a finding. On success the
// reader must have consumed every byte of the file and returned finite samples in strictly
// increasing time. Each input is read twice: with the default checks and with the optional
// ones (time jumps, plausibility) off.

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fuzz_input_file.hpp"
#include "fuzz_log_reader.hpp"
#include "tools/log_io.hpp"

namespace {

void read_log(const std::string& path, rins::tools::CsvReaderOptions options) {
  try {
    rins::tools::ImuLogReader reader(path, options);
    rins::fuzz::read_whole_log(reader);
  } catch (const rins::tools::LogError&) {
    // bad input, reported with file:line
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = rins::fuzz::input_file(data, size);
  read_log(path, {});
  read_log(path, rins::fuzz::checks_off());
  return 0;
}
