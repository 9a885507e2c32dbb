#include "models/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "rotation/encoder.hpp"
#include "rotation/kinematics.hpp"

namespace rins::models {


namespace {

// 5-point Gauss–Legendre nodes and weights on [-1, 1]
constexpr double kGLx[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                            0.9061798459386640};
constexpr double kGLw[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                            0.4786286704993665, 0.2369268850561891};

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("simulator: " + what);
}

bool finite_nonneg(double v) { return std::isfinite(v) && v >= 0.0; }

// The drift's generator: its seed mixed with a stream constant, so that equal values of
// SimulatorConfig::seed and TruthDrift::seed still give unrelated sequences.
std::mt19937_64 drift_engine(std::uint64_t seed) {
  std::seed_seq q{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32), 0x64726966u};
  return std::mt19937_64(q);
}

}  // namespace

// Checked before anything is built from the configuration.
const SimulatorConfig& Simulator::validated(const SimulatorConfig& cfg) {
  require(std::isfinite(cfg.rate_hz) && cfg.rate_hz > 0.0, "rate_hz must be > 0");
  require(std::isfinite(cfg.duration_s) && cfg.duration_s > 0.0, "duration_s must be > 0");
  // the sample count must fit its integer (a float-to-integer cast beyond the range is undefined)
  require(cfg.duration_s * cfg.rate_hz <= kMaxSamples,
          "duration_s * rate_hz = " + std::to_string(cfg.duration_s * cfg.rate_hz) + " samples; at most " +
              std::to_string(kMaxSamples) + " are supported");
  return cfg;
}

Simulator::Simulator(const SimulatorConfig& cfg)
    : cfg_(validated(cfg)),
      profile_(cfg.scheme, cfg.duration_s + 10.0 / cfg.rate_hz),
      rng_(cfg.seed),
      drift_rng_(drift_engine(cfg.drift.seed)) {
  require(std::abs(cfg.site.position.lat_rad) < 0.5 * std::numbers::pi - 1e-6,
          "latitude must be inside (-90°, 90°)");
  require(cfg.quadrature_pieces >= 1, "quadrature_pieces must be >= 1");
  const ImuNoise& n = cfg.noise;
  require(finite_nonneg(n.gyro_arw) && finite_nonneg(n.gyro_bias_instability) &&
              finite_nonneg(n.gyro_rate_random_walk) && finite_nonneg(n.accel_vrw) &&
              finite_nonneg(n.accel_bias_instability) && finite_nonneg(n.accel_random_walk) &&
              finite_nonneg(n.encoder_resolution_rad),
          "noise densities must be finite and >= 0");
  require(n.gyro_bias_corr_time_s > 0.0 && n.accel_bias_corr_time_s > 0.0,
          "bias correlation times must be > 0");
  const TruthDrift& d = cfg.drift;
  require(finite_nonneg(d.beta_ax_rw) && finite_nonneg(d.beta_ay_rw) && finite_nonneg(d.lever_y_rw[0]) &&
              finite_nonneg(d.lever_y_rw[1]) && finite_nonneg(d.lever_z_rw[0]) && finite_nonneg(d.lever_z_rw[1]),
          "drift densities must be finite and >= 0");

  dt_ = 1.0 / cfg.rate_hz;
  n_samples_ = static_cast<std::size_t>(std::floor(cfg.duration_s * cfg.rate_hz + 1e-9));
  C_b_n_ = C_b_to_n(cfg.site);
  params_ = cfg.truth;
  C_s_a_ = installation_matrix(params_.install);
  gyro_gain_ = Eigen::Matrix3d::Identity() + cfg.truth.gyro_scale_misalignment;
  g_n_ = earth::gravity_n(cfg.site.position.lat_rad, cfg.site.position.height_m);
  w_ie_n_ = earth::w_ie_n(cfg.site.position.lat_rad);

  // Gauss–Markov states start in their stationary distribution
  for (int i = 0; i < 3; ++i) {
    gyro_gm_[i] = n.gyro_bias_instability * normal_(rng_);
    accel_gm_[i] = n.accel_bias_instability * normal_(rng_);
  }

  const Kinematics k0 = kinematics(0.0);
  initial_sample_.t = 0.0;
  initial_sample_.enc_x = quantize(k0.gimbal.theta_x);
  initial_sample_.enc_z = quantize(k0.gimbal.theta_z);
  initial_truth_.t = 0.0;
  initial_truth_.q_s_n = Eigen::Quaterniond(k0.C_s_n).normalized();
  initial_truth_.v_n = k0.v_n;
  initial_truth_.position = cfg.site.position;
  initial_truth_.gimbal = k0.gimbal;
  initial_truth_.gyro_bias_s = cfg.truth.gyro_bias + gyro_gm_;
  initial_truth_.accel_bias_s = cfg.truth.accel_bias + accel_gm_;
  fill_parameters(initial_truth_);
}

