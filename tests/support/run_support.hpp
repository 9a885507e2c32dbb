#pragma once
// Shared helpers for the physics tests: load a shipped scenario, strip it to the effect under
// test, and run the truth simulator with free-inertial navigation, sample by sample.

#include <cmath>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/QR>

#include "config/scenario.hpp"
#include "filter/calibration_filter.hpp"
#include "filter/layout_ops.hpp"
#include "models/geodesy.hpp"
#include "models/simulator.hpp"
#include "nav/alignment.hpp"
#include "nav/navigator.hpp"
#include "rotation/scheme.hpp"
#include "models/units.hpp"

namespace rins::test {


inline config::Scenario load_shipped(const std::string& name) {
  return config::load_scenario(std::string(RINS_SOURCE_DIR) + "/config/" + name + ".yaml");
}

/// Ideal sensors: no noise, truth = prior = all zero except what the caller sets afterwards.
inline void make_ideal(config::Scenario& s) {
  s.sim.noise = models::ImuNoise{};
  s.sim.truth = models::ImuParameters{};
  s.prior = models::ImuParameters{};
  s.sim.bump = models::BaseMotion{};
  s.nav.initial = config::InitialConditions{};
}

/// One epoch seen by the observer of run_free_ins.
struct Epoch {
  const models::ImuSample& sample;
  const models::TruthState& truth;
  const nav::NavState& nav;
  const nav::Navigator& navigator;
};

/// Simulate the scenario and navigate it with `s.prior`; the observer sees every epoch.
inline void run_free_ins(const config::Scenario& s, const std::function<void(const Epoch&)>& observe) {
  models::Simulator sim(s.sim);
  nav::NavState x0;
  x0.t = 0.0;
  x0.q_s_n = nav::perturb_attitude(sim.initial_truth().q_s_n, s.nav.initial.attitude_error_rad);
  x0.v_n = sim.initial_truth().v_n + s.nav.initial.velocity_error_m_s;
  x0.position = s.sim.site.position;
  nav::Navigator navigator(x0, sim.initial_sample(), s.prior, s.nav.vertical);
  models::ImuSample sample;
  models::TruthState truth;
  while (sim.next(sample, truth)) {
    navigator.push(sample);
    observe(Epoch{sample, truth, navigator.state(), navigator});
  }
}

/// Horizontal position error (m, E and N) of a computed position against the truth.
inline Eigen::Vector2d horizontal_position_error(const models::Geodetic& p, const models::Geodetic& t) {
  return models::position_difference_enu(p, t).head<2>();
}

/// Least squares y ≈ X c for small dense problems.
inline Eigen::VectorXd least_squares(const Eigen::MatrixXd& X, const Eigen::VectorXd& y) {
  return X.colPivHouseholderQr().solve(y);
}

}  // namespace rins::test

