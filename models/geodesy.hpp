#pragma once
// Where the base stands, and small ENU offsets between geodetic points (WGS84), one helper for
// the whole project. Offsets use the radii of curvature at the reference point: exact to first
// order, good to well below a millimetre for the metres a stationary base moves.

#include <Eigen/Core>

#include "models/earth.hpp"

namespace rins::models {

/// Where the base stands and how it is oriented. C_b^n = R_z(−heading) R_x(pitch) R_y(roll):
/// body x right, y forward, z up; heading clockwise from north of the body y axis (rad).
struct Site {
  Geodetic position;
  double heading_rad = 0.0;
  double pitch_rad = 0.0;
  double roll_rad = 0.0;
};

/// The base attitude C_b^n of a site (body b → ENU n).
Eigen::Matrix3d C_b_to_n(const Site& site);

/// Position of `p` relative to `ref` in metres ENU, on the radii of curvature at `ref`; the
/// longitude difference is wrapped to (−π, π].
Eigen::Vector3d position_difference_enu(const Geodetic& p, const Geodetic& ref);
/// The same with the meridian and transverse radii of curvature (m, without the height) given by
/// the caller, e.g. from a cache of earth::Local in a real-time loop.
Eigen::Vector3d position_difference_enu(const Geodetic& p, const Geodetic& ref, double rm, double rn);

/// `ref` moved by an ENU offset (m), on the radii of curvature at `ref` (the inverse of the
/// above); the longitude is wrapped to (−π, π].
Geodetic offset_position(const Geodetic& ref, const Eigen::Vector3d& offset_enu_m);

}  // namespace rins::models
