#pragma once
// What a calibration state of a layout (state_layout.hpp) is in terms of the sensor parameters:
// read and write it in models::ImuParameters, so that the residual, the feedback and every
// table follow Layout::cal_states without per-layout code.

#include <array>

#include "filter/state_layout.hpp"
#include "models/imu_model.hpp"

namespace rins::filter {

namespace detail {
inline constexpr std::array<double models::InstallationAngles::*, 6> kInstallAngles{
    &models::InstallationAngles::beta_ax,  &models::InstallationAngles::beta_ay,
    &models::InstallationAngles::alpha_ax, &models::InstallationAngles::alpha_ay,
    &models::InstallationAngles::delta_azx, &models::InstallationAngles::delta_azy};
}  // namespace detail

/// The sensor parameter that calibration state `s` stands for (SI).
inline double& parameter(models::ImuParameters& p, const CalState& s) {
  switch (s.q) {
    case Quantity::GyroBias: return p.gyro_bias[s.i];
    case Quantity::AccelBias: return p.accel_bias[s.i];
    case Quantity::InstallAngle: return p.install.*detail::kInstallAngles[static_cast<std::size_t>(s.i)];
    case Quantity::LeverArm: return p.lever_arm[static_cast<std::size_t>(s.i)][s.j];
    case Quantity::GyroScale: return p.gyro_scale_misalignment(s.i, s.j);
    case Quantity::AccelScale: return p.accel_scale[s.i];
  }
  return p.gyro_bias[0];  // unreachable: every Quantity is handled above
}
inline double parameter(const models::ImuParameters& p, const CalState& s) {
  return parameter(const_cast<models::ImuParameters&>(p), s);
}

/// Index inside the calibration vector of layout L of the state {q, i, j} (j only for lever arms
/// and K_g); −1 if L has none.
template <class L>
constexpr int cal_index(Quantity q, int i, int j = 0) {
  for (int k = 0; k < L::kCal; ++k) {
    const CalState& s = L::cal_states[static_cast<std::size_t>(k)];
    if (s.q == q && s.i == i &&
        (s.j == j || q == Quantity::GyroBias || q == Quantity::AccelBias || q == Quantity::InstallAngle || q == Quantity::AccelScale))
      return k;
  }
  return -1;
}

/// The calibration part of a state vector, x.tail<kCal>(), as parameter values of `p`.
template <class L>
Eigen::Matrix<double, L::kCal, 1> parameters_of(const models::ImuParameters& p) {
  Eigen::Matrix<double, L::kCal, 1> v;
  for (int k = 0; k < L::kCal; ++k) v[k] = parameter(p, L::cal_states[static_cast<std::size_t>(k)]);
  return v;
}

/// p[state k] += d[k] for every calibration state of L.
template <class L, class D>
void add_to_parameters(const D& d, models::ImuParameters& p) {
  for (int k = 0; k < L::kCal; ++k) parameter(p, L::cal_states[static_cast<std::size_t>(k)]) += d[k];
}

}  // namespace rins::filter
