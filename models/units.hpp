#pragma once
// Unit conversions, one place for the whole project. Every constant multiplies a value in the
// named unit to give SI (rad, m, s, m/s²); divide by it to go back. The names say the direction,
// so that none can be read backwards: value_si = value_deg * kDegToRad.

#include <numbers>

namespace rins::units {

inline constexpr double kDegToRad = std::numbers::pi / 180.0;
inline constexpr double kRadToDeg = 180.0 / std::numbers::pi;
inline constexpr double kArcsecToRad = kDegToRad / 3600.0;
inline constexpr double kDegPerHourToRadPerS = kDegToRad / 3600.0;
/// Standard gravity 9.80665 m/s², used only for unit conversions (g, mg, µg), never as gravity.
inline constexpr double kStandardGravity = 9.80665;
inline constexpr double kMicroGToMPerS2 = kStandardGravity * 1e-6;
inline constexpr double kMmToM = 1e-3;
inline constexpr double kPpmToRatio = 1e-6;

}  // namespace rins::units
