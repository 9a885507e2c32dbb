#include "rotation/kinematics.hpp"

#include <cmath>

namespace rins::rotation {

Eigen::Matrix3d rot_x(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d m;
  m << 1, 0, 0, 0, c, -s, 0, s, c;
  return m;
}
Eigen::Matrix3d rot_y(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d m;
  m << c, 0, s, 0, 1, 0, -s, 0, c;
  return m;
}
Eigen::Matrix3d rot_z(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d m;
  m << c, -s, 0, s, c, 0, 0, 0, 1;
  return m;
}

Eigen::Matrix3d C_s_to_b(double theta_x, double theta_z) { return rot_x(theta_x) * rot_z(theta_z); }

// C_s^b = Rx Rz  =>  [w_bs^s]x = C_b^s dC_s^b/dt = Rz^T [e_x]x Rz rate_x + [e_z]x rate_z
Eigen::Vector3d w_bs_s(const GimbalState& g) {
  return w_bs_s(SinCos{std::sin(g.theta_z), std::cos(g.theta_z)}, g.rate_x, g.rate_z);
}

Eigen::Vector3d dw_bs_s(const GimbalState& g) {
  const double c = std::cos(g.theta_z), s = std::sin(g.theta_z);
  return Eigen::Vector3d(c * g.accel_x - s * g.rate_x * g.rate_z,
                         -s * g.accel_x - c * g.rate_x * g.rate_z,
                         g.accel_z);
}

Eigen::Matrix3d rotvec_to_matrix(const Eigen::Vector3d& phi) {
  return rotvec_to_quat(phi).toRotationMatrix();
}

Eigen::Quaterniond rotvec_to_quat(const Eigen::Vector3d& phi) {
  const double a2 = phi.squaredNorm();
  if (a2 < 0.01) {
    // x = a/2 < 0.05: cos x and sin(x)/x through x^8; the first terms left out, x^10/10! and
    // x^10/11!, are below 3e-20
    const double x2 = 0.25 * a2;
    const double c = 1.0 + x2 * (-1.0 / 2.0 + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40320.0))));
    const double sinc = 1.0 + x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362880.0))));
    const Eigen::Vector3d v = (0.5 * sinc) * phi;
    return Eigen::Quaterniond(c, v.x(), v.y(), v.z());
  }
  const double a = std::sqrt(a2);
  const Eigen::Vector3d v = std::sin(0.5 * a) / a * phi;
  return Eigen::Quaterniond(std::cos(0.5 * a), v.x(), v.y(), v.z());
}

SinCos sincos_offset(const SinCos& a, double d) {
  double sd, cd;
  if (std::abs(d) < 0.1) {
    // through d^9 and d^10; the first terms left out, d^11/11! and d^12/12!, are below 3e-19
    const double d2 = d * d;
    sd = d * (1.0 + d2 * (-1.0 / 6.0 + d2 * (1.0 / 120.0 + d2 * (-1.0 / 5040.0 + d2 * (1.0 / 362880.0)))));
    cd = 1.0 + d2 * (-1.0 / 2.0 + d2 * (1.0 / 24.0 + d2 * (-1.0 / 720.0 + d2 * (1.0 / 40320.0 + d2 * (-1.0 / 3628800.0)))));
  } else {
    sd = std::sin(d);
    cd = std::cos(d);
  }
  return {a.s * cd + a.c * sd, a.c * cd - a.s * sd};
}

Eigen::Vector3d quat_to_rotvec(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.w() < 0.0 ? Eigen::Quaterniond(-q_in.coeffs()) : q_in;
  const double vn = q.vec().norm();
  if (vn < 1e-12) return 2.0 * q.vec() / q.w();
  const double angle = 2.0 * std::atan2(vn, q.w());
  return angle / vn * q.vec();
}

}  // namespace rins::rotation