namespace rins::test {

/// One epoch seen by the observer of run_calibration.
struct FilterEpoch {
  const models::ImuSample& sample;
  const models::TruthState& truth;
  const filter::CalibrationFilter& filter;
};

/// Initial navigation state of a scenario: the truth perturbed by nav.initial.
inline nav::NavState initial_state(const config::Scenario& s, const models::Simulator& sim) {
  nav::NavState x0;
  x0.t = sim.initial_sample().t;
  x0.q_s_n = nav::perturb_attitude(sim.initial_truth().q_s_n, s.nav.initial.attitude_error_rad);
  x0.v_n = sim.initial_truth().v_n + s.nav.initial.velocity_error_m_s;
  x0.position = s.sim.site.position;
  return x0;
}

struct CalibrationRun {
  filter::Estimate first, final;
  filter::FilterStats stats;
  models::TruthState truth;  ///< at the end
  std::string health;
};

/// Simulate the scenario and run the online calibration filter over it.
inline CalibrationRun run_calibration(const config::Scenario& s,
                                      const std::function<void(const FilterEpoch&)>& observe = {}) {
  models::Simulator sim(s.sim);
  filter::CalibrationFilter f(s.filter, initial_state(s, sim), sim.initial_sample(), s.prior, s.sim.site.position);
  CalibrationRun run;
  run.first = f.estimate();
  models::ImuSample sample;
  models::TruthState truth;
  while (sim.next(sample, truth)) {
    filter::push_or_throw(f, sample);
    if (observe) observe(FilterEpoch{sample, truth, f});
  }
  run.final = f.estimate();
  run.stats = f.stats();
  run.truth = truth;
  run.health = f.health_message();
  return run;
}

/// Errors (estimate − truth) of the calibration states, SI, in layout order (indices kNav..kSize).
inline filter::Vector calibration_errors(const filter::Estimate& e, const models::ImuParameters& truth,
                                         const models::TruthState& t) {
  using L = filter::DefaultLayout;
  filter::Vector err = filter::Vector::Zero();
  const models::ImuParameters& c = e.calibration;
  filter::seg<L::gyro_bias>(err) = c.gyro_bias - t.gyro_bias_s;
  filter::seg<L::accel_bias>(err) = c.accel_bias - t.accel_bias_s;
  err[L::dbeta.idx] = c.install.beta_ax - truth.install.beta_ax;
  err[L::dbeta.idx + 1] = c.install.beta_ay - truth.install.beta_ay;
  filter::seg<L::lever_y>(err) = (c.lever_arm[1] - truth.lever_arm[1]).tail<2>();
  filter::seg<L::lever_z>(err) = (c.lever_arm[2] - truth.lever_arm[2]).tail<2>();
  return err;
}

}  // namespace rins::test

