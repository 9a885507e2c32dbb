#pragma once
// Rotation schemes as data (docs/DESIGN.md §2.2): a list of segments, each a trapezoidal-rate turn
// of one gimbal followed by a dwell, repeated. A Profile is the scheme laid out on a time axis;
// it gives the exact encoder angles, rates and angular accelerations at any time.

#include <string>
#include <vector>

namespace rins::rotation {

enum class Axis { X, Z };  ///< X: outer gimbal (body x, "Framework2"); Z: inner gimbal (IMU z, "Framework1")

const char* axis_name(Axis axis);

/// One turn of one gimbal. All values SI (rad, rad/s, rad/s^2, s).
struct Segment {
  Axis axis = Axis::Z;
  double angle_rad = 0.0;     ///< signed turn angle; the sign gives the direction
  double rate_rad_s = 0.0;    ///< cruise rate magnitude, > 0
  double accel_rad_s2 = 0.0;  ///< magnitude of the angular acceleration on the ramps, > 0
  double dwell_s = 0.0;       ///< rest after the turn, >= 0
};

struct Scheme {
  std::string name;
  std::vector<Segment> segments;
  double start_dwell_s = 0.0;  ///< rest before the first segment
  int repeat = 0;              ///< number of passes over the segments; 0 = repeat until the end of the run
};

/// Angles, rates and angular accelerations of both gimbals at one instant (rad, rad/s, rad/s^2).
struct GimbalState {
  double theta_x = 0.0, theta_z = 0.0;
  double rate_x = 0.0, rate_z = 0.0;
  double accel_x = 0.0, accel_z = 0.0;
};

/// Timing of one trapezoidal turn (magnitudes).
struct Trapezoid {
  double angle = 0.0;     ///< |angle|
  double peak_rate = 0.0; ///< reached rate (lower than the cruise rate for a triangular profile)
  double accel = 0.0;
  double t_ramp = 0.0;    ///< duration of each ramp
  double t_cruise = 0.0;
  double duration() const { return 2.0 * t_ramp + t_cruise; }
  /// angle, rate and acceleration (magnitudes, signed by the direction later) at time tau in [0, duration]
  void at(double tau, double& angle_out, double& rate_out, double& accel_out) const;
  static Trapezoid make(double angle_abs, double rate, double accel);
};

/// A scheme laid out on [0, duration_s]. Immutable; queries are O(log n).
class Profile {
 public:
  /// The most turns a profile stores (every turn over the run is kept: ~100 bytes each).
  static constexpr std::size_t kMaxTurns = 5'000'000;

  /// Throws std::invalid_argument on an invalid scheme (non-positive rate or acceleration, ...)
  /// and on one that would turn more than kMaxTurns times over the run, before allocating.
  Profile(const Scheme& scheme, double duration_s, double theta_x0_rad = 0.0, double theta_z0_rad = 0.0);

  GimbalState at(double t) const;
  /// The next instant after t (strictly) where the acceleration is discontinuous; +inf if none.
  double next_breakpoint(double t) const;
  /// True if a turn of `axis` is in progress at t (ramps or cruise).
  bool moving(double t, Axis axis) const;

  struct Move {
    Axis axis;
    double t_start;
    double sign;        ///< +1 or -1
    Trapezoid shape;
    double dwell_s;
    double theta_x0, theta_z0;  ///< both angles at t_start
    double t_end() const { return t_start + shape.duration(); }
  };
  const std::vector<Move>& moves() const { return moves_; }
  double duration() const { return duration_s_; }

 private:
  std::vector<Move> moves_;
  std::vector<double> breaks_;  ///< sorted breakpoints
  double duration_s_;
  double theta_x0_, theta_z0_;
};

}  // namespace rins::rotation
