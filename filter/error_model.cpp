#include "filter/error_model.hpp"

#include <cmath>

#include "models/imu_model.hpp"
#include "rotation/kinematics.hpp"

namespace rins::filter {

using rotation::skew;

template <class L>
void RotatingBlocksT<L>::set_zero() {
  f_n_cross.setZero();
  cal.setZero();
}

namespace {
// Row and sign of each installation angle in C_s^a (paper Eq 8, models::installation_matrix):
// angle k puts sign·angle at (row, column) of the matrix.
struct InstallEntry {
  int row, col;
  double sign;
};
constexpr std::array<InstallEntry, 6> kInstallEntries{{
    {0, 2, +1.0},   // β_ax: row x, +β_ax on z
    {1, 2, -1.0},   // β_ay: row y, −β_ay on z
    {0, 1, -1.0},   // α_ax: row x, −α_ax on y
    {1, 0, +1.0},   // α_ay: row y, +α_ay on x
    {2, 1, +1.0},   // δ_azX: row z, +δ_azX on y
    {2, 0, +1.0}}}; // δ_azY: row z, +δ_azY on x
}  // namespace

template <class L>
void RotatingBlocksT<L>::accumulate(const ErrorModelPoint& p, double dt) {
  static const CompensationTerms kIdeal;
  const CompensationTerms& c = p.compensation ? *p.compensation : kIdeal;
  const Eigen::Matrix3d& Cp = p.C_s_n;
  const Eigen::Matrix3d CA = Cp * c.C_a_s;  // an accelerometer error δy_i enters δv̇ as C Ĉ_a_s e_i δy_i
  const Eigen::Matrix3d CG = Cp * c.gyro_inv;  // a gyro error δω̃ enters φ̇ as −C Ĝ δω̃
  f_n_cross.noalias() += dt * skew(Cp * p.f_s);
  // the six biases (common_head<L>): −C Ĝ on δε, +C Ĉ_a_s diag(1/(1 + k̂_i)) on δ∇ (the bias is
  // removed before the scale factor; the factor is an exact 1 when k̂ = 0)
  cal.template block<3, 3>(0, 0).noalias() -= dt * CG;
  cal.template block<3, 3>(3, 3).noalias() += dt * (CA * c.accel_gain_inv.asDiagonal());
  const Eigen::Matrix3d K = p.K ? *p.K : models::lever_arm_matrix(p.w_is_s, p.dw_is_s);
  for (int k = 6; k < L::kCal; ++k) {
    const CalState& s = L::cal_states[static_cast<std::size_t>(k)];
    switch (s.q) {
      case Quantity::InstallAngle: {
        // ∂y_i/∂angle = sign·(f + K r_i)_col: row i of Eq 8 at accelerometer i's own point
        const InstallEntry& e = kInstallEntries[static_cast<std::size_t>(s.i)];
        const double f_at = p.f_s[e.col] + K.row(e.col).dot(c.lever_arm[static_cast<std::size_t>(e.row)]);
        cal.col(k).template tail<3>().noalias() += (dt * e.sign * f_at) * CA.col(e.row);
        break;
      }
      case Quantity::LeverArm: {
        // ∂y_i/∂r_i = û_i K
        const double uK = c.C_s_a.row(s.i).dot(K.col(s.j));
        cal.col(k).template tail<3>().noalias() += (dt * uK) * CA.col(s.i);
        break;
      }
      case Quantity::GyroScale:
        // ω̂ − ω = Ĝ δK_g ω: ∂/∂K_g(i, j) = Ĝ e_i ω_j
        cal.col(k).template head<3>().noalias() -= (dt * p.w_is_s[s.j]) * CG.col(s.i);
        break;
      case Quantity::AccelScale: {
        // ŷ_i = (f̃_i − ∇̂_i)/(1 + k̂_i) − û_i·K r̂_i with f̃_i = (1 + k_i) û_i·(f + K r̂_i) + ∇̂_i at δx = 0:
        // ∂ŷ_i/∂k_i = û_i·(f + K r̂_i)/(1 + k̂_i)
        const std::size_t i = static_cast<std::size_t>(s.i);
        const Eigen::Vector3d& f = p.f_scale_s ? *p.f_scale_s : p.f_s;
        const double f_at = c.C_s_a.row(s.i).dot(f + K * c.lever_arm[i]);
        cal.col(k).template tail<3>().noalias() += (dt * f_at * c.accel_gain_inv[s.i]) * CA.col(s.i);
        break;
      }
      case Quantity::GyroBias:
      case Quantity::AccelBias: break;  // the first six, above
    }
  }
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

template <class L>
void assemble(const SlowBlocks& s, const RotatingBlocksT<L>& r, double dt, NavRowsT<L>& A) {
  A.setZero();
  blk<L::att, L::att>(A) = s.att_att * dt;
  blk<L::att, L::vel>(A) = s.att_vel * dt;
  blk<L::att, L::pos>(A) = s.att_pos * dt;
  blk<L::vel, L::att>(A) = r.f_n_cross;
  blk<L::vel, L::vel>(A) = s.vel_vel * dt;
  blk<L::vel, L::pos>(A) = s.vel_pos * dt;
  A.template block<3, L::kCal>(L::att.idx, L::kNav) = r.cal.template topRows<3>();
  A.template block<3, L::kCal>(L::vel.idx, L::kNav) = r.cal.template bottomRows<3>();
  blk<L::pos, L::vel>(A) = s.pos_vel * dt;
  blk<L::pos, L::pos>(A) = s.pos_pos * dt;
}

template <class L>
StateMatrix<L> continuous_F(const ErrorModelPoint& p, const models::earth::Local& e, const Eigen::Vector3d& v_n) {
  RotatingBlocksT<L> r;
  r.set_zero();
  r.accumulate(p, 1.0);
  NavRowsT<L> top;
  assemble(slow_blocks(e, v_n), r, 1.0, top);
  StateMatrix<L> F = StateMatrix<L>::Zero();
  F.template topRows<L::kNav>() = top;
  return F;
}

#define RINS_ERROR_MODEL_LAYOUT(Lay)                                                                        \
  template struct RotatingBlocksT<Lay>;                                                                    \
  template void assemble<Lay>(const SlowBlocks&, const RotatingBlocksT<Lay>&, double, NavRowsT<Lay>&);     \
  template StateMatrix<Lay> continuous_F<Lay>(const ErrorModelPoint&, const models::earth::Local&,        \
                                              const Eigen::Vector3d&);
RINS_ERROR_MODEL_LAYOUT(PaperLayout)
RINS_ERROR_MODEL_LAYOUT(FullLayout)
RINS_ERROR_MODEL_LAYOUT(FullGyroScaleLayout)
RINS_ERROR_MODEL_LAYOUT(FullScaleLayout)
#undef RINS_ERROR_MODEL_LAYOUT

}  // namespace rins::filter
