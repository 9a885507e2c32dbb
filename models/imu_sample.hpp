#pragma once
// One raw record of a dual-axis RINS: what the IMU and the two gimbal encoders give per sample
// (the log format of docs/DESIGN.md §5).

#include <Eigen/Core>

namespace rins::models {

/// Increments over (t − dt, t] in the sensor frame s, encoder angles at t.
struct ImuSample {
  double t = 0.0;                                    ///< s
  Eigen::Vector3d dtheta = Eigen::Vector3d::Zero();  ///< angle increment, rad
  Eigen::Vector3d dvel = Eigen::Vector3d::Zero();    ///< velocity increment (specific force), m/s
  double enc_x = 0.0, enc_z = 0.0;                   ///< gimbal angles, rad, wrapped to (−π, π]
};

}  // namespace rins::models
