// What a host writes to run the online calibration inside its own navigation software: fill the
// engine's configuration in code, stream the IMU samples through it, read the estimate. Built
// against the installed package (find_package(rins), rins::filter) and nothing else of rins.
//
//   embed_host IMU.csv     (the rins-csv log: t,dtheta_x..z,dvel_x..z,enc_x,enc_z; row 1 = t0)
//
// The configuration below is the shipped scenario config/zhang2015.yaml written out by hand, as a
// host would write its own: the test suite checks that this program prints the same estimates
// as `rins calibrate --no-smooth --no-fit` on the same log.

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include <rins/filter/engine.hpp>
#include <rins/models/units.hpp>

namespace {

using namespace rins;
using units::kArcsecToRad, units::kDegPerHourToRadPerS, units::kDegToRad, units::kMicroGToMPerS2, units::kMmToM;

filter::EngineConfig host_config() {
  filter::EngineConfig c;
  // where the system stands and how its base is turned
  c.site.position = {39.98 * kDegToRad, 116.34 * kDegToRad, 50.0};
  c.site.heading_rad = c.site.pitch_rad = c.site.roll_rad = 0.0;
  c.initial_errors.attitude_error_rad = Eigen::Vector3d(5.0, -4.0, 30.0) * kArcsecToRad;
  // the calibration the system compensates with at the start
  c.prior.install = {20.0 * kArcsecToRad, -40.0 * kArcsecToRad, 8.0 * kArcsecToRad,
                     -6.0 * kArcsecToRad, 5.0 * kArcsecToRad,   -4.0 * kArcsecToRad};
  // the filter: the sensor grade and how much the prior is trusted
  filter::FilterConfig& f = c.filter;
  f.propagation_rate_hz = 10.0;
  f.zupt_rate_hz = 10.0;
  f.zupt_sigma_m_s = 0.001 * kMmToM;
  f.gate_chi2 = 16.27;
  f.noise.gyro_arw = 0.002 * kDegToRad / 60.0;
  f.noise.accel_vrw = 8.0 * kMicroGToMPerS2;
  f.noise.gyro_bias_rw = 0.00424 * kDegPerHourToRadPerS / 60.0;
  f.noise.accel_bias_rw = 0.0471 * kMicroGToMPerS2;
  f.initial.attitude = Eigen::Vector3d(10.0, 10.0, 60.0) * kArcsecToRad;
  f.initial.velocity = Eigen::Vector3d::Constant(0.001);
  f.initial.position = Eigen::Vector3d::Constant(0.1);
  f.initial.gyro_bias = Eigen::Vector3d::Constant(0.05 * kDegPerHourToRadPerS);
  f.initial.accel_bias = Eigen::Vector3d::Constant(100.0 * kMicroGToMPerS2);
  f.initial.dbeta = 30.0 * kArcsecToRad;
  f.initial.lever_arm = 30.0 * kMmToM;
  return c;
}

bool parse_row(const std::string& line, models::ImuSample& s) {
  std::istringstream in(line);
  double v[9];
  char comma = ',';
  for (int i = 0; i < 9; ++i)
    if (!(in >> v[i]) || (i < 8 && !(in >> comma && comma == ','))) return false;
  s.t = v[0];
  s.dtheta = {v[1], v[2], v[3]};
  s.dvel = {v[4], v[5], v[6]};
  s.enc_x = v[7];
  s.enc_z = v[8];
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::cerr << "usage: embed_host IMU.csv [ALIGN_S]   (ALIGN_S: the site attitude is not known: align over "
                 "the first ALIGN_S seconds)\n";
    return 2;
  }
  const double align_s = argc == 3 ? std::atof(argv[2]) : 0.0;
  if (argc == 3 && !(align_s > 0.0)) {
    std::cerr << "ALIGN_S must be a number of seconds > 0\n";
    return 2;
  }
  std::ifstream log(argv[1]);
  std::string line;
  if (!log || !std::getline(log, line)) {
    std::cerr << argv[1] << ": cannot read the header\n";
    return 2;
  }
  models::ImuSample sample;
  long row = 1;
  auto next = [&] {
    if (!std::getline(log, line)) return false;
    ++row;
    if (!parse_row(line, sample)) {
      std::cerr << argv[1] << ":" << row << ": not a row of 9 numbers\n";
      std::exit(2);
    }
    return true;
  };
  if (!next()) {
    std::cerr << argv[1] << ": no initial epoch\n";
    return 2;
  }
  const filter::EngineConfig config = host_config();
  const auto make_engine = [&] {
    if (align_s <= 0.0) return filter::Engine(config, sample);
    filter::AlignmentConfig a;
    a.window_s = align_s;
    filter::Aligner aligner(config.filter, config.prior, config.site.position, a, sample);
    while (!aligner.done()) {
      if (aligner.phase() == filter::AlignPhase::Failed) {
        std::cerr << argv[1] << ":" << row << ": alignment failed: " << filter::to_string(aligner.failure()) << "\n";
        std::exit(2);
      }
      if (!next()) {
        std::cerr << argv[1] << ": the log ends before the alignment window\n";
        std::exit(2);
      }
      if (!filter::consumed(aligner.push(sample))) {
        std::cerr << argv[1] << ":" << row << ": sample refused by the alignment\n";
        std::exit(2);
      }
    }
    const filter::AlignmentResult& r = aligner.result();
    std::printf("aligned at t = %.3f s: heading %.5f deg, pitch %.5f deg, roll %.5f deg (1 sigma %.2f %.2f %.2f arcsec)\n",
                r.t_end, r.angles.heading_rad / kDegToRad, r.angles.pitch_rad / kDegToRad, r.angles.roll_rad / kDegToRad,
                r.angles_sigma[0] / kArcsecToRad, r.angles_sigma[1] / kArcsecToRad, r.angles_sigma[2] / kArcsecToRad);
    return filter::Engine(config, std::move(aligner));
  };
  filter::Engine engine = make_engine();
  while (next()) {
    const filter::PushStatus st = engine.push(sample);
    if (!filter::consumed(st)) {
      std::cerr << argv[1] << ":" << row << ": sample refused: " << filter::to_string(st) << "\n";
      return 2;
    }
  }

