#include "rotation/encoder.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace rins::rotation {

double wrap_pi(double a) {
  constexpr double two_pi = 2.0 * std::numbers::pi;
  double r = std::fmod(a, two_pi);
  if (r > std::numbers::pi) r -= two_pi;
  if (r <= -std::numbers::pi) r += two_pi;
  return r;
}

namespace {
// The weights of end_derivative: the derivative is Σ w_i y_i (w has n entries).
void end_derivative_weights(const double* t, int n, double* w) {
  const int l = n - 1;
  w[l] = 0.0;
  for (int m = 0; m < l; ++m) w[l] += 1.0 / (t[l] - t[m]);
  for (int j = 0; j < l; ++j) {
    double num = 1.0, den = 1.0;
    for (int m = 0; m < n; ++m) {
      if (m == j) continue;
      den *= t[j] - t[m];
      if (m != l) num *= t[l] - t[m];
    }
    w[j] = num / den;
  }
}
}  // namespace

double end_derivative(const double* t, const double* y, int n) {
  double w[4];
  end_derivative_weights(t, n, w);
  double d = 0.0;
  for (int j = 0; j < n; ++j) d += w[j] * y[j];
  return d;
}

bool EncoderDifferentiator::push(double t, double enc_x, double enc_z, EncoderRates& out) {
  if (n_ == 0) {
    t_prev_ = t;
    ux_ = enc_x;
    uz_ = enc_z;
    rx_end_ = rz_end_ = 0.0;
    wx_prev_ = wz_prev_ = 0.0;
    dt_prev_ = 0.0;
    n_ = 1;
    nh_ = 1;
    ht_.setZero();
    hx_.setZero();
    hz_.setZero();
    ht_[3] = t;
    hx_[3] = enc_x;
    hz_[3] = enc_z;
    cx_end_ = cz_end_ = 0.0;
    return false;
  }
  const double dt = t - t_prev_;
  // shortest angular step: gimbal turns less than pi per sample
  const double ux = ux_ + wrap_pi(enc_x - wrap_pi(ux_));
  const double uz = uz_ + wrap_pi(enc_z - wrap_pi(uz_));
  const double wx = (ux - ux_) / dt, wz = (uz - uz_) / dt;
  out.dt = dt;
  out.mean_rate_x = wx;
  out.mean_rate_z = wz;
  out.rate_x_start = rx_end_;
  out.rate_z_start = rz_end_;
  out.at_end.theta_x = ux;
  out.at_end.theta_z = uz;
  if (n_ == 1) {
    // one interval seen: take the rate as constant over it
    out.at_end.rate_x = wx;
    out.at_end.rate_z = wz;
    out.at_end.accel_x = out.at_end.accel_z = 0.0;
    out.rate_x_start = wx;
    out.rate_z_start = wz;
  } else {
    // mean rates sit at the interval midpoints; extrapolate linearly to t
    const double span = 0.5 * (dt + dt_prev_);
    const double ax = (wx - wx_prev_) / span, az = (wz - wz_prev_) / span;
    out.at_end.accel_x = ax;
    out.at_end.accel_z = az;
    out.at_end.rate_x = wx + 0.5 * dt * ax;
    out.at_end.rate_z = wz + 0.5 * dt * az;
  }
  // cubic through the last four angles (relative to the newest, for conditioning)
  for (int i = 0; i < 3; ++i) {
    ht_[i] = ht_[i + 1];
    hx_[i] = hx_[i + 1];
    hz_[i] = hz_[i + 1];
  }
  ht_[3] = t;
  hx_[3] = ux;
  hz_[3] = uz;
  nh_ = std::min(nh_ + 1, 4);
  {
    const int off = 4 - nh_;
    double tt[4] = {}, yx[4] = {}, yz[4] = {};
    for (int i = 0; i < nh_; ++i) {
      tt[i] = ht_[off + i] - t;
      yx[i] = hx_[off + i] - ux;
      yz[i] = hz_[off + i] - uz;
    }
    double w[4];  // the same nodes for both gimbals
    end_derivative_weights(tt, nh_, w);
    out.cubic_rate_x = out.cubic_rate_z = 0.0;
    for (int i = 0; i < nh_; ++i) {
      out.cubic_rate_x += w[i] * yx[i];
      out.cubic_rate_z += w[i] * yz[i];
    }
    out.cubic_rate_x_start = nh_ == 2 ? out.cubic_rate_x : cx_end_;
    out.cubic_rate_z_start = nh_ == 2 ? out.cubic_rate_z : cz_end_;
    cx_end_ = out.cubic_rate_x;
    cz_end_ = out.cubic_rate_z;
  }
  rx_end_ = out.at_end.rate_x;
  rz_end_ = out.at_end.rate_z;
  wx_prev_ = wx;
  wz_prev_ = wz;
  dt_prev_ = dt;
  ux_ = ux;
  uz_ = uz;
  t_prev_ = t;
  n_ = 2;
  return true;
}

}  // namespace rins::rotation
