#include "models/geodesy.hpp"

#include <cmath>

#include "rotation/encoder.hpp"
#include "rotation/kinematics.hpp"

namespace rins::models {

Eigen::Matrix3d C_b_to_n(const Site& site) {
  return rotation::rot_z(-site.heading_rad) * rotation::rot_x(site.pitch_rad) * rotation::rot_y(site.roll_rad);
}

Eigen::Vector3d position_difference_enu(const Geodetic& p, const Geodetic& ref) {
  return position_difference_enu(p, ref, earth::radius_meridian(ref.lat_rad), earth::radius_transverse(ref.lat_rad));
}

Eigen::Vector3d position_difference_enu(const Geodetic& p, const Geodetic& ref, double rm, double rn) {
  const double rm_h = rm + ref.height_m, rn_h = rn + ref.height_m;
  return {rotation::wrap_pi(p.lon_rad - ref.lon_rad) * rn_h * std::cos(ref.lat_rad), (p.lat_rad - ref.lat_rad) * rm_h,
          p.height_m - ref.height_m};
}

Geodetic offset_position(const Geodetic& ref, const Eigen::Vector3d& d) {
  const double rm = earth::radius_meridian(ref.lat_rad) + ref.height_m;
  const double rn = earth::radius_transverse(ref.lat_rad) + ref.height_m;
  Geodetic p;
  p.lat_rad = ref.lat_rad + d.y() / rm;
  p.lon_rad = rotation::wrap_pi(ref.lon_rad + d.x() / (rn * std::cos(ref.lat_rad)));
  p.height_m = ref.height_m + d.z();
  return p;
}

}  // namespace rins::models
