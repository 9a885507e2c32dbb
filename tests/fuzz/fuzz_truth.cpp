// Fuzz target: the truth file reader (tools::TruthReader, behind every --truth), on any bytes as a
// file. Expected outcomes: the file reads to its end, or LogError (bad input, exit 2). Anything
// else is a finding. On success the reader must have consumed every byte of the file and
// returned finite states in strictly increasing time.

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fuzz_check.hpp"
#include "fuzz_input_file.hpp"
#include "tools/log_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using rins::fuzz::check;
  const std::string& path = rins::fuzz::input_file(data, size);
  try {
    rins::tools::TruthReader reader(path);
    rins::models::TruthState x;
    double t_prev = 0.0;
    for (std::size_t n = 0; reader.next(x); ++n) {
      check(std::isfinite(x.t) && x.q_s_n.coeffs().allFinite() && x.v_n.allFinite() &&
                std::isfinite(x.position.lat_rad) && std::isfinite(x.position.lon_rad) &&
                std::isfinite(x.position.height_m) && x.gyro_bias_s.allFinite() && x.accel_bias_s.allFinite(),
            "a truth state with a value that is not finite");
      check(n == 0 || x.t > t_prev, "time not strictly increasing");
      t_prev = x.t;
    }
    check(reader.csv().bytes_read() == reader.csv().file_size(), "the reader ended before the end of the file");
  } catch (const rins::tools::LogError&) {
    // bad input, reported with file:line
  }
  return 0;
}
