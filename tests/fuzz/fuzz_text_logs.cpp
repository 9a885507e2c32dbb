// Fuzz target: the text readers of --log-format kf-gins, psins and csv-map (tools::ImuLogReader;
// csv-map with a mapping that exercises every conversion: rates in deg/s, mg, milliseconds with
// an offset, axes [x, -y, -z], encoders in degrees), on any bytes as a file, each with the
// default checks and with the optional ones off. Expected outcomes: the log reads to its end, or
// LogError (bad input, exit 2). On success the reader consumed the whole file and returned
// finite samples in strictly increasing time.

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fuzz_check.hpp"
#include "fuzz_input_file.hpp"
#include "tools/log_io.hpp"

namespace {

using rins::fuzz::check;

rins::tools::LogFormatSpec mapped() {
  rins::tools::LogFormatSpec spec;
  spec.format = rins::tools::LogFormat::CsvMap;
  auto& m = spec.map;
  m.time = "time_ms";
  m.time_unit = rins::config::LogMapping::TimeUnit::Ms;
  m.time_offset_s = 100.0;
  m.gyro = {"gx", "gy", "gz"};
  m.accel = {"ax", "ay", "az"};
  m.kind = rins::config::LogMapping::Kind::Rates;
  m.gyro_unit = rins::config::LogMapping::AngleUnit::Deg;
  m.accel_unit = rins::config::LogMapping::AccelUnit::MilliG;
  m.axes = {"x", "-y", "-z"};
  m.encoders = {"outer", "inner"};
  m.encoder_unit = rins::config::LogMapping::AngleUnit::Deg;
  return spec;
}

void read_log(const std::string& path, const rins::tools::LogFormatSpec& spec, rins::tools::CsvReaderOptions options) {
  try {
    rins::tools::ImuLogReader reader(path, spec, options);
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
    check(reader.bytes_read() == reader.file_size(), "the reader ended before the end of the file");
  } catch (const rins::tools::LogError&) {
    // bad input, reported with file:line
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = rins::fuzz::input_file(data, size);
  rins::tools::CsvReaderOptions off;
  off.max_interval_ratio = 0.0;
  off.max_rate_deg_s = 0.0;
  off.max_specific_force_g = 0.0;
  for (const auto& spec : {rins::tools::LogFormatSpec{rins::tools::LogFormat::KfGins, {}},
                           rins::tools::LogFormatSpec{rins::tools::LogFormat::Psins, {}}, mapped()}) {
    read_log(path, spec, {});
    read_log(path, spec, off);
  }
  return 0;
}
