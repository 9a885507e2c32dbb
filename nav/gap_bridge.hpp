#pragma once
// The best estimate of IMU samples lost from a log (a gap, tools `--gaps bridge`;
// docs/DESIGN.md §3.5). The samples on both sides of a gap are the only knowledge of the lost
// intervals: the neighbouring rates and the encoder angles at both ends.

#include <cstdint>
#include <vector>

#include "models/imu_sample.hpp"

namespace rins::nav {

/// The `missing` = k samples lost between `before` (the row at t_a) and `after` (the row at t_b,
/// whose increments cover (t_b − h, t_b] only), on the grid t_a + i h, h = (t_b − t_a)/(k + 1),
/// i = 1..k. `before_prev`: the sample before `before` (at t_a − h; nullptr when `before` is the
/// initial epoch t0, whose increments are not a measurement).
/// - Specific force: dvel_i = h (f_a + (f_b − f_a) i/(k+1)), f_a = before.dvel / h and
///   f_b = after.dvel / h the neighbouring mean specific forces (s frame, m/s²): linear in time
///   between the centres of the neighbouring intervals.
/// - Angular rate: the same interpolation of the neighbouring rates, shifted by one constant so
///   that the increments over [t_a, t_b] add up to the rotation of s relative to the base between
///   the encoder angles at t_a and t_b (rotation::C_s_to_b) plus the non-gimbal part of the rate
///   before the gap (earth rate and drift: before's rate less the encoder rotation from
///   before_prev to before, over h) times t_b − t_a. The encoders thus carry the gimbal motion
///   over the gap exactly, wherever in it a turn starts or ends (to first order in the
///   rotation angles: rotation vectors are added).
/// - Encoder angles: linear between enc(t_a) and enc(t_b) (the shorter way round).
/// Requires t_b > t_a and k >= 1 (std::invalid_argument otherwise).
std::vector<models::ImuSample> bridge_gap(const models::ImuSample* before_prev, const models::ImuSample& before,
                                          const models::ImuSample& after, std::uint32_t missing);

}  // namespace rins::nav
