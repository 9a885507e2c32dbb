#include "filter/gap_noise.hpp"

#include <cmath>

namespace rins::filter {

GapVariance gap_variance(std::uint32_t missing, double h, double w_max, double f_max, double gyro_arw,
                         double accel_vrw, const GapBounds& b) {
  const double k = missing;
  const double L = (k + 1.0) * h;
  const double q2 = b.encoder_resolution_rad * b.encoder_resolution_rad / 12.0;
  GapVariance v;
  v.angle_rad2 = L * L * gyro_arw * gyro_arw / h + (2.0 + 2.0 * L * L / (h * h)) * q2;
  const double a = b.max_gimbal_accel_rad_s2, r = b.max_lever_arm_m, w = w_max, f = f_max;
  const double gravity_turn = w * w * f * L * L * L / 12.0;
  const double tangential = a * r * L;
  const double centripetal = 2.0 * w * a * r * L * L;
  const double gravity_kink = a * f * L * L * L;
  v.velocity_m2_s2 = k * k * accel_vrw * accel_vrw * h / 2.0 + gravity_turn * gravity_turn +
                     tangential * tangential / 12.0 + centripetal * centripetal / 120.0 +
                     gravity_kink * gravity_kink / 388.0;
  return v;
}

}  // namespace rins::filter
