// Fuzz target: the text readers of --log-format kf-gins, psins and csv-map (tools::ImuLogReader;
// csv-map with a mapping that exercises every conversion: rates in deg/s, mg, milliseconds with
// an offset, axes [x, -y, -z], encoders in degrees), on any bytes as a file, each with the
// default checks and with the optional ones off. Expected outcomes: the log reads to its end, or
// LogError (bad input, exit 2). On success the reader consumed the whole file and returned
// finite samples in strictly increasing time.

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fuzz_input_file.hpp"
#include "fuzz_log_reader.hpp"
#include "tools/log_io.hpp"

namespace {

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
    rins::fuzz::read_whole_log(reader);
  } catch (const rins::tools::LogError&) {
    // bad input, reported with file:line
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = rins::fuzz::input_file(data, size);
  const rins::tools::CsvReaderOptions off = rins::fuzz::checks_off();
  for (const auto& spec : {rins::tools::LogFormatSpec{rins::tools::LogFormat::KfGins, {}},
                           rins::tools::LogFormatSpec{rins::tools::LogFormat::Psins, {}}, mapped()}) {
    read_log(path, spec, {});
    read_log(path, spec, off);
  }
  return 0;
}
