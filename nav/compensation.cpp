#include "nav/compensation.hpp"

#include "rotation/kinematics.hpp"

namespace rins::nav {

IntervalMotion interval_motion(const rotation::EncoderRates& enc, const Eigen::Vector3d& w_ie_s) {
  IntervalMotion m;
  // gimbal rate in s depends on theta_z: evaluate the mean at the interval's middle
  rotation::GimbalState g;
  g.theta_z = enc.at_end.theta_z - 0.5 * enc.mean_rate_z * enc.dt;
  g.rate_x = enc.mean_rate_x;
  g.rate_z = enc.mean_rate_z;
  m.w_mean = rotation::w_bs_s(g) + w_ie_s;
  g.theta_z = enc.at_end.theta_z - enc.mean_rate_z * enc.dt;
  g.rate_x = enc.rate_x_start;
  g.rate_z = enc.rate_z_start;
  m.w_start = rotation::w_bs_s(g) + w_ie_s;
  m.w_end = rotation::w_bs_s(enc.at_end) + w_ie_s;
  return m;
}

SensorCompensator::SensorCompensator(const models::ImuParameters& calibration) { set_calibration(calibration); }

void SensorCompensator::set_calibration(const models::ImuParameters& calibration) {
  cal_ = calibration;
  C_s_a_ = models::installation_matrix(cal_.install);
  C_a_s_ = C_s_a_.inverse();
  gyro_inv_ = (Eigen::Matrix3d::Identity() + cal_.gyro_scale_misalignment).inverse();
}

double SensorCompensator::lever_arm_increment(int i, const IntervalMotion& m, double dt) const {
  // ∫ K(ω, ω̇) r dt = (ω_end − ω_start) × r + dt ω̄ × (ω̄ × r)   (docs/DESIGN.md §2.1, paper Eq 20)
  const Eigen::Vector3d& r = cal_.lever_arm[static_cast<std::size_t>(i)];
  const Eigen::Vector3d dv = (m.w_end - m.w_start).cross(r) + dt * m.w_mean.cross(m.w_mean.cross(r));
  return C_s_a_.row(i).dot(dv);
}

void SensorCompensator::apply(double t, double dt, const Eigen::Vector3d& dtheta_raw,
                              const Eigen::Vector3d& dvel_raw, const IntervalMotion& motion,
                              CompensatedIncrement& out) const {
  out.t = t;
  out.dt = dt;
  out.dtheta.noalias() = gyro_inv_ * (dtheta_raw - cal_.gyro_bias * dt);
  Eigen::Vector3d dv_a = dvel_raw - cal_.accel_bias * dt;
  for (int i = 0; i < 3; ++i) dv_a[i] -= lever_arm_increment(i, motion, dt);
  out.dvel.noalias() = C_a_s_ * dv_a;
}

}  // namespace rins::nav
