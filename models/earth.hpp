#pragma once
// Earth model (WGS84) on GeographicLib: normal gravity, radii of curvature, Earth and transport
// rate. The navigation frame n is East-North-Up (docs/DESIGN.md §1).

#include <Eigen/Core>

namespace rins::models {

/// A point of the Earth: geodetic latitude and longitude (rad), ellipsoidal height (m).
struct Geodetic {
  double lat_rad = 0.0;
  double lon_rad = 0.0;
  double height_m = 0.0;
};

namespace earth {

/// WGS84 rotation rate of the Earth (rad/s).
double rate();
/// WGS84 equatorial radius (m).
double equatorial_radius();

/// Normal gravity (gravitation + centrifugal) in ENU (m/s^2) at latitude lat (rad), height h (m).
Eigen::Vector3d gravity_n(double lat_rad, double height_m);
/// Meridian radius of curvature R_M (m).
double radius_meridian(double lat_rad);
/// Prime-vertical (transverse) radius of curvature R_N (m).
double radius_transverse(double lat_rad);
/// Earth rate in ENU (rad/s): [0, W cos L, W sin L].
Eigen::Vector3d w_ie_n(double lat_rad);
/// Transport rate in ENU (rad/s) of a point moving at v_n (ENU, m/s).
Eigen::Vector3d w_en_n(double lat_rad, double height_m, const Eigen::Vector3d& v_n);

}  // namespace earth
}  // namespace rins::models

namespace rins::models::earth {

/// Earth quantities at one point with their derivatives, as the error model needs them.
struct Local {
  double lat_rad = 0.0, height_m = 0.0;
  double rm = 0.0, rn = 0.0;                ///< radii of curvature (without the height), m
  double drm_dlat = 0.0, drn_dlat = 0.0;    ///< their derivatives, m/rad
  Eigen::Vector3d g_n = Eigen::Vector3d::Zero();        ///< normal gravity, ENU
  Eigen::Vector3d dg_dlat = Eigen::Vector3d::Zero();    ///< ∂g/∂lat, m/s^2/rad
  Eigen::Vector3d dg_dh = Eigen::Vector3d::Zero();      ///< ∂g/∂h, 1/s^2
  Eigen::Vector3d w_ie_n = Eigen::Vector3d::Zero();
};
/// Evaluate at (lat, h); derivatives by central differences of the GeographicLib functions.
Local local(double lat_rad, double height_m);

}  // namespace rins::models::earth
