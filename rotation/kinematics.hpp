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

/// sin and cos of an angle.
struct SinCos {
  double s = 0.0, c = 1.0;
};
/// sin and cos of (a + delta) from those of a: the angle-sum formula with Taylor series of sin
/// and cos of delta, truncated below double precision, for |delta| < 0.1 rad (libm beyond). For
/// the angles of an interval about one whose sin and cos are known.
SinCos sincos_offset(const SinCos& a, double delta);
/// w_bs_s for gimbal rates rate_x, rate_z at an inner angle theta_z given by its sin and cos.
inline Eigen::Vector3d w_bs_s(const SinCos& theta_z, double rate_x, double rate_z) {
  return Eigen::Vector3d(theta_z.c * rate_x, -theta_z.s * rate_x, rate_z);
}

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
/// Unit quaternion of a rotation vector, exact for any angle (Taylor series of the half-angle's
/// sin and cos, truncated below double precision, for angles below 0.1 rad).
Eigen::Quaterniond rotvec_to_quat(const Eigen::Vector3d& phi);
/// Rotation vector of a unit quaternion (angle in [0, pi]).
Eigen::Vector3d quat_to_rotvec(const Eigen::Quaterniond& q);

}  // namespace rins::rotation
