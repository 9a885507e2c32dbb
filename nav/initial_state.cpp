#include "nav/initial_state.hpp"

#include <Eigen/Geometry>

#include "nav/alignment.hpp"
#include "rotation/kinematics.hpp"

namespace rins::nav {

NavState initial_nav_state(const models::Site& site, const models::ImuSample& first, const InitialErrors& e) {
  const Eigen::Matrix3d C_s_n = models::C_b_to_n(site) * rotation::C_s_to_b(first.enc_x, first.enc_z);
  NavState s;
  s.t = first.t;
  s.q_s_n = perturb_attitude(Eigen::Quaterniond(C_s_n).normalized(), e.attitude_error_rad);
  s.v_n = e.velocity_error_m_s;
  s.position = models::offset_position(site.position, e.position_error_m);
  return s;
}

}  // namespace rins::nav