void Simulator::step_drift() {
  const TruthDrift& d = cfg_.drift;
  const double s = std::sqrt(dt_);
  // six draws per sample whatever the densities, so that each parameter's path depends on the
  // seed and its own density only
  params_.install.beta_ax += d.beta_ax_rw * s * drift_normal_(drift_rng_);
  params_.install.beta_ay += d.beta_ay_rw * s * drift_normal_(drift_rng_);
  params_.lever_arm[1].y() += d.lever_y_rw[0] * s * drift_normal_(drift_rng_);
  params_.lever_arm[1].z() += d.lever_y_rw[1] * s * drift_normal_(drift_rng_);
  params_.lever_arm[2].y() += d.lever_z_rw[0] * s * drift_normal_(drift_rng_);
  params_.lever_arm[2].z() += d.lever_z_rw[1] * s * drift_normal_(drift_rng_);
  C_s_a_ = installation_matrix(params_.install);
}

void Simulator::fill_parameters(TruthState& truth) const {
  truth.install = params_.install;
  truth.lever_arm = params_.lever_arm;
}

double Simulator::quantize(double angle) const {
  const double q = cfg_.noise.encoder_resolution_rad;
  const double a = q > 0.0 ? q * std::round(angle / q) : angle;
  return rotation::wrap_pi(a);
}

// Smooth speed profile of the bump: 0 → 1 → 0 with raised-cosine ramps.
namespace {
struct BumpShape {
  double s, ds, dds, integral;  // value, first and second derivative, integral from start
};
BumpShape bump_shape(const BaseMotion& b, double t) {
  BumpShape r{0, 0, 0, 0};
  if (!b.active()) return r;
  const double tau = t - b.start_s;
  const double R = std::min(b.ramp_s, 0.5 * b.duration_s);
  const double T = b.duration_s;
  const double pi = std::numbers::pi;
  if (tau <= 0.0) return r;
  auto ramp_int = [&](double x) { return 0.5 * x - 0.5 * R / pi * std::sin(pi * x / R); };
  if (tau >= T) {
    r.integral = T - R;  // two ramps each contribute R/2 less than full speed
    return r;
  }
  if (tau < R) {
    r.s = 0.5 * (1.0 - std::cos(pi * tau / R));
    r.ds = 0.5 * pi / R * std::sin(pi * tau / R);
    r.dds = 0.5 * (pi / R) * (pi / R) * std::cos(pi * tau / R);
    r.integral = ramp_int(tau);
  } else if (tau < T - R) {
    r.s = 1.0;
    r.integral = 0.5 * R + (tau - R);
  } else {
    const double u = T - tau;
    r.s = 0.5 * (1.0 - std::cos(pi * u / R));
    r.ds = -0.5 * pi / R * std::sin(pi * u / R);
    r.dds = 0.5 * (pi / R) * (pi / R) * std::cos(pi * u / R);
    r.integral = (T - R) - ramp_int(u);
  }
  return r;
}
}  // namespace

Eigen::Vector3d Simulator::displacement_n(double t) const {
  const BaseMotion& b = cfg_.bump;
  return b.speed_m_s * bump_shape(b, t).integral * b.direction_n.normalized();
}

Simulator::Kinematics Simulator::kinematics(double t) const {
  Kinematics k;
  k.gimbal = profile_.at(t);
  const Eigen::Matrix3d C_s_b = rotation::C_s_to_b(k.gimbal.theta_x, k.gimbal.theta_z);
  k.C_s_n = C_b_n_ * C_s_b;
  const Eigen::Matrix3d C_n_s = k.C_s_n.transpose();
  const Eigen::Vector3d w_bs_s = rotation::w_bs_s(k.gimbal);
  const Eigen::Vector3d w_ie_s = C_n_s * w_ie_n_;
  k.w_is_s = w_ie_s + w_bs_s;
  // d/dt (C_n^s w_ie^n) = −w_ns^s × (C_n^s w_ie^n); the base does not turn, so w_ns = w_bs
  k.dw_is_s = -w_bs_s.cross(w_ie_s) + rotation::dw_bs_s(k.gimbal);
  const BaseMotion& b = cfg_.bump;
  const BumpShape sh = bump_shape(b, t);
  const Eigen::Vector3d dir = b.direction_n.normalized();
  k.v_n = b.speed_m_s * sh.s * dir;
  k.a_n = b.speed_m_s * sh.ds * dir;
  // f^n = dv/dt + (2 w_ie + w_en) × v − g (the mechanization equation solved for f); the
  // few centimetres of displacement change gravity and w_en by far less than sensor noise.
  const Eigen::Vector3d w_en = earth::w_en_n(cfg_.site.position.lat_rad, cfg_.site.position.height_m, k.v_n);
  const Eigen::Vector3d f_n = k.a_n + (2.0 * w_ie_n_ + w_en).cross(k.v_n) - g_n_;
  k.f_O_s = C_n_s * f_n;
  return k;
}

