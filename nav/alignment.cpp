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
