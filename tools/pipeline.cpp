#include "tools/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <cmath>
#include <optional>
#include <system_error>

#include "models/units.hpp"
#include "nav/alignment.hpp"
#include "nav/gap_bridge.hpp"
#include "nav/initial_state.hpp"
#include "nav/navigator.hpp"
#include "rotation/kinematics.hpp"
#include "tools/finite.hpp"
#include "tools/log_io.hpp"
#include "tools/sample_relay.hpp"

namespace rins::tools {

double WallClock::seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

std::filesystem::path write_resolved_beside(const config::Scenario& scenario, OutputFolder& out) {
  write_yaml_file(out.temp(kResolvedScenarioFile).string(), config::to_yaml(scenario),
                  out.final_path(kResolvedScenarioFile).string());
  return out.final_path(kResolvedScenarioFile);
}

SimulateSummary simulate_to_files(const config::Scenario& scenario, const std::filesystem::path& dir,
                                  const ProgressFn& progress) {
  OutputFolder folder(dir, "simulate");
  SimulateSummary s = simulate_to_files(scenario, folder, progress);
  folder.commit();
  return s;
}

SimulateSummary simulate_to_files(const config::Scenario& scenario, OutputFolder& folder, const ProgressFn& progress) {
  const WallClock clock;
  models::Simulator sim(scenario.sim);
  SimulateSummary out;
  out.imu_path = folder.final_path("imu.csv");
  out.truth_path = folder.final_path("truth.csv");
  ImuLogWriter imu(folder.temp("imu.csv").string());
  TruthWriter truth(folder.temp("truth.csv").string());
  double t_end = sim.initial_sample().t;
  try {
    imu.write(sim.initial_sample());
    truth.write(sim.initial_truth());
    models::ImuSample sample;
    models::TruthState state;
    while (sim.next(sample, state)) {
      imu.write(sample);
      truth.write(state);
      t_end = sample.t;
      ++out.samples;
      if (progress && out.samples % kProgressEvery == 0)
        progress(static_cast<double>(out.samples) / static_cast<double>(sim.num_samples()));
    }
  } catch (const NumericalError& e) {
    throw NumericalError("simulation of scenario '" + scenario.name + "': " + e.what() +
                         " (the simulator cannot compute this scenario: look at its values)");
  }
  imu.close();
  truth.close();
  out.resolved_path = write_resolved_beside(scenario, folder);
  out.duration_s = t_end - sim.initial_sample().t;
  out.rate_hz = scenario.sim.rate_hz;
  out.wall_s = clock.seconds();
  if (progress) progress(1.0);
  return out;
}

nav::NavState initial_nav_state(const config::Scenario& scenario, const models::ImuSample& first) {
  return nav::initial_nav_state(scenario.sim.site, first, scenario.nav.initial);
}

// ---- SampleStream ----------------------------------------------------------------------------

struct SampleStream::Files {
  ImuLogReader log;
  std::optional<TruthReader> truth;
  std::string location() const { return log.location(); }
};

SampleStream::SampleStream(const SampleSource& source) {
  has_truth_ = source.has_truth();
  if (source.simulated()) {
    sim_ = std::make_unique<models::Simulator>(source.simulation);
    sample_ = sim_->initial_sample();
    truth_ = sim_->initial_truth();
    count_ = 1;
    return;
  }
  gaps_.policy = source.reader.gaps;
  gaps_.max_gap = source.reader.max_gap;
  gaps_.log = true;
  files_ = std::make_unique<Files>(Files{ImuLogReader(source.log_path, source.log_format, source.reader), std::nullopt});
  log_ = &files_->log;
  if (has_truth_) files_->truth.emplace(source.truth_path, source.reader);
  if (!next()) files_->log.fail("no data rows (the first row is the initial epoch t0)");
}

SampleStream::~SampleStream() = default;

bool SampleStream::next() {
  if (sim_) {
    if (!sim_->next(sample_, truth_)) return false;
    ++count_;
    if (!sample_.dtheta.allFinite() || !sample_.dvel.allFinite() || !std::isfinite(sample_.enc_x) ||
        !std::isfinite(sample_.enc_z))
      fail_numerical("simulation of the scenario",
                     "the simulated IMU sample is not finite (the simulator cannot compute this scenario: look at its "
                     "values)");
    return true;
  }
  Files& f = *files_;
  const models::ImuSample before = sample_;
  const bool read = f.log.next(sample_);
  place_ = f.log.place();  // where() and fail() name the reader's row, also at the end
  if (!read) {
    sample_ = before;
    if (f.truth && f.truth->next(truth_))
      f.truth->csv().fail("the truth has more rows than the log (which ends at " + f.location() + ")");
    return false;
  }
  bridge_.clear();
  if (const std::uint32_t k = f.log.gap(); k > 0) {  // only under GapPolicy::Bridge
    bridge_ = nav::bridge_gap(count_ >= 2 ? &prev_ : nullptr, before, sample_, k);
    gaps_.gaps.push_back(GapRecord{before.t, sample_.t, k, f.location()});
  }
  prev_ = bridge_.empty() ? before : bridge_.back();
  ++count_;
  if (f.truth) {  // the truth row for the log row just read; the times must agree exactly
    const CsvReader& csv = f.truth->csv();
    if (!f.truth->next(truth_))
      csv.fail_at(csv.line() + 1, "the truth ends before the log (log row " + f.location() +
                                      ", t = " + format_double(sample_.t) + " s)");
    if (truth_.t != sample_.t)
      csv.fail("t = " + format_double(truth_.t) + " s does not match the log's t = " + format_double(sample_.t) +
               " s (" + f.location() + ")");
  }
  return true;
}

double SampleStream::fraction() const {
  if (sim_) return std::min(1.0, static_cast<double>(count_ - 1) / static_cast<double>(sim_->num_samples()));
  const ImuLogReader& log = files_->log;
  return log.file_size() > 0 ? std::min(1.0, static_cast<double>(log.bytes_read()) / static_cast<double>(log.file_size()))
                             : 0.0;
}

void StreamSample::fail(const std::string& reason) const {
  if (log_ != nullptr) log_->fail(place_, reason);
  throw std::runtime_error("simulation, t = " + format_double(sample_.t) + " s: " + reason);
}

std::span<const std::string> SampleStream::extra_columns() const {
  return files_ ? files_->log.extra_columns() : std::span<const std::string>();
}

std::span<const double> SampleStream::extra_values() const {
  return files_ ? files_->log.extra_values() : std::span<const double>();
}

std::string StreamSample::where() const { return log_ != nullptr ? log_->location(place_) : "the simulation"; }

void StreamSample::fail_numerical(const std::string& who, const std::string& problem) const {
  throw NumericalError(who + " at t = " + format_double(sample_.t) + " s: " + problem +
                       (log_ != nullptr ? " (the last sample: " + where() + "; it and the rows before it passed the log checks)"
                               : " (the scenario simulated on the fly)"));
}

void check_navigation(const nav::NavState& x, const StreamSample& stream, const std::string& who) {
  if (const std::string problem = nav_state_problem(x); !problem.empty()) stream.fail_numerical(who, problem);
}

// ---- navigation ------------------------------------------------------------------------------

namespace {
/// The part of a truth that the errors read (nav_errors: time, attitude, velocity, position), and back.
nav::NavState truth_part(const models::TruthState& t) { return {t.t, t.q_s_n, t.v_n, t.position}; }
models::TruthState truth_of(const nav::NavState& t) {
  models::TruthState truth;
  truth.t = t.t;
  truth.q_s_n = t.q_s_n;
  truth.v_n = t.v_n;
  truth.position = t.position;
  return truth;
}
}  // namespace

constexpr std::size_t kRowBlock = 2048;  // rows per block: fewer hand-overs (thread wake-ups)

struct NavigatePass::RowRelay {
  explicit RowRelay(NavigatePass& pass)
      : relay([&pass](const NavRow& r) {
          const models::TruthState truth = r.has_truth ? truth_of(r.truth) : models::TruthState{};
          pass.write(r.state, r.has_truth ? &truth : nullptr, r.keep);
        }) {}
  BlockRelay<NavRow, kRowBlock> relay;
};

NavigatePass::NavigatePass(const config::Scenario& scenario, const StreamSample& stream, bool have_truth,
                           const models::ImuParameters& calibration, OutputFolder& folder, const std::string& name,
                           const NavStart* start, bool rows_on_second_thread, double rows_rate_hz)
    : who_("navigation (" + name + ")"),
      out_([&] {
        NavigateSummary s;
        s.have_truth = have_truth;
        s.nav_path = folder.final_path(name);
        s.initial_state = start != nullptr ? start->state : initial_nav_state(scenario, stream.sample());
        s.t0 = stream.sample().t;
        s.rows_rate_hz = rows_rate_hz;
        return s;
      }()),
      writer_(folder.temp(name).string(), have_truth),
      navigator_(out_.initial_state, stream.sample(), calibration, scenario.nav.vertical),
      grid_(rows_rate_hz) {
  if (rows_on_second_thread) relay_ = std::make_unique<RowRelay>(*this);
  record(stream);
}

NavigatePass::~NavigatePass() = default;

void navigate_sample(nav::Navigator& navigator, const StreamSample& stream) {
  stream.guard([&] {
    for (const models::ImuSample& s : stream.bridge()) navigator.push(s);
    navigator.push(stream.sample());
  });
}

void NavigatePass::push(const StreamSample& stream) {
  navigate_sample(navigator_, stream);
  record(stream);
}

void NavigatePass::record(const StreamSample& stream) {
  const nav::NavState& x = navigator_.state();
  check_navigation(x, stream, who_);
  const bool keep = grid_.keep(x.t);
  if (relay_) {
    relay_->relay.push_with([&](NavRow& r) {
      r.state = x;
      const models::TruthState* truth = stream.truth();
      r.has_truth = truth != nullptr;
      if (r.has_truth) r.truth = truth_part(*truth);
      r.keep = keep;
    });
  } else {
    write(x, stream.truth(), keep);
  }
  ++out_.rows;
  if (keep) ++out_.rows_written;
  out_.max_horizontal_speed_m_s = std::max(out_.max_horizontal_speed_m_s, std::hypot(x.v_n.x(), x.v_n.y()));
}

void NavigatePass::write(const nav::NavState& x, const models::TruthState* truth, bool keep) {
  if (keep) {
    writer_.write(x, truth);
    passed_over_.reset();
  } else {
    passed_over_ = NavRow{x, truth != nullptr ? truth_part(*truth) : nav::NavState{}, truth != nullptr, false};
  }
  if (!out_.have_truth) return;  // (read-only here: set before the thread started)
  const NavErrors e = keep ? writer_.last_errors() : nav_errors(x, *truth);
  if (!keep && !(e.phi_n.allFinite() && e.dv_n.allFinite() && e.dp_n.allFinite()))  // as a written row would
    throw NumericalError(out_.nav_path.string() + ": the errors against the truth at t = " + format_double(x.t) +
                         " s are not finite");
  TruthFigures& f = figures_;
  const double dv_h = std::hypot(e.dv_n.x(), e.dv_n.y());
  f.max_horizontal_velocity_error_m_s = std::max(f.max_horizontal_velocity_error_m_s, dv_h);
  f.final_horizontal_velocity_error_m_s = dv_h;
  f.max_abs_attitude_error_rad = f.max_abs_attitude_error_rad.cwiseMax(e.phi_n.cwiseAbs());
  f.final_attitude_error_rad = e.phi_n;
  f.final_horizontal_position_error_m = std::hypot(e.dp_n.x(), e.dp_n.y());
}

void NavigatePass::settle() {
  if (relay_) relay_->relay.finish();
}

NavigateSummary NavigatePass::finish() {
  settle();
  if (passed_over_) {  // the last sample, always a row
    const models::TruthState truth = passed_over_->has_truth ? truth_of(passed_over_->truth) : models::TruthState{};
    writer_.write(passed_over_->state, passed_over_->has_truth ? &truth : nullptr);
    passed_over_.reset();
    ++out_.rows_written;
  }
  writer_.close();
  out_.max_horizontal_velocity_error_m_s = figures_.max_horizontal_velocity_error_m_s;
  out_.final_horizontal_velocity_error_m_s = figures_.final_horizontal_velocity_error_m_s;
  out_.max_abs_attitude_error_rad = figures_.max_abs_attitude_error_rad;
  out_.final_attitude_error_rad = figures_.final_attitude_error_rad;
  out_.final_horizontal_position_error_m = figures_.final_horizontal_position_error_m;
  out_.final_state = navigator_.state();
  out_.t1 = out_.final_state.t;
  out_.wall_s = clock_.seconds();
  return out_;
}

NavigateSummary navigate_source(const config::Scenario& scenario, const SampleSource& source,
                                const models::ImuParameters& calibration, OutputFolder& folder,
                                const std::string& name, const ProgressFn& progress, const NavStart* start,
                                double rows_rate_hz) {
  SampleStream stream(source);  // bad input at the start is reported before anything is written
  if (start != nullptr) {       // after an alignment: from its last sample
    while (stream.sample().t < start->t)
      if (!stream.next()) break;
    if (stream.sample().t != start->t)
      throw InputError("navigation (" + name + "): the source has no sample at t = " + format_double(start->t) +
                       " s, where the alignment ended (" + stream.where() + ")");
  }
  NavigatePass pass(scenario, stream, source.has_truth(), calibration, folder, name, start,
                    /*rows_on_second_thread=*/true, rows_rate_hz);
  try {
    while (stream.next()) {
      pass.push(stream);
      if (progress && stream.count() % kProgressEvery == 0) progress(stream.fraction());
    }
  } catch (...) {
    pass.settle();  // a failure of the writing of an earlier row is the first
    throw;
  }
  NavigateSummary out = pass.finish();
  out.gaps = stream.gap_report();
  out.gaps_path = write_gaps_csv(out.gaps, folder);
  if (progress) progress(1.0);
  return out;
}

SampleSource log_source(const config::Scenario& scenario, const NavigateInputs& in) {
  SampleSource source;
  source.log_path = in.log_path;
  source.truth_path = in.truth_path;
  source.reader = in.reader;
  source.log_format = in.log_format;
  source.log_format.map = scenario.log;
  return source;
}

NavigateSummary navigate_log(const config::Scenario& scenario, const NavigateInputs& in, OutputFolder& folder,
                             const ProgressFn& progress) {
  if (!std::isfinite(in.rows_rate_hz) || in.rows_rate_hz < 0.0)
    throw InputError("the rate of nav.csv must be a number >= 0 (0: every sample)");
  const SampleSource source = log_source(scenario, in);
  NavigateSummary out =
      in.start ? navigate_source(scenario, source, in.start->calibration, folder, "nav.csv", progress, &*in.start,
                                 in.rows_rate_hz)
               : navigate_source(scenario, source, scenario.prior, folder, "nav.csv", progress, nullptr, in.rows_rate_hz);
  out.resolved_path = write_resolved_beside(scenario, folder);
  return out;
}

NavigateSummary navigate_log(const config::Scenario& scenario, const NavigateInputs& in, const ProgressFn& progress) {
  OutputFolder folder(in.out_dir, "navigate");
  NavigateSummary out = navigate_log(scenario, in, folder, progress);
  folder.commit();
  return out;
}


// ---------------------------------------------------------------------------------------------
// Resource estimates

/// Samples in the source: the simulation's count, or a log's size over the length of its first
/// rows (an estimate, for the memory check).
double estimated_samples(const SampleSource& source) {
  if (source.simulated()) return source.simulation.duration_s * source.simulation.rate_hz;
  std::ifstream in(source.log_path, std::ios::binary);
  std::string head(1 << 16, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  const auto lines = static_cast<double>(std::count(head.begin(), head.end(), '\n'));
  std::error_code ec;
  const auto size = static_cast<double>(std::filesystem::file_size(source.log_path, ec));
  if (ec || lines < 2) return 0.0;  // the reader reports what is wrong with such a file
  return size / (static_cast<double>(head.size()) / lines);
}

/// Memory the system can still give (MemAvailable of /proc/meminfo), bytes; 0 where unknown.
double available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kib = 0.0;
  std::string unit;
  while (in >> key >> kib >> unit)
    if (key == "MemAvailable:") return kib * 1024.0;
  return 0.0;
}

void check_memory(double need_bytes, const std::string& what, const std::string& advice) {
  const double have = available_memory_bytes();
  if (have <= 0.0 || need_bytes <= 0.8 * have) return;
  char msg[128];
  std::snprintf(msg, sizeof msg, " would need about %.1f GB; %.1f GB are available: ", need_bytes / 1e9, have / 1e9);
  throw InputError(what + msg + advice);
}

std::uint64_t GapReport::missing() const {
  std::uint64_t n = 0;
  for (const GapRecord& g : gaps) n += g.missing;
  return n;
}

std::uint32_t GapReport::longest() const {
  std::uint32_t n = 0;
  for (const GapRecord& g : gaps) n = std::max(n, g.missing);
  return n;
}

std::string gap_summary_line(const GapReport& r) {
  if (!r.log) return "";
  if (r.policy == GapPolicy::Reject) return "gaps: reject (a gap in the log refuses it; none found)";
  return "gaps: bridge (--max-gap " + std::to_string(r.max_gap) + "): " + std::to_string(r.gaps.size()) +
         " gap" + (r.gaps.size() == 1 ? "" : "s") + " bridged, " + std::to_string(r.missing()) + " sample" +
         (r.missing() == 1 ? "" : "s") + " missing, longest " + std::to_string(r.longest()) + " (gaps.csv)";
}

std::filesystem::path write_gaps_csv(const GapReport& r, OutputFolder& out) {
  if (!r.log || r.policy != GapPolicy::Bridge) return {};
  CsvWriter csv(out.temp("gaps.csv").string(), {"t_before_s", "t_after_s", "missing", "where"});
  for (const GapRecord& g : r.gaps)
    csv.write_cells({g.t_before, g.t_after, static_cast<double>(g.missing), CsvCell(g.where)});
  csv.close();
  return out.final_path("gaps.csv");
}

void refuse_bridge(const SampleSource& source, const std::string& command, const std::string& why) {
  if (!source.simulated() && source.reader.gaps == GapPolicy::Bridge)
    throw InputError(command + " cannot bridge gaps (--gaps bridge): " + why +
                     "; use --gaps reject (the default), which refuses a log with a gap at its first one");
}

filter::GapBounds gap_bounds(const config::Scenario& s) {
  filter::GapBounds b;
  for (const auto& seg : s.sim.scheme.segments)
    b.max_gimbal_accel_rad_s2 = std::max(b.max_gimbal_accel_rad_s2, std::abs(seg.accel_rad_s2));
  const double r0 = s.filter.initial.lever_arm;  // every component's initial sigma
  for (const Eigen::Vector3d& r : s.prior.lever_arm)
    b.max_lever_arm_m = std::max(b.max_lever_arm_m, r.norm() + 3.0 * std::sqrt(3.0) * r0);
  b.encoder_resolution_rad = s.sim.noise.encoder_resolution_rad;
  return b;
}

}  // namespace rins::tools
