#pragma once
// Strapdown mechanization in ENU (docs/DESIGN.md §3.1). Attitude q_s^n, velocity of O, geodetic
// position; Earth and transport rate; gravity from GeographicLib. Increment algorithms: two-
// sample coning, rotation + two-sample sculling and the third-order term of the attitude change
// within an interval (accuracy on the paper's flips: docs/VALIDATION.md, nav). Vertical channel:
// a second-order loop on a reference height (the stationary base), or free.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "models/earth.hpp"
#include "nav/compensation.hpp"

namespace rins::nav {

struct NavState {
  double t = 0.0;
  Eigen::Quaterniond q_s_n = Eigen::Quaterniond::Identity();  ///< s → n (ENU)
  Eigen::Vector3d v_n = Eigen::Vector3d::Zero();              ///< velocity of O, ENU, m/s
  models::Geodetic position;
};

struct VerticalChannel {
  enum class Mode { ReferenceHeight, Free } mode = Mode::ReferenceHeight;
  double reference_height_m = 0.0;
  double loop_period_s = 100.0;  ///< natural period of the damping loop (damping ratio 0.707)
};

class Strapdown {
 public:
  Strapdown(const NavState& initial, const VerticalChannel& vertical);

  /// Advance by one compensated increment (its t must be state().t + dt).
  void update(const CompensatedIncrement& inc);

  const NavState& state() const { return state_; }
  /// Overwrite the state (closed-loop feedback); keeps the increment history.
  void set_state(const NavState& s) { state_ = s; refresh_earth(); }
  const VerticalChannel& vertical() const { return vertical_; }
  /// Earth rate in s at the current attitude (for the lever-arm terms).
  Eigen::Vector3d w_ie_s() const;
  /// Gains of the vertical loop (zero when free): δḣ = δv_U − k1 δh, δv̇_U = … − k2 δh.
  double vertical_k1() const { return vertical_.mode == VerticalChannel::Mode::Free ? 0.0 : k1_; }
  double vertical_k2() const { return vertical_.mode == VerticalChannel::Mode::Free ? 0.0 : k2_; }
  /// Specific force in n of the last update (m/s^2), for error models.
  const Eigen::Vector3d& f_n() const { return f_n_; }

  /// Everything the mechanization holds: the state, the vertical channel and its gains, the
  /// previous increments and the Earth cache, to save and restore it exactly.
  struct Snapshot {
    NavState state;
    VerticalChannel vertical;
    bool have_prev = false;
    Eigen::Vector3d prev_dtheta = Eigen::Vector3d::Zero(), prev_dvel = Eigen::Vector3d::Zero();
    Eigen::Vector3d prev_v_n = Eigen::Vector3d::Zero(), f_n = Eigen::Vector3d::Zero();
    double cached_lat = 0.0, cached_h = 0.0, rm = 0.0, rn = 0.0;
    Eigen::Vector3d g_n = Eigen::Vector3d::Zero(), w_ie_n = Eigen::Vector3d::Zero();
    double k1 = 0.0, k2 = 0.0;
  };
  Snapshot snapshot() const;
  /// Overwrite everything with `s` (no Earth re-evaluation: the cache is taken as saved).
  void restore(const Snapshot& s);

 private:
  void refresh_earth();
  double tan_lat(double lat) const;  ///< tan and cos of a latitude near the cached one
  double cos_lat(double lat) const;

  NavState state_;
  VerticalChannel vertical_;
  bool have_prev_ = false;
  Eigen::Vector3d prev_dtheta_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d prev_dvel_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d prev_v_n_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d f_n_ = Eigen::Vector3d::Zero();
  // Earth quantities at the current position, refreshed when it moves
  double cached_lat_ = 1e9, cached_h_ = 1e9;
  double rm_ = 0.0, rn_ = 0.0;
  Eigen::Vector3d g_n_ = Eigen::Vector3d::Zero(), w_ie_n_ = Eigen::Vector3d::Zero();
  double sin_lat_ = 0.0, cos_lat_ = 1.0;
  double k1_ = 0.0, k2_ = 0.0;
};

}  // namespace rins::nav
