// rins calibrate: the online calibration filter over a simulation of the scenario (default) or a log.

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <stdexcept>
#include <sstream>
#include <string_view>
#include <tuple>

#include "models/units.hpp"
#include "rotation/scheme.hpp"
#include "filter/analysis/observability.hpp"
#include "tools/align.hpp"
#include "tools/calibrate.hpp"
#include "tools/csv.hpp"
#include "tools/commands.hpp"
#include "tools/plot.hpp"

namespace rins::tools::cli {
namespace {

/// Decimals shown for a report unit.
int decimals(const std::string& unit) {
  if (unit == "deg/h") return 5;
  if (unit == "deg" || unit == "ug") return 2;
  return 3;  // arcsec, mm
}

void print_nav_line(std::ostream& os, const char* which, const NavigateSummary& n) {
  const double v = n.have_truth ? n.max_horizontal_velocity_error_m_s : n.max_horizontal_speed_m_s;
  os << "navigation with the " << which << " calibration: max horizontal velocity " << (n.have_truth ? "error " : "")
     << fixed(1e3 * v, 3) << " mm/s  (" << n.nav_path.string();
  if (n.rows_written != n.rows) os << ", " << n.rows_written << " rows at " << format_double(n.rows_rate_hz) << " Hz";
  os << ")\n";
}

}  // namespace

namespace {
/// What the run told of the row's state (σ/σ₀ against the thresholds of rins observability), for
/// the table: empty for an observable state and for rows without σ₀ (the polar forms).
std::string observability_mark(const filter::CalibrationRow& r) {
  if (!r.sigma0 || !(*r.sigma0 > 0.0)) return "";
  const double ratio = r.sigma / *r.sigma0;
  const filter::Observability o = filter::classify(ratio);
  if (o == filter::Observability::Observable) return "";
  return std::string("  ") + (o == filter::Observability::Unobservable ? "UNOBSERVABLE" : "weak") + " (σ/σ₀ " +
         fixed(ratio, 2) + ")";
}
}  // namespace

void print_calibration_table(std::ostream& os, const std::vector<filter::CalibrationRow>& table, bool have_truth) {
  constexpr int kName = 14, kNum = 12;
  os << std::string("parameter") + std::string(kName - 9, ' ') << (have_truth ? pad("truth", kNum) : "")
     << pad("estimate", kNum) << pad("±3σ", kNum) << (have_truth ? pad("error/σ", 10) : "") << "  unit\n";
  for (const filter::CalibrationRow& r : table) {
    const int d = decimals(r.unit);
    std::string name = r.name;
    name.resize(std::max<std::size_t>(name.size(), kName), ' ');
    os << name;
    if (have_truth) os << pad(r.truth ? fixed(*r.truth, d) : "-", kNum);
    os << pad(fixed(r.estimate, d), kNum) << pad(fixed(3.0 * r.sigma, d), kNum);
    if (have_truth) os << pad(r.sigma > 0.0 && r.error() ? fixed(*r.error() / r.sigma, 2) : "-", 10);
    os << "  " << r.unit << observability_mark(r) << '\n';
  }
}

namespace {
/// One row of the side-by-side table: the online row and the smoothed and paper-fit rows of the same
/// parameter (nullptr: the method has no value for it; the fit only where it determined it).
struct SideBySideRow {
  const filter::CalibrationRow* online;
  const filter::CalibrationRow* smoothed;
  const filter::CalibrationRow* fit;
};

std::vector<SideBySideRow> side_by_side_rows(const CalibrateSummary& s) {
  const auto find = [](const std::vector<filter::CalibrationRow>* t, const std::string& name) -> const filter::CalibrationRow* {
    if (t == nullptr) return nullptr;
    for (const auto& r : *t)
      if (r.name == name) return &r;
    return nullptr;
  };
  const std::vector<filter::CalibrationRow>* smoothed = s.smooth ? &s.smooth->table : nullptr;
  const std::vector<filter::CalibrationRow>* fitted = s.fit ? &s.fit->table : nullptr;
  std::vector<SideBySideRow> rows;
  for (const filter::CalibrationRow& r : s.table) {
    const filter::CalibrationRow* fit_row = find(fitted, r.name);
    if (fit_row != nullptr) {  // the fit's values where it determined them
      const bool dbeta = r.name.rfind("dbeta", 0) == 0;
      const bool bias = r.name.rfind("accel", 0) == 0;
      if ((dbeta && !s.fit->result.dbeta_valid) || (!dbeta && !bias && !s.fit->result.lever_valid) ||
          (bias && !(s.fit->result.sigma_bias_z > 0.0)))
        fit_row = nullptr;
    }
    rows.push_back({&r, find(smoothed, r.name), fit_row});
  }
  return rows;
}

/// Online | smoothed | paper fit, row by row of the online table (a method without the row: "-").
void print_side_by_side(std::ostream& os, const CalibrateSummary& s) {
  constexpr int kName = 14, kNum = 10, kSig = 9;
  const std::vector<filter::CalibrationRow>* smoothed = s.smooth ? &s.smooth->table : nullptr;
  const std::vector<filter::CalibrationRow>* fitted = s.fit ? &s.fit->table : nullptr;
  os << std::string("parameter") + std::string(kName - 9, ' ') << (s.have_truth ? pad("truth", kNum) : "")
     << pad("online", kNum) << pad("±3σ", kSig) << pad("smoothed", kNum) << pad("±3σ", kSig)
     << pad("paper fit", kNum) << pad("±3σ", kSig) << "  unit\n";
  for (const SideBySideRow& row : side_by_side_rows(s)) {
    const filter::CalibrationRow& r = *row.online;
    const int d = decimals(r.unit);
    std::string name = r.name;
    name.resize(std::max<std::size_t>(name.size(), kName), ' ');
    os << name;
    if (s.have_truth) os << pad(r.truth ? fixed(*r.truth, d) : "-", kNum);
    for (const filter::CalibrationRow* m : {row.online, row.smoothed, row.fit}) {
      if (m == nullptr) {
        os << pad("-", kNum) << pad("", kSig);
        continue;
      }
      os << pad(fixed(m->estimate, d), kNum) << pad(fixed(3.0 * m->sigma, d), kSig);
    }
    os << "  " << r.unit << observability_mark(r) << '\n';
  }
  if (s.have_truth) {  // RMS of error/σ over the rows each method has, the constants of the paper only
    os << "error/σ RMS over dbeta and lever arms:";
    const char* names[] = {"online", "smoothed", "paper fit"};
    int k = 0;
    for (const std::vector<filter::CalibrationRow>* t : {&s.table, smoothed, fitted}) {
      const char* label = names[k++];
      if (t == nullptr || (t == fitted && !(s.fit->result.dbeta_valid && s.fit->result.lever_valid))) continue;
      double sum = 0.0;
      int n = 0;
      for (const auto& row : *t)
        if ((row.name.rfind("dbeta", 0) == 0 || row.name.rfind("lever", 0) == 0) && row.error() && row.sigma > 0.0) {
          sum += std::pow(*row.error() / row.sigma, 2);
          ++n;
        }
      if (n > 0) os << "  " << label << " " << fixed(std::sqrt(sum / n), 2);
    }
    os << '\n';
  }
  if (s.fit && !(s.fit->result.dbeta_valid && s.fit->result.lever_valid)) {  // say why the column is short
    const filter::FitResult& f = s.fit->result;
    int up = 0, down = 0, stages = 0;
    for (const auto& p : f.periods)
      if (p.fitted) ++(p.z_down ? down : up);
    for (const auto& st : f.stages)
      if (st.used) ++stages;
    const char* missing = !f.dbeta_valid && !f.lever_valid ? "Δβ and lever arms" : !f.dbeta_valid ? "Δβ" : "lever arms";
    os << "paper fit: no " << missing << " from this run: " << up << " Z-up and " << down << " Z-down periods fitted, "
       << stages << " flip stages used (Δβ needs a Z-up and a Z-down period, the lever arms two flip stages)\n";
  }
}

/// DIR/table.csv: the printed calibration table as numbers, for rins plot (tools/README.md); a cell
/// the table prints as "-" is empty.
void write_table_csv(const std::filesystem::path& path, const CalibrateSummary& s) {
  CsvWriter csv(path.string(), {"parameter", "unit", "truth", "online", "online_3sigma", "smoothed", "smoothed_3sigma",
                                "fit", "fit_3sigma", "sigma_ratio", "observability"});
  const auto cell = [](double v) { return std::isfinite(v) ? CsvCell(v) : CsvCell(); };  // "-" in the print
  for (const SideBySideRow& row : side_by_side_rows(s)) {
    std::vector<CsvCell> cells{row.online->name, row.online->unit,
                               s.have_truth && row.online->truth ? cell(*row.online->truth) : CsvCell()};
    for (const filter::CalibrationRow* m : {row.online, row.smoothed, row.fit}) {
      cells.push_back(m != nullptr ? cell(m->estimate) : CsvCell());
      cells.push_back(m != nullptr ? cell(3.0 * m->sigma) : CsvCell());
    }
    // the online filter's σ/σ₀ and its class (rins observability's thresholds); empty for the polar forms
    const filter::CalibrationRow& r = *row.online;
    if (r.sigma0 && *r.sigma0 > 0.0) {
      cells.push_back(cell(r.sigma / *r.sigma0));
      cells.push_back(filter::to_string(filter::classify(r.sigma / *r.sigma0)));
    } else {
      cells.push_back(CsvCell());
      cells.push_back(CsvCell());
    }
    csv.write_cells(cells);
  }
  csv.close();
}

/// DIR/moves.csv: the turns of the scenario's rotation scheme laid out on the run from t0
/// (rotation::Profile, both gimbals at 0 at t0 as the simulator starts them), for rins plot. A
/// scheme the profile refuses over this run (too many turns for a long log) leaves the file with
/// its header only: the figures then go without the turns, the run is not failed for them.
void write_moves_csv(const std::filesystem::path& path, const config::Scenario& scenario, double t0, double t1) {
  CsvWriter csv(path.string(), {"t_start", "t_end", "axis", "angle_deg", "theta_x_start_deg", "theta_z_start_deg"});
  std::vector<rotation::Profile::Move> moves;
  try {
    if (!scenario.sim.scheme.segments.empty() && t1 > t0) moves = rotation::Profile(scenario.sim.scheme, t1 - t0).moves();
  } catch (const std::invalid_argument&) {
    moves.clear();
  }
  for (const rotation::Profile::Move& m : moves) {
    if (m.t_start > t1 - t0) break;
    csv.write_cells({t0 + m.t_start, t0 + m.t_end(), rotation::axis_name(m.axis), m.sign * m.shape.angle * units::kRadToDeg,
                     m.theta_x0 * units::kRadToDeg, m.theta_z0 * units::kRadToDeg});
  }
  csv.close();
}

/// DIR/summary.txt: the printed result, for the report of rins plot (checked with it by commit_and_print).
void write_text_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  file << text;
  file.close();
  if (!file) throw std::runtime_error("cannot write " + path.string());
}
}  // namespace

