#include "nav/gap_bridge.hpp"

#include <Eigen/Geometry>
#include <stdexcept>

#include "rotation/encoder.hpp"
#include "rotation/kinematics.hpp"

namespace rins::nav {
namespace {

/// Rotation vector of s(b) relative to s(a), in s(a), from the encoder angles of two samples.
Eigen::Vector3d encoder_rotation(const models::ImuSample& a, const models::ImuSample& b) {
  const Eigen::Matrix3d R = rotation::C_s_to_b(a.enc_x, a.enc_z).transpose() * rotation::C_s_to_b(b.enc_x, b.enc_z);
  return rotation::quat_to_rotvec(Eigen::Quaterniond(R));
}

}  // namespace

std::vector<models::ImuSample> bridge_gap(const models::ImuSample* before_prev, const models::ImuSample& before,
                                          const models::ImuSample& after, std::uint32_t missing) {
  if (missing == 0 || !(after.t > before.t)) throw std::invalid_argument("bridge_gap: needs t_b > t_a and k >= 1");
  const double k = missing;
  const double span = after.t - before.t;
  const double h = span / (k + 1.0);
  const Eigen::Vector3d w_b = after.dtheta / h, f_b = after.dvel / h;
  // t0's increments are not a measurement: the rates after the gap stand for both ends then
  const Eigen::Vector3d w_a = before_prev ? Eigen::Vector3d(before.dtheta / h) : w_b;
  const Eigen::Vector3d f_a = before_prev ? Eigen::Vector3d(before.dvel / h) : f_b;
  const Eigen::Vector3d w_other = before_prev ? Eigen::Vector3d(w_a - encoder_rotation(*before_prev, before) / h)
                                              : Eigen::Vector3d::Zero();
  const double d_enc_x = rotation::wrap_pi(after.enc_x - before.enc_x);
  const double d_enc_z = rotation::wrap_pi(after.enc_z - before.enc_z);

  std::vector<models::ImuSample> out(missing);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::uint32_t i = 1; i <= missing; ++i) {
    const double u = i / (k + 1.0);
    models::ImuSample& s = out[i - 1];
    s.t = before.t + i * h;
    s.dtheta = h * (w_a + u * (w_b - w_a));
    s.dvel = h * (f_a + u * (f_b - f_a));
    s.enc_x = before.enc_x + u * d_enc_x;
    s.enc_z = before.enc_z + u * d_enc_z;
    sum += s.dtheta;
  }
  const Eigen::Vector3d total = encoder_rotation(before, after) + w_other * span;  // over [t_a, t_b]
  const Eigen::Vector3d shift = (total - after.dtheta - sum) / k;
  for (auto& s : out) s.dtheta += shift;
  return out;
}

}  // namespace rins::nav
