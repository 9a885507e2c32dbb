#include "models/earth.hpp"
#include "models/units.hpp"

#include <GeographicLib/Constants.hpp>
#include <GeographicLib/Ellipsoid.hpp>
#include <GeographicLib/NormalGravity.hpp>

#include <cmath>
#include <numbers>

namespace rins::models::earth {

namespace {
}

double rate() { return GeographicLib::Constants::WGS84_omega(); }
double equatorial_radius() { return GeographicLib::Constants::WGS84_a(); }

Eigen::Vector3d gravity_n(double lat_rad, double height_m) {
  double gy = 0.0, gz = 0.0;
  GeographicLib::NormalGravity::WGS84().Gravity(lat_rad * units::kRadToDeg, height_m, gy, gz);
  return Eigen::Vector3d(0.0, gy, gz);
}

double radius_meridian(double lat_rad) {
  return GeographicLib::Ellipsoid::WGS84().MeridionalCurvatureRadius(lat_rad * units::kRadToDeg);
}

double radius_transverse(double lat_rad) {
  return GeographicLib::Ellipsoid::WGS84().TransverseCurvatureRadius(lat_rad * units::kRadToDeg);
}

Eigen::Vector3d w_ie_n(double lat_rad) {
  const double w = rate();
  return Eigen::Vector3d(0.0, w * std::cos(lat_rad), w * std::sin(lat_rad));
}

Eigen::Vector3d w_en_n(double lat_rad, double height_m, const Eigen::Vector3d& v_n) {
  const double rm = radius_meridian(lat_rad) + height_m;
  const double rn = radius_transverse(lat_rad) + height_m;
  return Eigen::Vector3d(-v_n.y() / rm, v_n.x() / rn, v_n.x() * std::tan(lat_rad) / rn);
}

}  // namespace rins::models::earth

namespace rins::models::earth {

Local local(double lat_rad, double height_m) {
  Local e;
  e.lat_rad = lat_rad;
  e.height_m = height_m;
  e.rm = radius_meridian(lat_rad);
  e.rn = radius_transverse(lat_rad);
  e.g_n = gravity_n(lat_rad, height_m);
  e.w_ie_n = w_ie_n(lat_rad);
  constexpr double dl = 1e-5, dh = 10.0;  // central differences: truncation far below 1e-9 relative
  e.drm_dlat = (radius_meridian(lat_rad + dl) - radius_meridian(lat_rad - dl)) / (2 * dl);
  e.drn_dlat = (radius_transverse(lat_rad + dl) - radius_transverse(lat_rad - dl)) / (2 * dl);
  e.dg_dlat = (gravity_n(lat_rad + dl, height_m) - gravity_n(lat_rad - dl, height_m)) / (2 * dl);
  e.dg_dh = (gravity_n(lat_rad, height_m + dh) - gravity_n(lat_rad, height_m - dh)) / (2 * dh);
  return e;
}

}  // namespace rins::models::earth
