// rins convert: an IMU log from any supported format to rins-csv, rins-bin, kf-gins or psins.

#include <filesystem>
#include <iostream>
#include <sstream>

#include "tools/commands.hpp"
#include "tools/finite.hpp"
#include "tools/log_io.hpp"

namespace rins::tools::cli {

Command add_convert(CLI::App& app) {
  struct Options {
    ScenarioOptions scenario;
    SampleSource source;
    std::string out_format = "rins-bin";
    std::string out;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = add_command(app, "convert",
                              "Convert an IMU log between formats (tools/README.md): values are carried bit for bit; "
                              "kf-gins and psins only hold a fixed IMU (encoder angles 0)");
  opt->scenario.add_to(*sub, /*overrides=*/false);
  sub->get_option("--config")->description("scenario whose log: section describes a csv-map log (default: "
                                           "scenario.resolved.yaml beside the log, else " +
                                           std::string(kDefaultScenario) + ")");
  CLI::Option* log = sub->add_option("--log", opt->source.log_path, "IMU log to read")->required();
  add_log_format_option(*sub, opt->source, log);
  sub->add_option("--max-interval-ratio", opt->source.reader.max_interval_ratio,
                  "reject a time interval longer than this many times the first interval (0: no check)")
      ->capture_default_str()
      ->check(bounded(0.0, 1e6));
  add_gap_options(*sub, opt->source.reader, log);
  sub->add_option("--out-format", opt->out_format, "format to write: rins-csv, rins-bin, kf-gins, psins")
      ->capture_default_str()
      ->check(CLI::IsMember({"rins-csv", "rins-bin", "kf-gins", "psins"}));
  sub->add_option("--out", opt->out, "file to write (replaced only when the conversion succeeded)")->required();
  return {sub, [opt] {
            SampleSource source = opt->source;
            refuse_bridge(source, "rins convert", "it copies the rows of the log and invents none");
            if (source.log_format.format == LogFormat::CsvMap) {
              const auto dir = std::filesystem::path(source.log_path).parent_path();
              use_log_mapping(source, opt->scenario.load(dir.empty() ? "." : dir));
            }
            std::error_code ec;
            if (std::filesystem::equivalent(source.log_path, opt->out, ec))
              throw InputError("convert: --out " + opt->out + " is the log itself");
            namespace fs = std::filesystem;
            const fs::path parent = fs::path(opt->out).parent_path();
            if (fs::is_directory(opt->out, ec)) throw InputError("convert: --out " + opt->out + " is a directory");
            if (!parent.empty() && !fs::is_directory(parent, ec))
              throw InputError("convert: --out " + opt->out + ": the folder " + parent.string() + " does not exist");
            const LogFormat out_format = parse_log_format(opt->out_format);
            const ConvertSummary s = convert_log(source.log_path, source.log_format, source.reader, opt->out, out_format);
            std::ostringstream text;
            text << "converted " << s.rows << " rows (" << s.extra_columns << " extra columns) from "
                 << log_format_name(source.log_format.format) << " to " << log_format_name(out_format) << ": "
                 << opt->out << '\n';
            std::cout << text.str();
          }};
}

}  // namespace rins::tools::cli
