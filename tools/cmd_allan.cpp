// rins allan: overlapping Allan deviation (IEEE Std 952) of static gyro and accelerometer data,
// from a log or from the scenario simulated without rotation, and the noise terms read off it.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <tuple>

#include "filter/analysis/allan.hpp"
#include "models/earth.hpp"
#include "models/units.hpp"
#include "rotation/encoder.hpp"
#include "tools/commands.hpp"
#include "tools/plot.hpp"

namespace rins::tools::cli {
namespace {

constexpr double kStaticToleranceDeg = 0.01;                  // encoder change allowed in a static log
constexpr std::array<const char*, 6> kSensors = {"gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z"};

using Vector6d = Eigen::Matrix<double, 6, 1>;

/// The phases of a static run (increments less the first one, accumulated), in deg/h·s for the
/// gyros and µg·s for the accelerometers, so that the curves come out in deg/h and µg.
struct StaticRun {
  std::array<std::vector<double>, 6> phase;
  double tau0_s = 0.0;
  std::size_t samples = 0;  ///< intervals after the initial epoch t0
};

StaticRun read_static(const SampleSource& source) {
  // resource estimate before allocating: the six phase series are kept whole
  const double samples = estimated_samples(source);
  check_memory(samples * 6.0 * sizeof(double), "allan, keeping " + fmt(samples, "%.0f") + " samples of 6 sensors,",
               "use a shorter log");
  Progress progress("allan");
  refuse_bridge(source, "rins allan",
                "the Allan deviation needs uniformly spaced measured samples, and bridged ones are estimates");
  SampleStream stream(source);
  const models::ImuSample first = stream.sample();  // t0: its increments are not used
  const Vector6d scale =
      (Vector6d() << Eigen::Vector3d::Constant((1.0 / units::kDegPerHourToRadPerS)), Eigen::Vector3d::Constant((1.0 / units::kMicroGToMPerS2))).finished();
  StaticRun run;
  for (auto& x : run.phase) {
    x.reserve(static_cast<std::size_t>(samples * 1.01) + 16);
    x.assign(1, 0.0);
  }
  Vector6d ref = Vector6d::Zero(), acc = Vector6d::Zero();
  while (stream.next()) {
    const models::ImuSample& s = stream.sample();
    for (const auto& [name, angle, angle0] :
         {std::tuple{"enc_x", s.enc_x, first.enc_x}, std::tuple{"enc_z", s.enc_z, first.enc_z}})
      if (const double moved = std::abs(rotation::wrap_pi(angle - angle0)) * units::kRadToDeg; moved > kStaticToleranceDeg) {
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "%s moved %.4g deg from the first row (tolerance %g deg): allan needs a static "
                      "IMU, without gimbal motion",
                      name, moved, kStaticToleranceDeg);
        stream.fail(buf);
      }
    const Vector6d d = (Vector6d() << s.dtheta, s.dvel).finished().cwiseProduct(scale);
    if (run.samples++ == 0) ref = d;
    acc += d - ref;
    for (int i = 0; i < 6; ++i) run.phase[i].push_back(acc[i]);
    if (run.samples % kProgressEvery == 0) progress.update(stream.fraction());
  }
  if (run.samples < 2) stream.fail("allan needs at least 2 samples after the initial epoch t0");
  run.tau0_s = (stream.sample().t - first.t) / static_cast<double>(run.samples);
  return run;
}

/// The configured noise of sensor i in the units of its curve (deg/h, µg; see filter::NoiseModel).
filter::NoiseModel configured_noise(const models::ImuNoise& n, int i) {
  const bool gyro = i < 3;
  const double s = gyro ? (1.0 / units::kDegPerHourToRadPerS) : (1.0 / units::kMicroGToMPerS2);
  return {(gyro ? n.gyro_arw : n.accel_vrw) * s, 0.0, (gyro ? n.gyro_rate_random_walk : n.accel_random_walk) * s,
          (gyro ? n.gyro_bias_instability : n.accel_bias_instability) * s,
          gyro ? n.gyro_bias_corr_time_s : n.accel_bias_corr_time_s};
}

/// The readings of one curve: the full IEEE 952 fit (bumps left out), and on the points it
/// fitted the classic floor and the Gauss–Markov fit.
struct Readings {
  filter::Ieee952Fit ieee;
  filter::FloorReading floor;
  filter::NoiseModel gm;
};

Readings read_curve(const filter::AllanCurve& curve) {
  Readings r;
  r.ieee = filter::fit_ieee952(curve);
  filter::AllanCurve fitted;
  for (std::size_t j = 0; j < curve.size(); ++j)
    if (r.ieee.used[j]) fitted.push_back(curve[j]);
  r.floor = filter::read_floor(fitted);
  r.gm = filter::fit_gauss_markov(fitted);
  return r;
}

constexpr int kLabel = 16, kColumn = 13;
constexpr int kColumns = 8;  // Q, N, B, K, R, B min, GM σ, GM T

/// Table values from curve units (deg/h, µg): gyro Q in deg/h·s = arcsec, N in deg/√h, K in
/// deg/h/√h, R in deg/h/h; accelerometer Q in µg·s, N in µg/√Hz, K in µg/√s, R in µg/s.
std::array<double, kColumns> table_values(const filter::Ieee952Model& m, double b_min, const filter::NoiseModel& gm,
                                          bool gyro) {
  std::array<double, kColumns> v{};
  for (int j = 0; j < filter::kIeee952Terms; ++j) v[static_cast<std::size_t>(j)] = m.coef[static_cast<std::size_t>(j)];
  if (gyro) v[1] /= 60.0, v[3] *= 60.0, v[4] *= 3600.0;
  v[5] = b_min, v[6] = gm.gm_sigma, v[7] = gm.gm_time_s;
  return v;
}

/// One row; a term marked false in `shown` is printed as "unsupported" (the curve does not
/// support it), a Gauss–Markov T without a σ as "-".
void print_row(std::ostream& os, const std::string& label, const std::array<double, kColumns>& v,
               const std::array<bool, filter::kIeee952Terms>& shown) {
  os << label << std::string(static_cast<std::size_t>(std::max(0, kLabel - static_cast<int>(label.size()))), ' ');
  for (int j = 0; j < kColumns; ++j) {
    char buf[32];
    if (j < filter::kIeee952Terms && !shown[static_cast<std::size_t>(j)])
      std::snprintf(buf, sizeof buf, "%*s", kColumn, "unsupported");
    else if (j == 7 && v[6] <= 0.0)
      std::snprintf(buf, sizeof buf, "%*s", kColumn, "-");  // no Gauss–Markov term, no T
    else
      std::snprintf(buf, sizeof buf, "%*.5g", kColumn, v[static_cast<std::size_t>(j)] + 0.0);
    os << buf;
  }
  os << '\n';
}

void print_header(std::ostream& os, const std::string& group, std::initializer_list<std::string_view> titles) {
  os << '\n' << group << std::string(kLabel - group.size(), ' ');
  for (const std::string_view t : titles) {
    int cols = 0;  // UTF-8: µ, √, σ take one column
    for (const char c : t) cols += (static_cast<unsigned char>(c) & 0xC0) != 0x80;
    os << std::string(static_cast<std::size_t>(std::max(1, kColumn - cols)), ' ') << t;
  }
  os << '\n';
}

void print_tables(std::ostream& os, const std::array<filter::AllanCurve, 6>& curves,
                  const std::array<Readings, 6>& readings, const std::optional<config::Scenario>& scenario) {
  for (const bool gyro : {true, false}) {
    if (gyro)
      print_header(os, "gyros", {"Q arcsec", "ARW deg/√h", "B deg/h", "RRW deg/h/√h", "R deg/h/h", "B min deg/h",
                                 "GM σ deg/h", "GM T s"});
    else
      print_header(os, "accelerometers",
                   {"Q µg·s", "VRW µg/√Hz", "B µg", "RRW µg/√s", "R µg/s", "B min µg", "GM σ µg", "GM T s"});
    for (int i = gyro ? 0 : 3; i < (gyro ? 3 : 6); ++i) {
      const Readings& r = readings[static_cast<std::size_t>(i)];
      print_row(os, std::string(kSensors[i]) + (gyro ? "  " : " ") + "estimate",
                table_values(r.ieee.model, r.floor.B, r.gm, gyro), r.ieee.supported);
      if (!scenario) continue;
      // the configured noise; its B, B min: the readings of the exact curve of that noise
      const filter::NoiseModel truth = configured_noise(scenario->sim.noise, i);
      const filter::AllanCurve exact = filter::model_curve(truth, curves[i]);
      filter::Ieee952Options all;
      all.flag_bumps = false;
      const filter::Ieee952Fit exact_fit = filter::fit_ieee952(exact, all);
      filter::Ieee952Model t;
      t.coef = {0.0, truth.white, exact_fit.model.coef[filter::kTermFlicker], truth.rrw, 0.0};
      print_row(os, "        truth", table_values(t, filter::read_floor(exact).B, truth, gyro),
                {true, true, exact_fit.supported[filter::kTermFlicker], true, true});
    }
  }
  os << "\nQ, ARW/VRW, B, RRW, R: the full IEEE 952 model 3Q²/τ² + N²/τ + (2 ln2/π) B² + K²τ/3 + R²τ²/2 fitted"
        "\nto the curve (bumps left out); unsupported: the curve does not need the term (likelihood-ratio test,"
        "\nsee filter/analysis/allan.hpp). B min: σ/0.664 at the first minimum of the fitted points; GM σ, T: a"
        "\nfit of N²/τ + first-order Gauss–Markov(σ, T) + K²τ/3 to them (neither B measures a Gauss–Markov σ)."
     << (scenario ? "\ntruth: the configured noise; for B, the readings of the exact curve of that noise.\n" : "\n");
  os << "\nbumps (τ ranges above the fit beyond their confidence, left out of it: dither, vibration):\n";
  bool any = false;
  for (int i = 0; i < 6; ++i)
    for (const filter::AllanBump& b : readings[static_cast<std::size_t>(i)].ieee.bumps) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "  %-8s τ %.4g … %.4g s: peak ×%.3g (%.2f dB) at %.4g s\n", kSensors[i],
                    b.tau_first_s, b.tau_last_s, b.excess, b.excess_db(), b.tau_peak_s);
      os << buf;
      any = true;
    }
  if (!any) os << "  none\n";
}

