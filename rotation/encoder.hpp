#pragma once
// Gimbal rates and angular accelerations derived from encoder samples (the paper computes the
// angular acceleration alpha from encoder data, §4.2). Causal: uses the current and past samples.

#include <Eigen/Core>

#include "rotation/scheme.hpp"

namespace rins::rotation {

/// Wrap an angle to (-pi, pi].
double wrap_pi(double a);

/// What the differentiator knows about the interval (t_prev, t]: exact mean rates over the
/// interval (from encoder increments) and estimates at its end.
struct EncoderRates {
  double dt = 0.0;
  double mean_rate_x = 0.0, mean_rate_z = 0.0;   ///< (theta(t) - theta(t_prev)) / dt, rad/s
  GimbalState at_end;                            ///< angles (unwrapped), rate and accel estimates at t
  double rate_x_start = 0.0, rate_z_start = 0.0; ///< rate estimates at t_prev (the previous at_end)
  /// Rates at t from the cubic through the last four encoder angles (fewer at the start), exact
  /// also in a jerk phase of an S-curve; and those at t_prev (the previous ones), rad/s.
  double cubic_rate_x = 0.0, cubic_rate_z = 0.0;
  double cubic_rate_x_start = 0.0, cubic_rate_z_start = 0.0;
};

/// Derivative at the last node of the polynomial through (t_i, y_i), i = 0 … n − 1 (n = 2 … 4).
double end_derivative(const double* t, const double* y, int n);

class EncoderDifferentiator {
 public:
  /// Feed one encoder sample (angles may be wrapped to (-pi, pi]). The first call only primes.
  /// Returns false on the first sample (no interval yet).
  bool push(double t, double enc_x, double enc_z, EncoderRates& out);
  void reset() { n_ = 0; }

  /// Everything the differentiator remembers, to save and restore it exactly.
  struct Snapshot {
    int n = 0;
    double t_prev = 0.0, ux = 0.0, uz = 0.0, wx_prev = 0.0, wz_prev = 0.0, dt_prev = 0.0, rx_end = 0.0, rz_end = 0.0;
    int nh = 0;
    Eigen::Vector4d ht = Eigen::Vector4d::Zero(), hx = Eigen::Vector4d::Zero(), hz = Eigen::Vector4d::Zero();
    double cx_end = 0.0, cz_end = 0.0;
  };
  Snapshot snapshot() const {
    return {n_, t_prev_, ux_, uz_, wx_prev_, wz_prev_, dt_prev_, rx_end_, rz_end_, nh_, ht_, hx_, hz_, cx_end_, cz_end_};
  }
  void restore(const Snapshot& s) {
    n_ = s.n;
    t_prev_ = s.t_prev;
    ux_ = s.ux;
    uz_ = s.uz;
    wx_prev_ = s.wx_prev;
    wz_prev_ = s.wz_prev;
    dt_prev_ = s.dt_prev;
    rx_end_ = s.rx_end;
    rz_end_ = s.rz_end;
    nh_ = s.nh;
    ht_ = s.ht;
    hx_ = s.hx;
    hz_ = s.hz;
    cx_end_ = s.cx_end;
    cz_end_ = s.cz_end;
  }

 private:
  int n_ = 0;
  double t_prev_ = 0.0;
  double ux_ = 0.0, uz_ = 0.0;        // unwrapped angles at t_prev
  double wx_prev_ = 0.0, wz_prev_ = 0.0;  // mean rates of the previous interval
  double dt_prev_ = 0.0;
  double rx_end_ = 0.0, rz_end_ = 0.0;    // rate estimates at t_prev
  int nh_ = 0;                            // samples in the history (up to 4)
  Eigen::Vector4d ht_ = Eigen::Vector4d::Zero(), hx_ = Eigen::Vector4d::Zero(), hz_ = Eigen::Vector4d::Zero();  // oldest first
  double cx_end_ = 0.0, cz_end_ = 0.0;    // cubic rate estimates at t_prev
};

}  // namespace rins::rotation