void print_summary(std::ostream& os, const CalibrateSummary& s) {
  if (s.alignment) print_alignment(os, *s.alignment);
  os << "calibration at t = " << fixed(s.t1, 3) << " s, residuals to the prior; truth: "
     << (!s.have_truth              ? "none (give --truth)"
         : s.truth_from_scenario ? "parameters from the scenario, biases and states from the truth file"
                                 : "the simulation")
     << '\n';
  if (s.smooth || s.fit || !s.failures.empty()) {
    os << "online: the filter at the end; smoothed: the iterated "
       << (s.smooth && !s.smooth->result.solver_stats.empty() ? "CHOLMOD batch" : "fixed-point")
       << " smoother over the whole run (biases at the end); paper fit: Eq 21-23 (rins fit; its bias: the run mean)\n";
    print_side_by_side(os, s);
  } else {
    print_calibration_table(os, s.table, s.have_truth);
  }
  const filter::FilterStats& st = s.stats;
  const double span = s.t1 - s.t0;
  os << "filter: " << s.samples << " samples (" << fixed(span, 3) << " s), ZUPTs " << st.zupt_accepted
     << " accepted / " << st.zupt_rejected << " rejected by the gate / " << st.zupt_skipped
     << " skipped at ramp kinks, " << st.health_failures
     << " covariance health failures; filter pass (" << s.pass_contents << "): " << fixed(s.wall_s, 3)
     << " s wall time, " << fixed(s.wall_s > 0.0 ? static_cast<double>(s.samples) / s.wall_s : 0.0, 0)
     << " samples/s\n";
  const filter::ModelVerdict& m = s.model;
  os << "model: " << filter::to_string(m.fit) << " (ZUPT NIS mean " << fixed(m.nis_mean, 3) << ", band "
     << fixed(m.nis_low, 3) << ".." << fixed(m.nis_high, 3) << "; " << fixed(100.0 * m.rejected_fraction, 2)
     << " % rejected by the gate, 0.1 % expected)" << (*m.reason ? ": " : "") << m.reason << '\n';
  if (const std::string g = gap_summary_line(s.gaps); !g.empty()) os << g << '\n';
  print_nav_line(os, "prior", s.nav_prior);
  print_nav_line(os, "final", s.nav_final);
  if (s.have_truth && s.alignment)
    os << "  (free inertial from the aligned state at the end of the alignment window: the Schuler oscillation of "
          "its attitude error dominates these maxima, not the calibration)\n";
  else if (s.have_truth)
    os << "  (free inertial from the scenario's nav.initial errors: the Schuler oscillation of the initial attitude "
          "error dominates these maxima, not the calibration)\n";
  os << "  states       " << s.states_path.string() << '\n'
     << "  calibration  " << s.calibration_path.string() << '\n'
     << "  scenario     " << s.resolved_path.string() << '\n';
  if (!s.gaps_path.empty()) os << "  gaps         " << s.gaps_path.string() << '\n';
  if (s.smooth)
    os << "  smoothed     " << s.smoothed_path.string() << "  (" << s.smooth->result.iterations << " iterations, "
       << fixed(s.smooth->wall_s, 1) << " s)\n";
  if (!s.imu_path.empty())
    os << "  log          " << s.imu_path.string() << '\n' << "  truth        " << s.truth_path.string() << '\n';
}