void write_csv(const std::filesystem::path& path, const std::array<filter::AllanCurve, 6>& curves) {
  std::vector<std::string> columns{"tau_s"};
  for (int i = 0; i < 6; ++i) columns.push_back(std::string(kSensors[i]) + (i < 3 ? "_deg_h" : "_ug"));
  columns.insert(columns.end(), {"count", "edf"});
  CsvWriter csv(path.string(), columns);
  for (std::size_t j = 0; j < curves[0].size(); ++j) {
    const filter::AllanPoint& p = curves[0][j];
    std::vector<double> row{p.tau_s};
    for (const auto& c : curves) row.push_back(c[j].adev);
    row.insert(row.end(), {static_cast<double>(p.terms), p.edf});
    csv.write_row(row);
  }
  csv.close();
}

/// DIR/allan_fit.csv: per sensor the full IEEE 952 model fitted to its curve, in the curve's
/// units (Q in deg/h·s or µg·s, N in deg/h·√s or µg·√s, B in deg/h or µg, K in deg/h/√s or
/// µg/√s, R in deg/h/s or µg/s), an empty cell for a term the curve does not support; `supported`
/// lists the supported terms ("Q N ..."); lr_* the likelihood-ratio statistic of each term against
/// lr_threshold (see filter::Ieee952Fit); bumps, the number of bumps (allan_bumps.csv); then the
/// configured truth when simulated, empty from a log.
void write_fit_csv(const std::filesystem::path& path, const std::array<Readings, 6>& readings,
                   const std::optional<config::Scenario>& scenario) {
  CsvWriter csv(path.string(), {"sensor", "unit", "quantization_Q", "white_N", "bias_instability_B",
                                "rate_random_walk_K", "rate_ramp_R", "supported", "lr_Q", "lr_N", "lr_B", "lr_K",
                                "lr_R", "lr_threshold", "bumps", "true_N", "true_K", "true_gm_sigma",
                                "true_gm_time_s"});
  for (int i = 0; i < 6; ++i) {
    const filter::Ieee952Fit& f = readings[static_cast<std::size_t>(i)].ieee;
    std::string supported;
    std::vector<CsvCell> cells{kSensors[i], i < 3 ? "deg/h" : "ug"};
    for (int j = 0; j < filter::kIeee952Terms; ++j) {
      const bool in = f.supported[static_cast<std::size_t>(j)];
      cells.push_back(in ? CsvCell(f.model.coef[static_cast<std::size_t>(j)]) : CsvCell());
      if (in) supported += (supported.empty() ? "" : " ") + std::string(filter::ieee952_symbol(j));
    }
    cells.emplace_back(supported);
    for (const double lr : f.lr) cells.emplace_back(lr);
    cells.insert(cells.end(), {CsvCell(f.lr_threshold), CsvCell(static_cast<double>(f.bumps.size()))});
    if (scenario) {
      const filter::NoiseModel truth = configured_noise(scenario->sim.noise, i);
      cells.insert(cells.end(), {CsvCell(truth.white), CsvCell(truth.rrw), CsvCell(truth.gm_sigma),
                                 CsvCell(truth.gm_time_s)});
    } else {
      cells.insert(cells.end(), {CsvCell(), CsvCell(), CsvCell(), CsvCell()});
    }
    csv.write_cells(cells);
  }
  csv.close();
}

