// Fuzz target: the IMU log reader (tools::ImuLogReader, the reader behind every --log), on any
// bytes as a file. Expected outcomes: the log reads to its end, or LogError (bad input, exit 2).
// Anything else (another exception, a crash, a sanitizer report) is a finding. On success the
// reader must have consumed every byte of the file and returned finite samples in strictly
// increasing time. Each input is read twice: with the default checks and with the optional
// ones (time jumps, plausibility) off.

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fuzz_check.hpp"
#include "fuzz_input_file.hpp"
#include "tools/log_io.hpp"

namespace {

void read_log(const std::string& path, rins::tools::CsvReaderOptions options) {
  using rins::fuzz::check;
  try {
    rins::tools::ImuLogReader reader(path, options);
    rins::models::ImuSample s;
    double t_prev = 0.0;
    for (std::size_t n = 0; reader.next(s); ++n) {
      check(std::isfinite(s.t) && s.dtheta.allFinite() && s.dvel.allFinite() && std::isfinite(s.enc_x) &&
                std::isfinite(s.enc_z),
            "a sample with a value that is not finite");
      check(n == 0 || s.t > t_prev, "time not strictly increasing");
      for (const double v : reader.extra_values()) check(std::isfinite(v), "an extra value that is not finite");
      check(reader.extra_values().size() == reader.extra_columns().size(), "extra values and columns differ");
      t_prev = s.t;
    }
    check(reader.csv().bytes_read() == reader.csv().file_size(), "the reader ended before the end of the file");
  } catch (const rins::tools::LogError&) {
    // bad input, reported with file:line
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = rins::fuzz::input_file(data, size);
  read_log(path, {});
  rins::tools::CsvReaderOptions off;
  off.max_interval_ratio = 0.0;
  off.max_rate_deg_s = 0.0;
  off.max_specific_force_g = 0.0;
  read_log(path, off);
  return 0;
}
