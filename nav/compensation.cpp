#include "nav/compensation.hpp"

#include <cmath>

#include "rotation/kinematics.hpp"

namespace rins::nav {

IntervalMotion interval_motion(const rotation::EncoderRates& enc, const Eigen::Vector3d& w_ie_s) {
  IntervalMotion m;
  const double dt = enc.dt;
  // the inner angle θ_z at the points of the interval as offsets from its end, whose sin and cos
  // are evaluated once (rotation::sincos_offset)
  const rotation::SinCos z_end{std::sin(enc.at_end.theta_z), std::cos(enc.at_end.theta_z)};
  const double dz = -enc.mean_rate_z * dt;  // θ_z at the start of the interval minus θ_z at its end
  // gimbal rate in s depends on theta_z: evaluate the mean at the interval's middle
  m.w_mean = rotation::w_bs_s(rotation::sincos_offset(z_end, 0.5 * dz), enc.mean_rate_x, enc.mean_rate_z) + w_ie_s;
  m.w_start = rotation::w_bs_s(rotation::sincos_offset(z_end, dz), enc.cubic_rate_x_start, enc.cubic_rate_z_start) + w_ie_s;
  m.w_end = rotation::w_bs_s(z_end, enc.cubic_rate_x, enc.cubic_rate_z) + w_ie_s;

  // ∫ ω ωᵀ over the interval along the Hermite cubic of each gimbal angle (s ∈ [0, 1])
  constexpr double kX[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563, 0.8611363115940526};
  constexpr double kW[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461, 0.3478548451374538};
  const double dx = -enc.mean_rate_x * dt;  // θ_x at the start minus θ_x at the end
  const double rx0 = enc.cubic_rate_x_start, rx1 = enc.cubic_rate_x, rz0 = enc.cubic_rate_z_start, rz1 = enc.cubic_rate_z;
  m.ww_mean.setZero();
  for (int q = 0; q < 4; ++q) {
    const double s = 0.5 * (1.0 + kX[q]), s2 = s * s, s3 = s2 * s;
    const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h11 = s3 - s2;
    const double d00 = 6 * s2 - 6 * s, d10 = 3 * s2 - 4 * s + 1, d11 = 3 * s2 - 2 * s;
    // the cubic relative to its end value (h00 + h01 = 1, d00 + d01 = 0)
    const double z_q = h00 * dz + h10 * dt * rz0 + h11 * dt * rz1;
    const double rate_x = dt > 0.0 ? d00 * dx / dt + d10 * rx0 + d11 * rx1 : rx1;
    const double rate_z = dt > 0.0 ? d00 * dz / dt + d10 * rz0 + d11 * rz1 : rz1;
    const Eigen::Vector3d w = rotation::w_bs_s(rotation::sincos_offset(z_end, z_q), rate_x, rate_z) + w_ie_s;
    m.ww_mean.noalias() += (0.5 * kW[q]) * (w * w.transpose());
  }
  return m;
}

Eigen::Matrix3d mean_lever_arm_matrix(const IntervalMotion& m, double dt) {
  Eigen::Matrix3d K = m.ww_mean - m.ww_mean.trace() * Eigen::Matrix3d::Identity();
  if (dt > 0.0) K += rotation::skew((m.w_end - m.w_start) / dt);
  return K;
}

SensorCompensator::SensorCompensator(const models::ImuParameters& calibration) { set_calibration(calibration); }

CompensationTerms compensation_terms(const models::ImuParameters& c) {
  CompensationTerms t;
  t.C_s_a = models::installation_matrix(c.install);
  t.C_a_s = t.C_s_a.inverse();
  t.gyro_inv = (Eigen::Matrix3d::Identity() + c.gyro_scale_misalignment).inverse();
  t.accel_gain_inv = (Eigen::Vector3d::Ones() + c.accel_scale).cwiseInverse();
  t.lever_arm = c.lever_arm;
  return t;
}

void SensorCompensator::set_calibration(const models::ImuParameters& calibration) {
  cal_ = calibration;
  terms_ = compensation_terms(cal_);
}

double SensorCompensator::lever_arm_increment(int i, const IntervalMotion& m, double dt) const {
  // ∫ K(ω, ω̇) r dt = (ω_end − ω_start) × r + ∫ ω × (ω × r) dt   (docs/DESIGN.md §2.1, paper Eq 20)
  // with ∫ ω × (ω × r) dt = dt (W − tr(W) I) r, W the interval mean of ω ωᵀ
  const Eigen::Vector3d& r = cal_.lever_arm[static_cast<std::size_t>(i)];
  const Eigen::Vector3d dv = (m.w_end - m.w_start).cross(r) + dt * (m.ww_mean * r - m.ww_mean.trace() * r);
  return terms_.C_s_a.row(i).dot(dv);
}

void SensorCompensator::apply(double t, double dt, const Eigen::Vector3d& dtheta_raw,
                              const Eigen::Vector3d& dvel_raw, const IntervalMotion& motion,
                              CompensatedIncrement& out) const {
  out.t = t;
  out.dt = dt;
  out.dtheta.noalias() = terms_.gyro_inv * (dtheta_raw - cal_.gyro_bias * dt);
  // u_i·∫f_i dt = (ṽ_i − ∇_i dt) / (1 + k_i); an exact 1 when k_i = 0
  Eigen::Vector3d dv_a = (dvel_raw - cal_.accel_bias * dt).cwiseProduct(terms_.accel_gain_inv);
  for (int i = 0; i < 3; ++i) dv_a[i] -= lever_arm_increment(i, motion, dt);
  out.dvel.noalias() = terms_.C_a_s * dv_a;
}

}  // namespace rins::nav