void Simulator::integrate(double t0, double t1, Eigen::Vector3d& dtheta, Eigen::Vector3d& dvel) const {
  dtheta.setZero();
  dvel.setZero();
  // split (t0, t1] at every discontinuity of the rotation profile and of the bump, and along the
  // exponential tails of a servo lag (Profile::next_cut)
  std::vector<double> cuts{t0};
  for (double tb = profile_.next_cut(t0); tb < t1; tb = profile_.next_cut(tb))
    cuts.push_back(tb);
  if (cfg_.bump.active()) {
    const BaseMotion& b = cfg_.bump;
    const double R = std::min(b.ramp_s, 0.5 * b.duration_s);
    for (double tb : {b.start_s, b.start_s + R, b.start_s + b.duration_s - R, b.start_s + b.duration_s})
      if (tb > t0 && tb < t1) cuts.push_back(tb);
    std::sort(cuts.begin(), cuts.end());
  }
  cuts.push_back(t1);
  const int pieces = cfg_.quadrature_pieces;
  for (std::size_t c = 0; c + 1 < cuts.size(); ++c) {
    const double h = (cuts[c + 1] - cuts[c]) / pieces;
    if (h <= 0.0) continue;
    for (int p = 0; p < pieces; ++p) {
      const double a = cuts[c] + p * h;
      for (int q = 0; q < 5; ++q) {
        const double t = a + 0.5 * h * (1.0 + kGLx[q]);
        const double w = 0.5 * h * kGLw[q];
        const Kinematics k = kinematics(t);
        dtheta += w * (gyro_gain_ * k.w_is_s);
        for (int i = 0; i < 3; ++i)
          dvel[i] += w * accelerometer_output(params_, C_s_a_, i, k.f_O_s, k.w_is_s, k.dw_is_s);
      }
    }
  }
}

bool Simulator::next(ImuSample& sample, TruthState& truth) {
  if (k_ >= n_samples_) return false;
  ++k_;
  const double t1 = static_cast<double>(k_) * dt_;
  const double t0 = t1 - dt_;
  const ImuNoise& n = cfg_.noise;

  // bias processes: held over the interval, propagated exactly between intervals
  if (k_ > 1) {
    const double ag = std::exp(-dt_ / n.gyro_bias_corr_time_s);
    const double aa = std::exp(-dt_ / n.accel_bias_corr_time_s);
    for (int i = 0; i < 3; ++i) {
      gyro_gm_[i] = ag * gyro_gm_[i] + n.gyro_bias_instability * std::sqrt(1.0 - ag * ag) * normal_(rng_);
      accel_gm_[i] = aa * accel_gm_[i] + n.accel_bias_instability * std::sqrt(1.0 - aa * aa) * normal_(rng_);
      gyro_rw_[i] += n.gyro_rate_random_walk * std::sqrt(dt_) * normal_(rng_);
      accel_rw_[i] += n.accel_random_walk * std::sqrt(dt_) * normal_(rng_);
    }
    if (cfg_.drift.active()) step_drift();
  }
  const Eigen::Vector3d eps = cfg_.truth.gyro_bias + gyro_gm_ + gyro_rw_;
  const Eigen::Vector3d nab = cfg_.truth.accel_bias + accel_gm_ + accel_rw_;

  Eigen::Vector3d dth, dv;
  integrate(t0, t1, dth, dv);
  sample.t = t1;
  for (int i = 0; i < 3; ++i) {
    sample.dtheta[i] = dth[i] + eps[i] * dt_ + n.gyro_arw * std::sqrt(dt_) * normal_(rng_);
    sample.dvel[i] = dv[i] + nab[i] * dt_ + n.accel_vrw * std::sqrt(dt_) * normal_(rng_);
  }
  const Kinematics k = kinematics(t1);
  sample.enc_x = quantize(k.gimbal.theta_x);
  sample.enc_z = quantize(k.gimbal.theta_z);

  truth.t = t1;
  truth.q_s_n = Eigen::Quaterniond(k.C_s_n).normalized();
  truth.v_n = k.v_n;
  const Eigen::Vector3d d = displacement_n(t1);
  truth.position = offset_position(cfg_.site.position, d);
  truth.gimbal = k.gimbal;
  truth.gyro_bias_s = eps;
  truth.accel_bias_s = nab;
  fill_parameters(truth);
  return true;
}

}  // namespace rins::models