/// DIR/allan_bumps.csv: one row per bump (filter::AllanBump): the sensor, the τ range of its
/// points, the τ of its peak and the excess there (adev / model adev, and in dB).
void write_bumps_csv(const std::filesystem::path& path, const std::array<Readings, 6>& readings) {
  CsvWriter csv(path.string(), {"sensor", "tau_first_s", "tau_last_s", "tau_peak_s", "excess", "excess_db"});
  for (int i = 0; i < 6; ++i)
    for (const filter::AllanBump& b : readings[static_cast<std::size_t>(i)].ieee.bumps)
      csv.write_cells({kSensors[i], b.tau_first_s, b.tau_last_s, b.tau_peak_s, b.excess, b.excess_db()});
  csv.close();
}

}  // namespace

Command add_allan(CLI::App& app) {
  struct Options {
    ScenarioOptions scenario;
    SampleSource source;
    std::string out = "out/allan";
    int taus = 0;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = add_command(
      app, "allan",
      "Overlapping Allan deviation (IEEE Std 952) of static gyro and accelerometer data, from a log or from the "
      "scenario simulated without rotation: fit the full IEEE 952 model (quantization, ARW/VRW, bias instability, "
      "rate random walk, rate ramp) per sensor, print the terms the curve supports and the bumps no term explains; "
      "write DIR/allan.csv, allan_fit.csv, allan_bumps.csv (and DIR/scenario.resolved.yaml when simulated)");
  opt->scenario.add_to(*sub, /*overrides=*/true);
  CLI::Option* log = sub->add_option("--log", opt->source.log_path,
                                     "static IMU log (CSV: t,dtheta_x,...,enc_x,enc_z); the gimbals must not move");
  add_log_format_option(*sub, opt->source, log);
  for (const char* name : {"--config", "--seed", "--duration-s"}) sub->get_option(name)->excludes(log);
  sub->add_option("--max-interval-ratio", opt->source.reader.max_interval_ratio,
                  "reject a time interval longer than this many times the first interval (0: no check)")
      ->capture_default_str()
      ->check(bounded(0.0, 1e6))
      ->needs(log);
  add_gap_options(*sub, opt->source.reader, log);
  sub->add_option("--out", opt->out, "output directory")->capture_default_str();
  sub->add_option("--taus", opt->taus, "averaging times log-spaced this many per decade (0: octaves, m = 1, 2, 4, ...)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  add_plots_flag(*sub, &opt->out);
  return {sub, [opt] {
            SampleSource source = opt->source;
            std::optional<config::Scenario> scenario;
            if (source.simulated()) {
              scenario = opt->scenario.load();
              scenario->sim.scheme.segments.clear();  // a static run: the gimbals stay at their start angles
              source.simulation = scenario->sim;
            } else if (source.log_format.format == LogFormat::CsvMap) {  // the log: section beside the log
              const auto dir = std::filesystem::path(source.log_path).parent_path();
              use_log_mapping(source, opt->scenario.load(dir.empty() ? "." : dir));
            }
            OutputFolder out(opt->out, "allan");
            const StaticRun run = read_static(source);
            std::array<filter::AllanCurve, 6> curves;
            for (int i = 0; i < 6; ++i)
              curves[i] =
                  filter::allan_deviation_phase(run.phase[i], run.tau0_s, {filter::AllanKind::Overlapping, opt->taus});
            std::ostringstream text;
            text << "allan: " << run.samples << " samples, τ0 = " << run.tau0_s << " s ("
                 << run.tau0_s * static_cast<double>(run.samples) << " s); overlapping Allan deviation at "
                 << curves[0].size() << " τ from " << curves[0].front().tau_s << " to " << curves[0].back().tau_s
                 << " s\n";
            std::array<Readings, 6> readings;
            for (int i = 0; i < 6; ++i) readings[static_cast<std::size_t>(i)] = read_curve(curves[i]);
            print_tables(text, curves, readings, scenario);
            write_csv(out.temp("allan.csv"), curves);
            write_fit_csv(out.temp("allan_fit.csv"), readings, scenario);
            write_bumps_csv(out.temp("allan_bumps.csv"), readings);
            const std::filesystem::path resolved = scenario ? write_resolved_beside(*scenario, out) : "";
            text << "  curves     " << out.final_path("allan.csv").string() << '\n';
            if (scenario) text << "  scenario   " << resolved.string() << '\n';
            commit_and_print(out, text.str());
          }};
}

}  // namespace rins::tools::cli
