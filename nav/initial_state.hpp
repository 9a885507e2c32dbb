#pragma once
// The navigation state a run starts from: the attitude of the sensor frame s from the site's
// base attitude and the first sample's encoder angles, perturbed by the configured initial
// errors.

#include <Eigen/Core>

#include "models/geodesy.hpp"
#include "models/imu_sample.hpp"
#include "nav/strapdown.hpp"

namespace rins::nav {

/// Errors put on the initial navigation state (computed − true).
struct InitialErrors {
  Eigen::Vector3d attitude_error_rad = Eigen::Vector3d::Zero();  ///< φ, ENU, rad
  Eigen::Vector3d velocity_error_m_s = Eigen::Vector3d::Zero();  ///< ENU, m/s
  Eigen::Vector3d position_error_m = Eigen::Vector3d::Zero();    ///< ENU, m
};

/// The state at `first.t`: C_s^n = C_b^n(site) C_s^b(enc_x, enc_z) perturbed by φ, velocity = the
/// velocity error (the base is still), position = the site offset by the position error.
NavState initial_nav_state(const models::Site& site, const models::ImuSample& first, const InitialErrors& errors = {});

}  // namespace rins::nav
