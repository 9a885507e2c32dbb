#pragma once
// Gimbal kinematics (docs/DESIGN.md §1): C_s^b = R_x(theta_x) R_z(theta_z), active rotations.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotation/scheme.hpp"

namespace rins::rotation {

/// Active rotation about x / y / z by angle (rad).
Eigen::Matrix3d rot_x(double angle);
Eigen::Matrix3d rot_y(double angle);
Eigen::Matrix3d rot_z(double angle);

/// Direction cosine matrix from the sensor frame s to the body frame b.
Eigen::Matrix3d C_s_to_b(double theta_x, double theta_z);

/// Angular velocity of s relative to b, in s (rad/s), from the gimbal angles and rates.
Eigen::Vector3d w_bs_s(const GimbalState& g);

/// Time derivative of w_bs_s (rad/s^2); the derivative is the same seen from b or s.
Eigen::Vector3d dw_bs_s(const GimbalState& g);

/// Skew-symmetric matrix [v]x with [v]x u = v x u.
inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// Rotation matrix of a rotation vector (Rodrigues).
Eigen::Matrix3d rotvec_to_matrix(const Eigen::Vector3d& phi);
/// Unit quaternion of a rotation vector, exact for any angle.
Eigen::Quaterniond rotvec_to_quat(const Eigen::Vector3d& phi);
/// Rotation vector of a unit quaternion (angle in [0, pi]).
Eigen::Vector3d quat_to_rotvec(const Eigen::Quaterniond& q);

}  // namespace rins::rotation
