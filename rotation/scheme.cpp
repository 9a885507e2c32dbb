#include "rotation/scheme.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace rins::rotation {

const char* axis_name(Axis axis) { return axis == Axis::X ? "x" : "z"; }

const char* shape_name(TurnShape shape) { return shape == TurnShape::SCurve ? "s_curve" : "trapezoid"; }

namespace {

bool lagged_or_smooth(const Servo& s) { return s.shape != TurnShape::Trapezoid || s.time_constant_s > 0.0; }

// The kinks of one move's commanded angle, times relative to its start: the trapezoid's four
// acceleration steps, or for an S-curve each step averaged over the jerk time (two jerk steps).
int move_kinks(const Profile::Move& m, Profile::Kink out[8]) {
  const Trapezoid& tr = m.shape;
  const double a = m.sign * tr.accel;
  const double times[4] = {0.0, tr.t_ramp, tr.t_ramp + tr.t_cruise, tr.duration()};
  const double steps[4] = {a, -a, -a, a};
  if (tr.angle == 0.0) return 0;
  int n = 0;
  for (int i = 0; i < 4; ++i) {
    if (m.jerk_time > 0.0) {
      out[n++] = {times[i], steps[i] / m.jerk_time, 3};
      out[n++] = {times[i] + m.jerk_time, -steps[i] / m.jerk_time, 3};
    } else {
      out[n++] = {times[i], steps[i], 2};
    }
  }
  return n;
}

// Response of the lag τ ẏ + y = x to x(u) = u_+^n / n! (both at rest before u = 0) and its first
// two derivatives, at u >= 0: y_n(u) = Σ_{m=0}^{n} (−τ)^{n−m} u^m/m! − (−τ)^n e^{−u/τ}, and
// y_n^{(j)} = y_{n−j}. τ = 0: the command itself.
void kink_response(int n, double tau, double u, double out[3]) {
  const double e = tau > 0.0 ? std::exp(-u / tau) : 0.0;
  const double pw[4] = {1.0, -tau, tau * tau, -tau * tau * tau};  // (−τ)^k
  for (int j = 0; j < 3; ++j) {
    const int k = n - j;  // y_n^{(j)} = y_k
    double sum = 0.0, um = 1.0;  // um = u^m / m!
    for (int m = 0; m <= k; ++m) {
      if (m > 0) um *= u / m;
      sum += pw[k - m] * um;
    }
    out[j] = sum - pw[k] * e;
  }
}

}  // namespace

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
    : servo_(scheme.servo), duration_s_(duration_s), theta_x0_(theta_x0), theta_z0_(theta_z0) {
  const Servo& sv = scheme.servo;
  if (!(sv.time_constant_s >= 0.0) || !std::isfinite(sv.time_constant_s))
    throw std::invalid_argument("rotation scheme '" + scheme.name + "': servo time constant must be finite and >= 0");
  if (sv.shape == TurnShape::SCurve && (!(sv.jerk_time_s > 0.0) || !std::isfinite(sv.jerk_time_s)))
    throw std::invalid_argument("rotation scheme '" + scheme.name + "': the jerk time of an S-curve must be > 0");
  const double jerk_time = sv.shape == TurnShape::SCurve ? sv.jerk_time_s : 0.0;
  const double settle = kSettleTau * sv.time_constant_s;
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
    cycle += Trapezoid::make(std::abs(s.angle_rad), s.rate_rad_s, s.accel_rad_s2).duration() + jerk_time + s.dwell_s;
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
    breaks_.reserve((jerk_time > 0.0 ? 8 : 4) * static_cast<std::size_t>(turns));
  }

  double t = scheme.start_dwell_s;
  double tx = theta_x0, tz = theta_z0;
  for (int pass = 0; !scheme.segments.empty() && t < duration_s && (scheme.repeat == 0 || pass < scheme.repeat); ++pass) {
    for (const Segment& s : scheme.segments) {
      if (t >= duration_s) break;
      Move m{s.axis, t, s.angle_rad >= 0.0 ? 1.0 : -1.0,
             Trapezoid::make(std::abs(s.angle_rad), s.rate_rad_s, s.accel_rad_s2), s.dwell_s, tx, tz,
             jerk_time, settle};
      (s.axis == Axis::X ? moves_x_ : moves_z_).push_back(moves_.size());
      moves_.push_back(m);
      if (jerk_time > 0.0) {
        Kink k[8];
        const int n = move_kinks(m, k);
        for (int i = 0; i < n; ++i) breaks_.push_back(m.t_start + k[i].t);
      } else {
        breaks_.push_back(m.t_start);
        breaks_.push_back(m.t_start + m.shape.t_ramp);
        breaks_.push_back(m.t_start + m.shape.t_ramp + m.shape.t_cruise);
        breaks_.push_back(m.t_end());
      }
      (s.axis == Axis::X ? tx : tz) += s.angle_rad;
      t = m.t_end() + s.dwell_s;
    }
  }
  std::sort(breaks_.begin(), breaks_.end());
  breaks_.erase(std::unique(breaks_.begin(), breaks_.end()), breaks_.end());
}

