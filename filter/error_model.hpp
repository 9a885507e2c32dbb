#pragma once
// Continuous error-state dynamics of a layout (docs/DESIGN.md §3.2), φ-angle form in ENU:
//   φ̇  = −ω_in × φ + δω_in − C_s^n δε                                        (1)
//   δv̇ = f^n × φ + C_s^n δf^s − (2ω_ie + ω_en) × δv − (2δω_ie + δω_en) × v + δg  (2)
//   δṗ = δv (+ the terms of the metric of ENU metres when the base moves)       (3)
//   δf^s = δ∇ + [Δβ_ax f_z, −Δβ_ay f_z, 0]ᵀ + [0, K_y· r_y, K_z· r_z]           (4)
// (the paper layout; the full layout adds the other installation angles, through row i of
// Eq 8 at each accelerometer's own position, the lever-arm components it carries, and
// δω = Ĝ δK_g ω for the gyro scale-factor/misalignment states and
// δy_i = δk_i û_i·(f + K r̂_i)/(1 + k̂_i) for the accelerometer scale factors)
// with K(ω, ω̇) = [ω̇]× + [ω]×², K_y = (K_yy, K_yz), K_z = (K_zy, K_zz) (docs/DESIGN.md §2.1,
// paper Eq 20) — to first order in the small calibration quantities. The blocks below carry the
// exact linearization through the compensation in force (Ĉ_a_s, Ĝ, f_z at each accelerometer's
// own position, û_i K), which differs from (4) by terms of order Δβ·K r. Errors are computed −
// true for φ, δv, δp (C_computed = (I − [φ]×) C_true) and true − compensated for the
// calibration states. The blocks are split into those that vary with the IMU's rotation
// (integrated sample by sample between covariance steps, so that the rotation within a step is
// not aliased by the covariance rate) and the slowly varying Earth/velocity blocks.

#include <array>

#include <Eigen/Core>

#include "filter/state_layout.hpp"
#include "models/earth.hpp"
#include "models/imu_model.hpp"
#include "nav/compensation.hpp"

namespace rins::filter {

using Matrix32 = Eigen::Matrix<double, 3, 2>;

/// The compensation in force (at δx = 0 it equals the truth), as the exact linearization of the
/// sensor errors needs it: the navigation's own (nav/compensation.hpp).
using nav::CompensationTerms;
using nav::compensation_terms;

/// What F depends on at one instant.
struct ErrorModelPoint {
  Eigen::Matrix3d C_s_n = Eigen::Matrix3d::Identity();
  Eigen::Vector3d f_s = Eigen::Vector3d::Zero();      ///< specific force at O in s, m/s^2
  Eigen::Vector3d w_is_s = Eigen::Vector3d::Zero();   ///< inertial rate of s, rad/s
  Eigen::Vector3d dw_is_s = Eigen::Vector3d::Zero();  ///< its derivative, rad/s^2
  const CompensationTerms* compensation = nullptr;    ///< nullptr: ideal (identity, no arms)
  /// The specific force at O in s (m/s^2) that the accelerometer scale-factor columns use;
  /// nullptr: f_s. The filter gives the stationary base's −C_n^s g^n here: a column built from
  /// the measured f_i carries the very noise that drives the velocity error along u_i, and the two
  /// correlate (docs/DESIGN.md §3.2, accelerometer scale factors).
  const Eigen::Vector3d* f_scale_s = nullptr;
  /// The lever-arm matrix to use, e.g. the interval mean of K(ω, ω̇) (nav::mean_lever_arm_matrix);
  /// nullptr: K(w_is_s, dw_is_s) at this instant.
  const Eigen::Matrix3d* K = nullptr;
};

/// Blocks of F that follow the IMU's rotation; summable, so that ∫F dt is their integral.
/// Generic over the layout: one column of the attitude and velocity rows per calibration state.
template <class L>
struct RotatingBlocksT {
  Eigen::Matrix3d f_n_cross = Eigen::Matrix3d::Zero();  ///< [f^n]×: (2) on φ
  /// Rows 0–2: the attitude rows (1), rows 3–5: the velocity rows (2) of F on the calibration
  /// states, in layout order. A gyro-side state (drift, K_g) has its column in the attitude
  /// rows, −C_s^n Ĝ ∂ω̂/∂x; an accelerometer-side state (bias, installation angle, lever arm) in
  /// the velocity rows, C_s^n Ĉ_a_s ∂y/∂x with y the accelerometer outputs.
  Eigen::Matrix<double, 6, L::kCal> cal = Eigen::Matrix<double, 6, L::kCal>::Zero();

  void set_zero();
  /// this += dt · blocks(p)
  void accumulate(const ErrorModelPoint& p, double dt);
};
using RotatingBlocks = RotatingBlocksT<DefaultLayout>;

/// Blocks of F that depend on position and velocity only.
struct SlowBlocks {
  Eigen::Matrix3d att_att, att_vel, att_pos;
  Eigen::Matrix3d vel_vel, vel_pos;
  Eigen::Matrix3d pos_vel, pos_pos;
};
/// k1, k2: gains of a vertical damping loop of the navigation (0 when the channel is free).
SlowBlocks slow_blocks(const models::earth::Local& e, const Eigen::Vector3d& v_n, double k1 = 0.0, double k2 = 0.0);

/// The rows of F (or of ∫F dt) that are not zero: those of the navigation states.
template <class L>
using NavRowsT = Eigen::Matrix<double, L::kNav, L::kSize>;
using NavRows = NavRowsT<DefaultLayout>;

/// A_top = slow·dt + rotating (already integrated over dt): the navigation rows of A = ∫F dt;
/// the calibration rows of F are zero (random constants or random walks). With rotating =
/// blocks·1 and dt = 1 this is F itself.
template <class L>
void assemble(const SlowBlocks& slow, const RotatingBlocksT<L>& rot, double dt, NavRowsT<L>& A_top);

/// The continuous F at one instant (for tests and analysis).
template <class L = DefaultLayout>
StateMatrix<L> continuous_F(const ErrorModelPoint& p, const models::earth::Local& e, const Eigen::Vector3d& v_n);

}  // namespace rins::filter