  // the estimated residuals (compensated − prior) with 3σ, in the units engineers read
  const auto residual = engine.calibration_residual();
  const filter::Estimate e = engine.estimate();
  const auto names = filter::Engine::state_names();
  std::printf("calibration at t = %.3f s, residuals to the prior\n", e.t);
  std::printf("%-14s %11s %11s  %s\n", "parameter", "estimate", "±3σ", "unit");
  for (int i = 0; i < filter::DefaultLayout::kCal; ++i) {
    const int k = filter::DefaultLayout::kNav + i;
    const std::string_view name = names[static_cast<std::size_t>(k)];
    struct Unit { const char* name; double si; int digits; };
    const Unit u = name.starts_with("gyro") ? Unit{"deg/h", kDegPerHourToRadPerS, 5}
                   : name.starts_with("accel") ? Unit{"ug", kMicroGToMPerS2, 2}
                   : name.starts_with("dbeta") ? Unit{"arcsec", kArcsecToRad, 3}
                                               : Unit{"mm", kMmToM, 3};
    std::printf("%-14.*s %11.*f %11.*f  %s\n", static_cast<int>(name.size()), name.data(), u.digits,
                residual[i] / u.si, u.digits, 3.0 * e.sigma[k] / u.si, u.name);
  }
  const filter::FilterStats& s = engine.stats();
  const filter::ModelVerdict m = engine.model();
  std::printf("filter: %llu samples, ZUPTs %llu accepted / %llu rejected by the gate\n",
              static_cast<unsigned long long>(s.samples), static_cast<unsigned long long>(s.zupt_accepted),
              static_cast<unsigned long long>(s.zupt_rejected));
  std::printf("model: %s (NIS mean %.3f, band %.3f..%.3f; %.2f %% gated)%s%s\n", filter::to_string(m.fit), m.nis_mean,
              m.nis_low, m.nis_high, 100.0 * m.rejected_fraction, *m.reason ? ": " : "", m.reason);
  return 0;
}
