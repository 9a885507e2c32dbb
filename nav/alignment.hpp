#pragma once
// Attitude errors: perturb a true attitude by an error φ, and measure φ between two attitudes.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rins::nav {

/// Apply an attitude error φ (rad, ENU, the filter's convention C_s^n_computed = (I − [φ]x) C_s^n)
/// to a true attitude.
Eigen::Quaterniond perturb_attitude(const Eigen::Quaterniond& q_s_n_true, const Eigen::Vector3d& phi_n);

/// Attitude error φ (ENU) of a computed attitude against the truth: (I − [φ]x) ≈ C_computed C_true^T.
Eigen::Vector3d attitude_error(const Eigen::Quaterniond& q_s_n_computed, const Eigen::Quaterniond& q_s_n_true);

}  // namespace rins::nav
