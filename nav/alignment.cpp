#include "nav/alignment.hpp"

#include "rotation/kinematics.hpp"

namespace rins::nav {

Eigen::Quaterniond perturb_attitude(const Eigen::Quaterniond& q_true, const Eigen::Vector3d& phi_n) {
  // C_computed = exp(−[φ]x) C_true ≈ (I − [φ]x) C_true
  return (rotation::rotvec_to_quat(-phi_n) * q_true).normalized();
}

Eigen::Vector3d attitude_error(const Eigen::Quaterniond& q_computed, const Eigen::Quaterniond& q_true) {
  return -rotation::quat_to_rotvec(q_computed * q_true.conjugate());
}

}  // namespace rins::nav

#include <algorithm>
#include <cmath>
#include <numbers>

namespace rins::nav {

namespace {
double wrap_pi(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }
}  // namespace

BaseAngles base_angles(const Eigen::Matrix3d& C) {
  // C = R_z(−h) R_x(p) R_y(r): body y in n is (cos p sin h, cos p cos h, sin p); the U row is
  // (−cos p sin r, sin p, cos p cos r)
  BaseAngles a;
  a.pitch_rad = std::asin(std::clamp(C(2, 1), -1.0, 1.0));
  a.heading_rad = std::atan2(C(0, 1), C(1, 1));
  if (a.heading_rad < 0.0) a.heading_rad += 2.0 * std::numbers::pi;
  a.roll_rad = std::atan2(-C(2, 0), C(2, 2));
  return a;
}

Eigen::Matrix3d base_angles_jacobian(const Eigen::Matrix3d& C) {
  // central differences of the closed-form angles: exact to O(h²) ≈ 1e-12 relative
  constexpr double h = 1e-6;
  const Eigen::Quaterniond q(C);
  Eigen::Matrix3d J;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d d = h * Eigen::Vector3d::Unit(k);
    const BaseAngles p = base_angles(perturb_attitude(q, d).toRotationMatrix());
    const BaseAngles m = base_angles(perturb_attitude(q, -d).toRotationMatrix());
    J(0, k) = wrap_pi(p.heading_rad - m.heading_rad) / (2 * h);
    J(1, k) = (p.pitch_rad - m.pitch_rad) / (2 * h);
    J(2, k) = wrap_pi(p.roll_rad - m.roll_rad) / (2 * h);
  }
  return J;
}

CoarseAlignment::CoarseAlignment(const models::ImuParameters& calibration, const models::ImuSample& first)
    : comp_(calibration),
      C_s_b0_(rotation::C_s_to_b(first.enc_x, first.enc_z)),
      t0_(first.t),
      t_last_(first.t),
      block_start_(first.t),
      enc_x_(first.enc_x),
      enc_z_(first.enc_z) {
  diff_.push(first.t, first.enc_x, first.enc_z, enc_);
}

void CoarseAlignment::push(const models::ImuSample& s) noexcept {
  const double dt = s.t - t_last_;
  diff_.push(s.t, s.enc_x, s.enc_z, enc_);
  // the Earth rate in s is not known yet; it changes the lever-arm terms by ~Ω ω r, far below µg
  motion_ = interval_motion(enc_, Eigen::Vector3d::Zero());
  comp_.apply(s.t, dt, s.dtheta, s.dvel, motion_, inc_);
  // ∫ f^b dt over the interval: b is Earth-fixed and s turns relative to it by the gimbal angles
  // only, so the increment goes to b with C_s^b at the middle of the interval's encoder angles
  // (the midpoint taken across a wrap at ±π). About that middle s turns by u ∈ [−ρ/2, ρ/2] and
  // the mean of R(u) is I + [ρ]×²/24 + O(ρ⁴), ρ ≈ dθ (its Earth-rate part is ~1e-7 of it): the
  // increment is divided by it to second order.
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  const double x_mid = enc_x_ + 0.5 * std::remainder(s.enc_x - enc_x_, kTwoPi);
  const double z_mid = enc_z_ + 0.5 * std::remainder(s.enc_z - enc_z_, kTwoPi);
  const Eigen::Vector3d& r = inc_.dtheta;
  const Eigen::Vector3d dv_b = rotation::C_s_to_b(x_mid, z_mid) * (inc_.dvel - r.cross(r.cross(inc_.dvel)) / 24.0);
  dv_b_ += dv_b;
  block_dv_ += dv_b;
  q_s_s0_ = (q_s_s0_ * rotation::rotvec_to_quat(inc_.dtheta)).normalized();
  t_last_ = s.t;
  enc_x_ = s.enc_x;
  enc_z_ = s.enc_z;
  if (t_last_ - block_start_ >= 1.0) {
    const Eigen::Vector3d m = block_dv_ / (t_last_ - block_start_);
    block_min_ = block_min_.cwiseMin(m);
    block_max_ = block_max_.cwiseMax(m);
    ++blocks_;
    block_dv_.setZero();
    block_start_ = t_last_;
  }
}

Eigen::Vector3d CoarseAlignment::specific_force_b() const {
  const double T = duration_s();
  return T > 0.0 ? Eigen::Vector3d(dv_b_ / T) : Eigen::Vector3d::Zero();
}

Eigen::Vector3d CoarseAlignment::earth_rate_b() const {
  const double T = duration_s();
  if (!(T > 0.0)) return Eigen::Vector3d::Zero();
  // C_{b(t)}^{b(t0)} = C_s^b(t0) C_{s(t)}^{s(t0)} C_b^s(t) = exp([ω_ie^b T]×)
  const Eigen::Matrix3d C = C_s_b0_ * q_s_s0_.toRotationMatrix() * rotation::C_s_to_b(enc_x_, enc_z_).transpose();
  return rotation::quat_to_rotvec(Eigen::Quaterniond(C).normalized()) / T;
}

double CoarseAlignment::max_block_deviation_m_s2() const {
  if (blocks_ < 2) return 0.0;
  const Eigen::Vector3d m = specific_force_b();
  return (block_max_ - m).cwiseMax(m - block_min_).norm();
}

Eigen::Matrix3d CoarseAlignment::C_b_n(double lat_rad, double height_m) const {
  const auto triad = [](const Eigen::Vector3d& f, const Eigen::Vector3d& w) {
    const Eigen::Vector3d up = f.normalized();
    const Eigen::Vector3d east = w.cross(up).normalized();
    const Eigen::Vector3d north = up.cross(east);
    Eigen::Matrix3d T;
    T << east, north, up;
    return T;
  };
  const Eigen::Vector3d f_n = -models::earth::gravity_n(lat_rad, height_m);
  const Eigen::Vector3d w_n = models::earth::w_ie_n(lat_rad);
  // C_b^n T_b = T_n: columns of T are the triad's axes in each frame
  return triad(f_n, w_n) * triad(specific_force_b(), earth_rate_b()).transpose();
}

Eigen::Vector3d coarse_alignment_sigma(double T, double lat, double accel_bias_sigma, double gyro_bias_sigma,
                                       double vrw, double arw) {
  const double g = models::earth::gravity_n(lat, 0.0).norm();
  const double w_h = models::earth::rate() * std::cos(lat);
  const double tilt = std::hypot(accel_bias_sigma / g, vrw / (g * std::sqrt(T)));
  const double heading =
      std::sqrt(std::pow(gyro_bias_sigma / w_h, 2) + std::pow(arw / (w_h * std::sqrt(T)), 2) +
                std::pow(tilt * std::tan(lat), 2));
  return {tilt, tilt, heading};
}

}  // namespace rins::nav
