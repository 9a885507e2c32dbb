#pragma once
// Rotation schemes as data (docs/DESIGN.md §2.2): a list of segments, each a turn of one gimbal
// followed by a dwell, repeated. A turn is commanded as a trapezoidal-rate profile or a
// jerk-limited S-curve (the trapezoid's acceleration averaged over a jerk time, so that it ramps
// linearly); the gimbal's servo may follow the commanded rate with a first-order lag
// τ ω̇ + ω = ω_cmd (both at rest before the first turn). A Profile is the scheme laid out on a
// time axis; it gives the exact (closed-form) encoder angles, rates and angular accelerations at
// any time.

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

/// Shape of the commanded rate of a turn.
enum class TurnShape {
  Trapezoid,  ///< acceleration ±accel on the ramps, jumping at their ends
  SCurve,     ///< the trapezoid's acceleration averaged over Servo::jerk_time_s (a moving box):
              ///< it ramps linearly with jerk accel / jerk_time; the turn lasts jerk_time longer
};
const char* shape_name(TurnShape shape);

/// How the gimbals follow the scheme (the same for both gimbals and every segment).
struct Servo {
  TurnShape shape = TurnShape::Trapezoid;
  double jerk_time_s = 0.0;      ///< S-curve: duration of each acceleration ramp, > 0; unused for trapezoids
  double time_constant_s = 0.0;  ///< first-order lag of the rate command, >= 0 (0 = the command exactly)
};

struct Scheme {
  std::string name;
  std::vector<Segment> segments;
  double start_dwell_s = 0.0;  ///< rest before the first segment
  int repeat = 0;              ///< number of passes over the segments; 0 = repeat until the end of the run
  Servo servo;                 ///< turn shape and servo lag; the default is today's exact trapezoid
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
  /// The next instant after t (strictly) where the motion is not smooth (the acceleration or,
  /// for S-curves and lagged turns, one of its derivatives jumps: a kink of the command); +inf if none.
  double next_breakpoint(double t) const;
  /// The next instant after t (strictly) where an integrator of the motion should cut its steps:
  /// the breakpoints, and under a servo lag τ the points t_k + τ·2^i (i = −2 … 5) after every
  /// kink t_k, so that steps grow geometrically along each exponential tail e^{−(t − t_k)/τ}.
  double next_cut(double t) const;
  /// True if a turn of `axis` is in progress at t: from the start of its command until the
  /// command ends or, under a servo lag τ, until the lag has settled (kSettleTau·τ later, when
  /// the tail e^{−40} is below double precision of the rate).
  bool moving(double t, Axis axis) const;
  static constexpr double kSettleTau = 40.0;

  struct Move {
    Axis axis;
    double t_start;
    double sign;        ///< +1 or -1
    Trapezoid shape;    ///< the trapezoid (of an S-curve: before its acceleration is averaged)
    double dwell_s;
    double theta_x0, theta_z0;  ///< both commanded angles at t_start
    double jerk_time = 0.0;     ///< S-curve: the averaging time (0: a trapezoid)
    double settle = 0.0;        ///< kSettleTau · τ
    /// end of the command
    double t_end() const { return t_start + shape.duration() + jerk_time; }
    /// end of the motion: the command's end plus the settling of the lag
    double t_settled() const { return t_end() + settle; }
  };
  const std::vector<Move>& moves() const { return moves_; }
  double duration() const { return duration_s_; }
  const Servo& servo() const { return servo_; }

  /// One kink of a gimbal's commanded angle: the command is Σ c (t − t_k)_+^n / n! over the kinks.
  struct Kink {
    double t;
    double c;  ///< signed, rad/s^n
    int n;     ///< 2 (trapezoid: an acceleration step) or 3 (S-curve: a jerk step)
  };

 private:
  /// one gimbal's angle, rate and acceleration at t, from the kinks of its unsettled moves
  void axis_state(Axis axis, double t, double& theta, double& rate, double& accel) const;

  std::vector<Move> moves_;
  std::vector<std::size_t> moves_x_, moves_z_;  ///< indices into moves_ per axis
  std::vector<double> breaks_;  ///< sorted breakpoints
  Servo servo_;
  double duration_s_;
  double theta_x0_, theta_z0_;
};

}  // namespace rins::rotation
