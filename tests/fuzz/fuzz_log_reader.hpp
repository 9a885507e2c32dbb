#pragma once
// What every IMU log fuzz target checks of a log that reads without error: finite samples in
// strictly increasing time, one extra value per extra column, and the whole file consumed.

#include <cmath>
#include <cstddef>

#include "fuzz_check.hpp"
#include "tools/log_io.hpp"

namespace rins::fuzz {

/// Reads `reader` to its end, aborting on a broken invariant. LogError passes through.
inline void read_whole_log(tools::ImuLogReader& reader) {
  models::ImuSample s;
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
  check(reader.bytes_read() == reader.file_size(), "the reader ended before the end of the file");
}

/// The reader options with every optional check off (interval ratio, rate, specific force): each
/// target reads its input once with the defaults and once with these.
inline tools::CsvReaderOptions checks_off() {
  tools::CsvReaderOptions off;
  off.max_interval_ratio = 0.0;
  off.max_rate_deg_s = 0.0;
  off.max_specific_force_g = 0.0;
  return off;
}

}  // namespace rins::fuzz
