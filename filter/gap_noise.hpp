#pragma once
// The covariance inflation of a bridged gap (docs/DESIGN.md §3.5): the error of the estimate
// nav::bridge_gap makes of the IMU increments lost in a gap of a log.

#include <cstdint>

namespace rins::filter {

/// What bounds the motion the samples around a gap cannot show.
struct GapBounds {
  double max_gimbal_accel_rad_s2 = 0.0;  ///< the largest angular acceleration of a gimbal (the scheme's ramps)
  double max_lever_arm_m = 0.0;          ///< a bound on |r| of every accelerometer about O
  double encoder_resolution_rad = 0.0;   ///< the encoders' quantization step (0: exact)
};

/// Per-axis variances of the error of the bridged increments summed over a gap, s frame
/// (isotropic: the same in n).
struct GapVariance {
  double angle_rad2 = 0.0;      ///< of the attitude increment, rad²
  double velocity_m2_s2 = 0.0;  ///< of the velocity increment, (m/s)²
};

/// The error variance of nav::bridge_gap over a gap of k = `missing` samples of interval h
/// (s); L = (k + 1) h is the span between the neighbouring rows. `w_max` (rad/s) and `f_max`
/// (m/s²) bound |ω| and |f| of the neighbouring samples; `gyro_arw` (rad/√s) and `accel_vrw`
/// (m/s/√s) are the white noise densities.
/// - angle: the gimbal rotation comes from the encoders, exact but for their quantization q
///   (uniform, variance q²/12, at both ends and in the rate before the gap, scaled by L/h); the
///   non-gimbal rate comes from one noisy neighbour (rate noise N_g²/h over L):
///     σθ² = L² N_g² / h + (2 + 2 L²/h²) q²/12.
/// - velocity: f is interpolated linearly between the neighbours, whose white noise the k lost
///   increments share (weights summing to k/2 each): k² N_a² h / 2; and f varies between the
///   neighbours in ways a straight line misses, each bounded over the span L:
///   the rotating gravity in s (|f̈| <= ω² f, the chord of a parabola misses f̈ L³/12);
///   a turn's ramp starting or ending at an unknown instant τ in the gap (a jump α of the gimbal
///   acceleration, τ uniform in the span): the tangential lever-arm force steps by α r (mean
///   square of the missed integral (α r)² L²/12), the centripetal one kinks by 2 ω α r
///   ((2 ω α r)² L⁴/120), the rotating gravity's f̈ steps by α f ((α f)² L⁶/388, the mean
///   square of Δ s² (2s − 3L)/12 over s uniform in [0, L]). In all:
///     σv² = k² N_a² h/2 + (ω² f L³/12)² + (α r L)²/12 + (2 ω α r)² L⁴/120 + (α f)² L⁶/388.
/// The process noise of the propagation over the gap (Q L) is added as for measured samples.
GapVariance gap_variance(std::uint32_t missing, double h, double w_max, double f_max, double gyro_arw,
                         double accel_vrw, const GapBounds& bounds);

}  // namespace rins::filter
