#include "nav/strapdown.hpp"

#include <cmath>
#include <numbers>

#include "rotation/kinematics.hpp"

namespace rins::nav {

using rotation::rotvec_to_quat;

Strapdown::Strapdown(const NavState& initial, const VerticalChannel& vertical)
    : state_(initial), vertical_(vertical) {
  prev_v_n_ = state_.v_n;
  refresh_earth();
  // vertical loop: δḣ = δv_U − k1 δh,  δv̇_U = (2g/R) δh − k2 δh → s² + k1 s + (k2 − 2g/R)
  const double w0 = 2.0 * std::numbers::pi / vertical_.loop_period_s;
  const double two_g_over_r = 2.0 * std::abs(g_n_.z()) / (std::sqrt(rm_ * rn_) + state_.position.height_m);
  k1_ = 2.0 * 0.7071067811865476 * w0;
  k2_ = w0 * w0 + two_g_over_r;
}

void Strapdown::refresh_earth() {
  const double lat = state_.position.lat_rad, h = state_.position.height_m;
  // re-evaluate GeographicLib only when the position has moved (~6 mm or 1 cm of height)
  if (std::abs(lat - cached_lat_) < 1e-9 && std::abs(h - cached_h_) < 1e-2) return;
  cached_lat_ = lat;
  cached_h_ = h;
  rm_ = models::earth::radius_meridian(lat);
  rn_ = models::earth::radius_transverse(lat);
  g_n_ = models::earth::gravity_n(lat, h);
  w_ie_n_ = models::earth::w_ie_n(lat);
  sin_lat_ = std::sin(lat);
  cos_lat_ = std::cos(lat);
}

// tan and cos of a latitude near the cached one, from the cache's sin and cos and the offset
// (rotation::sincos_offset; the offset is below 1e-9 rad between refreshes)
double Strapdown::tan_lat(double lat) const {
  const rotation::SinCos sc = rotation::sincos_offset({sin_lat_, cos_lat_}, lat - cached_lat_);
  return sc.s / sc.c;
}

double Strapdown::cos_lat(double lat) const {
  return rotation::sincos_offset({sin_lat_, cos_lat_}, lat - cached_lat_).c;
}

Eigen::Vector3d Strapdown::w_ie_s() const { return state_.q_s_n.conjugate() * w_ie_n_; }

void Strapdown::update(const CompensatedIncrement& inc) {
  const double dt = inc.dt;
  const Eigen::Vector3d& a = inc.dtheta;
  const Eigen::Vector3d& u = inc.dvel;
  const double lat = state_.position.lat_rad, h = state_.position.height_m;

  // velocity and rates at the middle of the interval (linear extrapolation)
  const Eigen::Vector3d v_mid = state_.v_n + 0.5 * (state_.v_n - prev_v_n_);
  const Eigen::Vector3d w_en = Eigen::Vector3d(-v_mid.y() / (rm_ + h), v_mid.x() / (rn_ + h),
                                               v_mid.x() * tan_lat(lat) / (rn_ + h));
  const Eigen::Vector3d zeta = (w_ie_n_ + w_en) * dt;  // rotation of n over the interval

  // rotation vector of s over the interval: two-sample coning
  Eigen::Vector3d phi = a;
  // velocity increment in s(t−dt): rotation, two-sample sculling, and the third-order term of
  // the attitude change inside the interval, ½∫θ×(θ×f), which first-order algorithms drop
  Eigen::Vector3d dv_s = u + 0.5 * a.cross(u) + (1.0 / 6.0) * a.cross(a.cross(u));
  if (have_prev_) {
    phi += (1.0 / 12.0) * prev_dtheta_.cross(a);
    dv_s += (1.0 / 12.0) * (prev_dtheta_.cross(u) + prev_dvel_.cross(a));
  }
  const Eigen::Vector3d dv_sf_n = state_.q_s_n * dv_s - 0.5 * zeta.cross(state_.q_s_n * dv_s);
  f_n_ = dv_sf_n / dt;
  const Eigen::Vector3d dv_cor = (g_n_ - (2.0 * w_ie_n_ + w_en).cross(v_mid)) * dt;

  const Eigen::Vector3d v_old = state_.v_n;
  Eigen::Vector3d v_new = v_old + dv_sf_n + dv_cor;

  // attitude: q(k) = q_{n(k-1)}^{n(k)} q(k-1) q_{s(k)}^{s(k-1)}
  state_.q_s_n = (rotvec_to_quat(-zeta) * state_.q_s_n * rotvec_to_quat(phi)).normalized();

  // vertical channel
  double dh_loop = 0.0;
  if (vertical_.mode == VerticalChannel::Mode::ReferenceHeight) {
    const double dh = h - vertical_.reference_height_m;
    v_new.z() -= k2_ * dh * dt;
    dh_loop = -k1_ * dh * dt;
  }
  const Eigen::Vector3d v_avg = 0.5 * (v_old + v_new);
  state_.position.height_m = h + v_avg.z() * dt + dh_loop;
  const double h_mid = 0.5 * (h + state_.position.height_m);
  state_.position.lat_rad = lat + v_avg.y() / (rm_ + h_mid) * dt;
  const double lat_mid = 0.5 * (lat + state_.position.lat_rad);
  state_.position.lon_rad += v_avg.x() / ((rn_ + h_mid) * cos_lat(lat_mid)) * dt;

  prev_v_n_ = v_old;
  state_.v_n = v_new;
  state_.t = inc.t;
  prev_dtheta_ = a;
  prev_dvel_ = u;
  have_prev_ = true;
  refresh_earth();
}

Strapdown::Snapshot Strapdown::snapshot() const {
  return {state_, vertical_, have_prev_, prev_dtheta_, prev_dvel_, prev_v_n_, f_n_, cached_lat_, cached_h_, rm_, rn_, g_n_,
          w_ie_n_, k1_, k2_};
}

void Strapdown::restore(const Snapshot& s) {
  state_ = s.state;
  vertical_ = s.vertical;
  have_prev_ = s.have_prev;
  prev_dtheta_ = s.prev_dtheta;
  prev_dvel_ = s.prev_dvel;
  prev_v_n_ = s.prev_v_n;
  f_n_ = s.f_n;
  cached_lat_ = s.cached_lat;
  cached_h_ = s.cached_h;
  rm_ = s.rm;
  rn_ = s.rn;
  g_n_ = s.g_n;
  w_ie_n_ = s.w_ie_n;
  sin_lat_ = std::sin(cached_lat_);  // derived from the cache, as refresh_earth() does
  cos_lat_ = std::cos(cached_lat_);
  k1_ = s.k1;
  k2_ = s.k2;
}

}  // namespace rins::nav
