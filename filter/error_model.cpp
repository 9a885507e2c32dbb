#include "filter/error_model.hpp"

#include <cmath>

#include "models/imu_model.hpp"
#include "rotation/kinematics.hpp"

namespace rins::filter {

using L = DefaultLayout;
using rotation::skew;

CompensationTerms compensation_terms(const models::ImuParameters& c) {
  CompensationTerms t;
  t.C_s_a = models::installation_matrix(c.install);
  t.C_a_s = t.C_s_a.inverse();
  t.gyro_inv = (Eigen::Matrix3d::Identity() + c.gyro_scale_misalignment).inverse();
  t.lever_arm = c.lever_arm;
  return t;
}

void RotatingBlocks::set_zero() {
  C_gyro.setZero();
  C_accel.setZero();
  f_n_cross.setZero();
  dbeta.setZero();
  lever_y.setZero();
  lever_z.setZero();
}

void RotatingBlocks::accumulate(const ErrorModelPoint& p, double dt) {
  static const CompensationTerms kIdeal;
  const CompensationTerms& c = p.compensation ? *p.compensation : kIdeal;
  const Eigen::Matrix3d& Cp = p.C_s_n;
  const Eigen::Matrix3d CA = Cp * c.C_a_s;  // an accelerometer error δy_i enters δv̇ as C Ĉ_a_s e_i δy_i
  C_gyro.noalias() += dt * (Cp * c.gyro_inv);
  C_accel.noalias() += dt * CA;
  f_n_cross.noalias() += dt * skew(Cp * p.f_s);
  const Eigen::Matrix3d K = p.K ? *p.K : models::lever_arm_matrix(p.w_is_s, p.dw_is_s);
  // ∂y_x/∂β_ax = +(f + K r_x)_z, ∂y_y/∂β_ay = −(f + K r_y)_z (paper Eq 8 rows at each accelerometer's point)
  const double fz_x = p.f_s.z() + K.row(2).dot(c.lever_arm[0]);
  const double fz_y = p.f_s.z() + K.row(2).dot(c.lever_arm[1]);
  dbeta.col(0).noalias() += (dt * fz_x) * CA.col(0);
  dbeta.col(1).noalias() -= (dt * fz_y) * CA.col(1);
  // ∂y_i/∂r_i = û_i K: only the (y, z) components of r_y and r_z are states
  const Eigen::RowVector3d uK_y = c.C_s_a.row(1) * K, uK_z = c.C_s_a.row(2) * K;
  lever_y.noalias() += dt * CA.col(1) * uK_y.tail<2>();
  lever_z.noalias() += dt * CA.col(2) * uK_z.tail<2>();
}

SlowBlocks slow_blocks(const models::earth::Local& e, const Eigen::Vector3d& v, double k1, double k2) {
  const double lat = e.lat_rad, h = e.height_m;
  const double W = models::earth::rate();
  const double sl = std::sin(lat), cl = std::cos(lat), tl = sl / cl;
  const double rm = e.rm + h, rn = e.rn + h;
  const double vE = v.x(), vN = v.y(), vU = v.z();
  const Eigen::Vector3d w_ie = e.w_ie_n;
  const Eigen::Vector3d w_en(-vN / rm, vE / rn, vE * tl / rn);

  // ∂ω_en/∂v
  Eigen::Matrix3d M_v = Eigen::Matrix3d::Zero();
  M_v(0, 1) = -1.0 / rm;
  M_v(1, 0) = 1.0 / rn;
  M_v(2, 0) = tl / rn;
  // ∂ω_ie/∂p and ∂ω_en/∂p for δp = (δE, δN, δU) in metres: δlat = δN / rm, δh = δU
  Eigen::Matrix3d Mie_p = Eigen::Matrix3d::Zero(), Men_p = Eigen::Matrix3d::Zero();
  Mie_p.col(1) = Eigen::Vector3d(0.0, -W * sl, W * cl) / rm;
  Men_p.col(1) = Eigen::Vector3d(vN * e.drm_dlat / (rm * rm), -vE * e.drn_dlat / (rn * rn),
                                 vE * (1.0 / (cl * cl * rn) - tl * e.drn_dlat / (rn * rn))) / rm;
  Men_p.col(2) = Eigen::Vector3d(vN / (rm * rm), -vE / (rn * rn), -vE * tl / (rn * rn));
  Eigen::Matrix3d G_p = Eigen::Matrix3d::Zero();
  G_p.col(1) = e.dg_dlat / rm;
  G_p.col(2) = e.dg_dh;

  SlowBlocks s;
  s.att_att = -skew(w_ie + w_en);
  s.att_vel = M_v;
  s.att_pos = Mie_p + Men_p;
  s.vel_vel = -skew(2.0 * w_ie + w_en) + skew(v) * M_v;
  s.vel_pos = skew(v) * (2.0 * Mie_p + Men_p) + G_p;
  // (3): δp_E = δλ (R_N + h) cos L, δp_N = δL (R_M + h), δp_U = δh, differentiated along the motion
  s.pos_vel.setIdentity();
  s.pos_pos.setZero();
  s.pos_pos(0, 0) = -vN * tl / rm + vU / rn + vN * e.drn_dlat / (rm * rn);
  s.pos_pos(0, 1) = vE * tl / rm - vE * e.drn_dlat / (rm * rn);
  s.pos_pos(0, 2) = -vE / rn;
  s.pos_pos(1, 1) = vU / rm;
  s.pos_pos(1, 2) = -vN / rm;
  // vertical damping loop of the navigation on a reference height (nav/strapdown.cpp)
  s.pos_pos(2, 2) -= k1;
  s.vel_pos(2, 2) -= k2;
  return s;
}

void assemble(const SlowBlocks& s, const RotatingBlocks& r, double dt, NavRows& A) {
  A.setZero();
  blk<L::att, L::att>(A) = s.att_att * dt;
  blk<L::att, L::vel>(A) = s.att_vel * dt;
  blk<L::att, L::pos>(A) = s.att_pos * dt;
  blk<L::att, L::gyro_bias>(A) = -r.C_gyro;
  blk<L::vel, L::att>(A) = r.f_n_cross;
  blk<L::vel, L::vel>(A) = s.vel_vel * dt;
  blk<L::vel, L::pos>(A) = s.vel_pos * dt;
  blk<L::vel, L::accel_bias>(A) = r.C_accel;
  blk<L::vel, L::dbeta>(A) = r.dbeta;
  blk<L::vel, L::lever_y>(A) = r.lever_y;
  blk<L::vel, L::lever_z>(A) = r.lever_z;
  blk<L::pos, L::vel>(A) = s.pos_vel * dt;
  blk<L::pos, L::pos>(A) = s.pos_pos * dt;
}

StateMatrix<L> continuous_F(const ErrorModelPoint& p, const models::earth::Local& e, const Eigen::Vector3d& v_n) {
  RotatingBlocks r;
  r.set_zero();
  r.accumulate(p, 1.0);
  NavRows top;
  assemble(slow_blocks(e, v_n), r, 1.0, top);
  StateMatrix<L> F = StateMatrix<L>::Zero();
  F.topRows<L::kNav>() = top;
  return F;
}

}  // namespace rins::filter