Command add_calibrate(CLI::App& app) {
  struct Options {
    ScenarioOptions scenario;
    LogOptions log;
    CalibrateInputs in;
    std::optional<filter::LayoutKind> layout;
    std::string out = "out/calibrate";
    std::optional<double> align_s;
  };
  auto opt = std::make_shared<Options>();
  auto status = std::make_shared<ExitCode>(kOk);
  CLI::App* sub = add_command(
      app, "calibrate",
      "Online calibration filter over the scenario simulated on the fly (default: the paper's experiment) or over "
      "a log: print the calibration table; write DIR/states.csv, calibration.yaml, nav_prior.csv, nav_final.csv, "
      "scenario.resolved.yaml, table.csv, moves.csv, summary.txt");
  opt->scenario.add_to(*sub, /*overrides=*/true);
  opt->log.add_to(*sub, /*required=*/false,
                  "truth CSV with the log's times: truth column (parameters from the scenario) and errors");
  opt->log.simulation_only(*sub);
  sub->add_option("--out", opt->out, "output directory")->capture_default_str();
  sub->add_option("--states-rate-hz", opt->in.states_rate_hz, "rows of states.csv per second (0: every sample)")
      ->capture_default_str()
      ->check(bounded(0.0, 10000.0));
  sub->add_option("--nav-rate-hz", opt->in.nav_rate_hz,
                  "rows of nav_prior.csv and nav_final.csv per second (0: every sample; the summary's figures are "
                  "over every sample either way)")
      ->capture_default_str()
      ->check(bounded(0.0, 10000.0));
  sub->add_flag("--save-log", opt->in.save_log, "simulation: also write DIR/imu.csv and DIR/truth.csv")
      ->excludes(opt->log.log);
  sub->add_flag("!--no-smooth", opt->in.smooth, "skip the smoothed column (the iterated fixed-point smoother)");
  const std::map<std::string, filter::SmootherKind> smoothers{{"fixed-point", filter::SmootherKind::FixedPoint},
                                                              {"batch", filter::SmootherKind::Batch}};
  sub->add_option("--smoother", opt->in.smoother.kind,
                  "the smoothed column's smoother: fixed-point or batch (CHOLMOD), as rins smooth --method")
      ->transform(CLI::CheckedTransformer(smoothers, CLI::ignore_case))
      ->default_str("fixed-point");
  sub->add_flag("!--no-fit", opt->in.fit, "skip the paper-fit column (rins fit)");
  sub->add_option("--align", opt->align_s,
                  "the site attitude is not known: align over the first S seconds at rest (coarse, then the fine "
                  "ZUPT/gyrocompassing filter; the gimbals may turn); the calibration filter continues from the "
                  "fine alignment at t0 + S with its attitude and covariance");
  add_layout_option(*sub, opt->layout);
  add_plots_flag(*sub, &opt->out);
  return {sub, [opt, status] {
            CalibrateInputs in = opt->in;
            if (opt->align_s) {
              if (!(*opt->align_s > 0.0 && std::isfinite(*opt->align_s)))
                throw InputError("--align: S must be a number of seconds > 0 (got " + format_double(*opt->align_s) +
                                 ")");
              in.align_s = *opt->align_s;
            }
            if (!std::isfinite(in.states_rate_hz) || in.states_rate_hz < 0.0)
              throw InputError("--states-rate-hz must be a number >= 0 (0: every sample)");
            in.out_dir = opt->out;
            config::Scenario scenario;
            std::tie(scenario, in.source) = opt->log.resolve(opt->scenario);
            if (opt->layout) scenario.filter.layout = *opt->layout;
            OutputFolder out(in.out_dir, "calibrate");
            CalibrateSummary s;
            {
              Progress progress("calibrate");
              s = calibrate(scenario, in, out, progress.callback());
            }
            std::ostringstream text;
            print_summary(text, s);
            write_table_csv(out.temp("table.csv"), s);  // for rins plot: the table, the turns, the printed text
            write_moves_csv(out.temp("moves.csv"), scenario, s.t0, s.t1);
            write_text_file(out.temp("summary.txt"), text.str());
            commit_and_print(out, text.str());  // the online files, also when an offline stage failed
            if (!s.smoother_skipped.empty()) note(s.smoother_skipped);
            for (const StageFailure& f : s.failures) {
              note(f.stage + " failed: " + f.message + "; the online result above stands");
              if (*status == kOk) *status = exit_code_of(f.error);
            }
            if (s.model.fit == filter::ModelVerdict::Fit::DoesNotFit) {
              note("warning: the filter's error model does not fit this data (" + std::string(s.model.reason) +
                   "): its estimates and their sigma cannot be trusted. Likely causes: " +
                   std::string(scenario.filter.layout == filter::LayoutKind::Paper
                                   ? "calibration errors outside the paper layout's 21 states (the full size effect: "
                                     "the x accelerometer's lever arm, lever-arm components along x, the four other "
                                     "installation angles, gyro scale factors; next step: filter.layout: full), "
                                   : scenario.filter.layout == filter::LayoutKind::Full
                                   ? "calibration errors outside the full layout (gyro scale factors: filter.layout: "
                                     "full_gyro_scale; accelerometer scale factors: full_scale), "
                                   : scenario.filter.layout == filter::LayoutKind::FullGyroScale
                                   ? "calibration errors outside the layout (accelerometer scale factors: filter.layout: "
                                     "full_scale), "
                                   : "calibration errors outside the layout, ") +
                   "gimbal motion the "
                   "lever-arm compensation does not follow (servo lag), a base that moved, samples lost from the log (a gap read with --max-interval-ratio 0 loses its increments), or mistuned noise. "
                   "Next steps: rins tune on this log for the noise, rins consistency on a simulation of this "
                   "hardware. Every output is written; exit status " + std::to_string(kModelDoesNotFit) + ".");
              if (*status == kOk) *status = kModelDoesNotFit;
            }
          },
          [status] { return *status; }};
}

}  // namespace rins::tools::cli
