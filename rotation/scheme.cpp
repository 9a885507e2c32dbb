#include "rotation/scheme.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace rins::rotation {

const char* axis_name(Axis axis) { return axis == Axis::X ? "x" : "z"; }

Trapezoid Trapezoid::make(double angle_abs, double rate, double accel) {
  Trapezoid tr;
  tr.angle = angle_abs;
  tr.accel = accel;
  if (angle_abs == 0.0) return tr;
  if (angle_abs < rate * rate / accel) {  // triangular: the cruise rate is never reached
    tr.peak_rate = std::sqrt(angle_abs * accel);
    tr.t_ramp = tr.peak_rate / accel;
    tr.t_cruise = 0.0;
  } else {
    tr.peak_rate = rate;
    tr.t_ramp = rate / accel;
    tr.t_cruise = (angle_abs - rate * rate / accel) / rate;
  }
  return tr;
}

void Trapezoid::at(double tau, double& a, double& w, double& al) const {
  const double T = duration();
  if (tau <= 0.0) { a = 0.0; w = 0.0; al = 0.0; return; }
  if (tau >= T) { a = angle; w = 0.0; al = 0.0; return; }
  if (tau < t_ramp) {
    a = 0.5 * accel * tau * tau; w = accel * tau; al = accel;
  } else if (tau < t_ramp + t_cruise) {
    a = 0.5 * accel * t_ramp * t_ramp + peak_rate * (tau - t_ramp); w = peak_rate; al = 0.0;
  } else {
    const double r = T - tau;
    a = angle - 0.5 * accel * r * r; w = accel * r; al = -accel;
  }
}

Profile::Profile(const Scheme& scheme, double duration_s, double theta_x0, double theta_z0)
    : duration_s_(duration_s), theta_x0_(theta_x0), theta_z0_(theta_z0) {
  if (!(duration_s >= 0.0) || !std::isfinite(duration_s))
    throw std::invalid_argument("rotation profile: duration must be finite and >= 0");
  if (!(scheme.start_dwell_s >= 0.0) || !std::isfinite(scheme.start_dwell_s))
    throw std::invalid_argument("rotation scheme '" + scheme.name + "': start_dwell_s must be >= 0");
  if (scheme.repeat < 0)
    throw std::invalid_argument("rotation scheme '" + scheme.name + "': repeat must be >= 0");
  double cycle = 0.0;
  for (std::size_t i = 0; i < scheme.segments.size(); ++i) {
    const Segment& s = scheme.segments[i];
    const std::string where = "rotation scheme '" + scheme.name + "', segment " + std::to_string(i + 1) + ": ";
    if (!std::isfinite(s.angle_rad)) throw std::invalid_argument(where + "angle must be finite");
    if (!(s.rate_rad_s > 0.0) || !std::isfinite(s.rate_rad_s)) throw std::invalid_argument(where + "rate must be > 0");
    if (!(s.accel_rad_s2 > 0.0) || !std::isfinite(s.accel_rad_s2)) throw std::invalid_argument(where + "acceleration must be > 0");
    if (!(s.dwell_s >= 0.0) || !std::isfinite(s.dwell_s)) throw std::invalid_argument(where + "dwell must be >= 0");
    cycle += Trapezoid::make(std::abs(s.angle_rad), s.rate_rad_s, s.accel_rad_s2).duration() + s.dwell_s;
  }
  if (!scheme.segments.empty() && cycle <= 0.0)
    throw std::invalid_argument("rotation scheme '" + scheme.name + "': a pass over the segments takes no time");

  // resource estimate before allocating: every turn is stored (a Move and its four break times)
  if (!scheme.segments.empty() && duration_s > scheme.start_dwell_s) {
    const double passes_in_time = std::floor((duration_s - scheme.start_dwell_s) / cycle) + 1.0;
    const double passes = scheme.repeat == 0 ? passes_in_time : std::min(passes_in_time, double(scheme.repeat));
    const double turns = passes * static_cast<double>(scheme.segments.size());
    if (turns > static_cast<double>(kMaxTurns))
      throw std::invalid_argument("rotation scheme '" + scheme.name + "': " +
                                  std::to_string(static_cast<long long>(turns)) + " turns over the run of " +
                                  std::to_string(static_cast<long long>(duration_s)) + " s (a pass over the " +
                                  std::to_string(scheme.segments.size()) + " segments takes " +
                                  std::to_string(cycle) + " s); at most " + std::to_string(kMaxTurns) +
                                  " turns are supported");
    moves_.reserve(static_cast<std::size_t>(turns));
    breaks_.reserve(4 * static_cast<std::size_t>(turns));
  }

  double t = scheme.start_dwell_s;
  double tx = theta_x0, tz = theta_z0;
  for (int pass = 0; !scheme.segments.empty() && t < duration_s && (scheme.repeat == 0 || pass < scheme.repeat); ++pass) {
    for (const Segment& s : scheme.segments) {
      if (t >= duration_s) break;
      Move m{s.axis, t, s.angle_rad >= 0.0 ? 1.0 : -1.0,
             Trapezoid::make(std::abs(s.angle_rad), s.rate_rad_s, s.accel_rad_s2), s.dwell_s, tx, tz};
      moves_.push_back(m);
      breaks_.push_back(m.t_start);
      breaks_.push_back(m.t_start + m.shape.t_ramp);
      breaks_.push_back(m.t_start + m.shape.t_ramp + m.shape.t_cruise);
      breaks_.push_back(m.t_end());
      (s.axis == Axis::X ? tx : tz) += s.angle_rad;
      t = m.t_end() + s.dwell_s;
    }
  }
  std::sort(breaks_.begin(), breaks_.end());
  breaks_.erase(std::unique(breaks_.begin(), breaks_.end()), breaks_.end());
}

GimbalState Profile::at(double t) const {
  GimbalState g;
  // the last move that started at or before t
  auto it = std::upper_bound(moves_.begin(), moves_.end(), t,
                             [](double tt, const Move& m) { return tt < m.t_start; });
  if (it == moves_.begin()) {
    g.theta_x = theta_x0_;
    g.theta_z = theta_z0_;
    return g;
  }
  const Move& m = *(it - 1);
  g.theta_x = m.theta_x0;
  g.theta_z = m.theta_z0;
  double a, w, al;
  m.shape.at(t - m.t_start, a, w, al);
  if (m.axis == Axis::X) {
    g.theta_x += m.sign * a; g.rate_x = m.sign * w; g.accel_x = m.sign * al;
  } else {
    g.theta_z += m.sign * a; g.rate_z = m.sign * w; g.accel_z = m.sign * al;
  }
  return g;
}

double Profile::next_breakpoint(double t) const {
  auto it = std::upper_bound(breaks_.begin(), breaks_.end(), t);
  return it == breaks_.end() ? std::numeric_limits<double>::infinity() : *it;
}

bool Profile::moving(double t, Axis axis) const {
  auto it = std::upper_bound(moves_.begin(), moves_.end(), t,
                             [](double tt, const Move& m) { return tt < m.t_start; });
  if (it == moves_.begin()) return false;
  const Move& m = *(it - 1);
  return m.axis == axis && t < m.t_end();
}

}  // namespace rins::rotation