namespace rins::test {

/// The velocity error of one one-way Z turn at cruise rate, fitted as paper Eq 21 with the
/// encoder angle: v = A sin θz + B cos θz + C t + D (for E and N).
struct CruisePass {
  bool z_down = false;
  std::vector<double> t, theta_z, v_e, v_n;
  /// {A_E, B_E, A_N, B_N}
  Eigen::Vector4d harmonic() const {
    const int n = static_cast<int>(t.size());
    Eigen::MatrixXd X(n, 4);
    Eigen::VectorXd ye(n), yn(n);
    for (int i = 0; i < n; ++i) {
      X.row(i) << std::sin(theta_z[i]), std::cos(theta_z[i]), t[i] - t[0], 1.0;
      ye[i] = v_e[i];
      yn[i] = v_n[i];
    }
    const Eigen::VectorXd ce = least_squares(X, ye), cn = least_squares(X, yn);
    return {ce[0], ce[1], cn[0], cn[1]};
  }
  double amplitude() const {
    const Eigen::Vector4d h = harmonic();
    return std::max(std::hypot(h[0], h[1]), std::hypot(h[2], h[3]));
  }
};

/// What a free-inertial run shows of the paper's velocity signatures (Figs 7–8, 12–13).
struct VelocitySignatures {
  std::vector<CruisePass> passes;            ///< every one-way Z turn at cruise rate (≥ 200 samples)
  std::vector<Eigen::Vector3d> flip_steps;   ///< velocity stage (ENU) of each X flip, see below
};

/// The stage of a flip is the step of the velocity error between the rest periods before and
/// after it, v = a + b t + c·[t > flip]: the local trend (Schuler motion driven by the tilt,
/// which free-inertial navigation accumulates from angle random walk) is not counted as a stage.
inline VelocitySignatures velocity_signatures(const config::Scenario& s, double rest_s = 5.0) {
  VelocitySignatures out;
  const rotation::Profile profile(s.sim.scheme, s.sim.duration_s);
  struct Flip { double t0, t1; std::vector<double> t; std::vector<Eigen::Vector3d> v; };
  std::vector<Flip> flips;
  for (const auto& m : profile.moves())
    if (m.axis == rotation::Axis::X && m.t_end() + rest_s < s.sim.duration_s) flips.push_back({m.t_start, m.t_end(), {}, {}});
  const double cruise = std::abs(s.sim.scheme.segments.empty() ? 0.0 : s.sim.scheme.segments.front().rate_rad_s);
  double last_rate = 0.0;
  run_free_ins(s, [&](const Epoch& e) {
    const Eigen::Vector3d dv = e.nav.v_n - e.truth.v_n;
    const double t = e.sample.t;
    for (Flip& f : flips)
      if ((t >= f.t0 - rest_s && t <= f.t0) || (t >= f.t1 && t <= f.t1 + rest_s)) {
        f.t.push_back(t);
        f.v.push_back(dv);
      }
    const auto& g = e.truth.gimbal;
    const bool at_cruise = std::abs(std::abs(g.rate_z) - cruise) < 1e-9 && g.rate_x == 0.0;
    if (!at_cruise) {
      last_rate = 0.0;
      return;
    }
    if (g.rate_z != last_rate) {
      out.passes.push_back(CruisePass{std::cos(g.theta_x) < 0.0, {}, {}, {}, {}});
      last_rate = g.rate_z;
    }
    CruisePass& p = out.passes.back();
    p.t.push_back(t);
    p.theta_z.push_back(g.theta_z);
    p.v_e.push_back(dv.x());
    p.v_n.push_back(dv.y());
  });
  std::erase_if(out.passes, [](const CruisePass& p) { return p.t.size() < 200; });
  for (const Flip& f : flips) {
    const int n = static_cast<int>(f.t.size());
    Eigen::MatrixXd X(n, 3);
    Eigen::MatrixXd Y(n, 3);
    for (int i = 0; i < n; ++i) {
      X.row(i) << 1.0, f.t[i] - f.t0, f.t[i] > f.t0 ? 1.0 : 0.0;
      Y.row(i) = f.v[i].transpose();
    }
    const Eigen::MatrixXd c = X.colPivHouseholderQr().solve(Y);
    out.flip_steps.push_back(c.row(2).transpose());
  }
  return out;
}

/// A whole run of the layout-L filter over the scenario's simulation: the estimate at the start
/// and at the end, the final covariance, the statistics and the last truth sample.
template <class L>
struct LayoutRun {
  filter::EstimateT<L> first, final;
  filter::StateMatrix<L> P;
  filter::FilterStats stats;
  models::TruthState truth;
};

template <class L>
LayoutRun<L> run_layout(const config::Scenario& s) {
  models::Simulator sim(s.sim);
  filter::CalibrationFilterT<L> f(s.filter, initial_state(s, sim), sim.initial_sample(), s.prior, s.sim.site.position);
  LayoutRun<L> r;
  r.first = f.estimate();
  models::ImuSample sample;
  while (sim.next(sample, r.truth)) filter::push_or_throw(f, sample);
  r.final = f.estimate();
  r.P = f.covariance();
  r.stats = f.stats();
  return r;
}

/// estimate − truth of every calibration state of L (SI, layout order); the biases against the
/// truth's current total (bias instability included).
template <class L>
filter::CalibrationVectorT<L> layout_errors(const LayoutRun<L>& r, const models::ImuParameters& truth) {
  models::ImuParameters t = truth;
  t.gyro_bias = r.truth.gyro_bias_s;
  t.accel_bias = r.truth.accel_bias_s;
  return filter::parameters_of<L>(r.final.calibration) - filter::parameters_of<L>(t);
}

/// Issue 9's accuracy target of a calibration state on the full-size scenario, SI; 0: none (gyro
/// drift, scale factors).
inline double full_size_target(const filter::CalState& c) {
  switch (c.q) {
    case filter::Quantity::InstallAngle: return (c.i < 2 ? 0.1 : 1.0) * units::kArcsecToRad;
    case filter::Quantity::LeverArm: return 0.3 * units::kMmToM;
    case filter::Quantity::AccelBias: return 1.0 * units::kMicroGToMPerS2;
    default: return 0.0;
  }
}

}  // namespace rins::test