void Profile::axis_state(Axis axis, double t, double& theta, double& rate, double& accel) const {
  const std::vector<std::size_t>& idx = axis == Axis::X ? moves_x_ : moves_z_;
  rate = accel = 0.0;
  // the last move of this axis that started at or before t
  auto it = std::upper_bound(idx.begin(), idx.end(), t,
                             [&](double tt, std::size_t i) { return tt < moves_[i].t_start; });
  if (it == idx.begin()) {
    theta = axis == Axis::X ? theta_x0_ : theta_z0_;
    return;
  }
  auto theta0 = [&](const Move& m) { return axis == Axis::X ? m.theta_x0 : m.theta_z0; };
  const Move& last = moves_[*(it - 1)];
  if (t >= last.t_settled()) {
    theta = theta0(last) + last.sign * last.shape.angle;
    return;
  }
  // earlier moves whose lag has not settled yet (a short dwell) still contribute their tails
  auto first = it - 1;
  while (first != idx.begin() && t < moves_[*(first - 1)].t_settled()) --first;
  theta = theta0(moves_[*first]);
  const double tau = servo_.time_constant_s;
  for (auto m_it = first; m_it != it; ++m_it) {
    const Move& m = moves_[*m_it];
    Kink k[8];
    const int n = move_kinks(m, k);
    for (int i = 0; i < n; ++i) {
      const double u = t - (m.t_start + k[i].t);
      if (u < 0.0) continue;  // not sorted when the cruise is shorter than the jerk time
      double y[3];
      kink_response(k[i].n, tau, u, y);
      theta += k[i].c * y[0];
      rate += k[i].c * y[1];
      accel += k[i].c * y[2];
    }
  }
}

GimbalState Profile::at(double t) const {
  GimbalState g;
  if (lagged_or_smooth(servo_)) {
    axis_state(Axis::X, t, g.theta_x, g.rate_x, g.accel_x);
    axis_state(Axis::Z, t, g.theta_z, g.rate_z, g.accel_z);
    return g;
  }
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

double Profile::next_cut(double t) const {
  double next = next_breakpoint(t);
  const double tau = servo_.time_constant_s;
  if (!(tau > 0.0)) return next;
  constexpr int kLo = -2, kHi = 5;  // cuts at τ/4 … 32τ after a kink
  const double reach = tau * std::ldexp(1.0, kHi);
  for (auto it = std::upper_bound(breaks_.begin(), breaks_.end(), t - reach); it != breaks_.end() && *it <= t; ++it)
    for (int i = kLo; i <= kHi; ++i) {
      const double c = *it + tau * std::ldexp(1.0, i);
      if (c > t) {
        next = std::min(next, c);
        break;
      }
    }
  return next;
}

bool Profile::moving(double t, Axis axis) const {
  const std::vector<std::size_t>& idx = axis == Axis::X ? moves_x_ : moves_z_;
  auto it = std::upper_bound(idx.begin(), idx.end(), t,
                             [&](double tt, std::size_t i) { return tt < moves_[i].t_start; });
  if (it == idx.begin()) return false;
  return t < moves_[*(it - 1)].t_settled();
}

}  // namespace rins::rotation
