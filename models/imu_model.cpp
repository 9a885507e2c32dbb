#include "models/imu_model.hpp"

#include "rotation/kinematics.hpp"

namespace rins::models {

Eigen::Matrix3d installation_matrix(const InstallationAngles& a) {
  Eigen::Matrix3d m;
  m << 1.0, -a.alpha_ax, a.beta_ax,
       a.alpha_ay, 1.0, -a.beta_ay,
       a.delta_azy, a.delta_azx, 1.0;
  return m;
}

Eigen::Matrix3d lever_arm_matrix(const Eigen::Vector3d& w, const Eigen::Vector3d& dw) {
  const Eigen::Matrix3d W = rotation::skew(w);
  return rotation::skew(dw) + W * W;
}

double accelerometer_output(const ImuParameters& p, const Eigen::Matrix3d& C_s_to_a, int i,
                            const Eigen::Vector3d& f_O_s, const Eigen::Vector3d& w,
                            const Eigen::Vector3d& dw) {
  const Eigen::Vector3d& r = p.lever_arm[static_cast<std::size_t>(i)];
  const Eigen::Vector3d f_i = f_O_s + dw.cross(r) + w.cross(w.cross(r));
  return (1.0 + p.accel_scale[i]) * C_s_to_a.row(i).dot(f_i);
}

}  // namespace rins::models
