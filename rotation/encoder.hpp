#pragma once
// Gimbal rates and angular accelerations derived from encoder samples (the paper computes the
// angular acceleration alpha from encoder data, §4.2). Causal: uses the current and past samples.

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
};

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
  };
  Snapshot snapshot() const { return {n_, t_prev_, ux_, uz_, wx_prev_, wz_prev_, dt_prev_, rx_end_, rz_end_}; }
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
  }

 private:
  int n_ = 0;
  double t_prev_ = 0.0;
  double ux_ = 0.0, uz_ = 0.0;        // unwrapped angles at t_prev
  double wx_prev_ = 0.0, wz_prev_ = 0.0;  // mean rates of the previous interval
  double dt_prev_ = 0.0;
  double rx_end_ = 0.0, rz_end_ = 0.0;    // rate estimates at t_prev
};

}  // namespace rins::rotation
