#include "filter/calibration_filter.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "models/earth.hpp"
#include "models/geodesy.hpp"
#include "rotation/kinematics.hpp"

namespace rins::filter {

using L = DefaultLayout;

void validate(const FilterConfig& c) {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("filter: ") + what);
  };
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  const ProcessNoise& n = c.noise;
  need(nonneg(n.gyro_arw) && nonneg(n.accel_vrw) && nonneg(n.gyro_bias_rw) && nonneg(n.accel_bias_rw) &&
           nonneg(n.dbeta_rw) && nonneg(n.lever_arm_rw) && nonneg(n.position_rw),
       "process noise densities must be finite and >= 0");
  const InitialSigma& s = c.initial;
  need((s.attitude.array() > 0).all() && (s.velocity.array() > 0).all() && (s.position.array() > 0).all() &&
           (s.gyro_bias.array() > 0).all() && (s.accel_bias.array() > 0).all() && pos(s.dbeta) && pos(s.lever_arm) &&
           s.attitude.allFinite() && s.velocity.allFinite() && s.position.allFinite() && s.gyro_bias.allFinite() &&
           s.accel_bias.allFinite(),
       "initial sigmas must be finite and > 0");
  need(nonneg(c.propagation_rate_hz), "propagation_rate_hz must be >= 0");
  need(nonneg(c.zupt_rate_hz), "zupt_rate_hz must be >= 0");
  need(pos(c.zupt_sigma_m_s), "zupt_sigma must be > 0");
  need(nonneg(c.gate_chi2), "gate_chi2 must be >= 0");
  need(nonneg(c.zupt_skip_accel_jump_rad_s2), "zupt_skip_accel_jump must be >= 0");
  need(pos(c.position_sigma_m), "position_sigma must be > 0");
  need(pos(c.vertical_loop_period_s), "vertical_loop_period_s must be > 0");
}

Matrix initial_covariance(const FilterConfig& cfg) {
  Vector sd;
  seg<L::att>(sd) = cfg.initial.attitude;
  seg<L::vel>(sd) = cfg.initial.velocity;
  seg<L::pos>(sd) = cfg.initial.position;
  seg<L::gyro_bias>(sd) = cfg.initial.gyro_bias;
  seg<L::accel_bias>(sd) = cfg.initial.accel_bias;
  seg<L::dbeta>(sd).setConstant(cfg.initial.dbeta);
  seg<L::lever_y>(sd).setConstant(cfg.initial.lever_arm);
  seg<L::lever_z>(sd).setConstant(cfg.initial.lever_arm);
  return sd.cwiseAbs2().asDiagonal();
}

Vector continuous_noise(const FilterConfig& cfg) {
  const ProcessNoise& n = cfg.noise;
  Vector q = Vector::Zero();
  seg<L::att>(q).setConstant(n.gyro_arw * n.gyro_arw);
  seg<L::vel>(q).setConstant(n.accel_vrw * n.accel_vrw);
  seg<L::pos>(q).setConstant(n.position_rw * n.position_rw);
  seg<L::gyro_bias>(q).setConstant(n.gyro_bias_rw * n.gyro_bias_rw);
  seg<L::accel_bias>(q).setConstant(n.accel_bias_rw * n.accel_bias_rw);
  seg<L::dbeta>(q).setConstant(n.dbeta_rw * n.dbeta_rw);
  seg<L::lever_y>(q).setConstant(n.lever_arm_rw * n.lever_arm_rw);
  seg<L::lever_z>(q).setConstant(n.lever_arm_rw * n.lever_arm_rw);
  return q;
}

void apply_correction(const Vector& dx, nav::NavState& x, models::ImuParameters& c) {
  // C_true = exp([φ]×) C_computed
  x.q_s_n = (rotation::rotvec_to_quat(seg<L::att>(dx)) * x.q_s_n).normalized();
  x.v_n -= seg<L::vel>(dx);
  x.position = models::offset_position(x.position, -seg<L::pos>(dx));
  c.gyro_bias += seg<L::gyro_bias>(dx);
  c.accel_bias += seg<L::accel_bias>(dx);
  c.install.beta_ax += dx[L::dbeta.idx];
  c.install.beta_ay += dx[L::dbeta.idx + 1];
  c.lever_arm[1].y() += dx[L::lever_y.idx];
  c.lever_arm[1].z() += dx[L::lever_y.idx + 1];
  c.lever_arm[2].y() += dx[L::lever_z.idx];
  c.lever_arm[2].z() += dx[L::lever_z.idx + 1];
}

namespace {
nav::VerticalChannel vertical_of(const FilterConfig& c, const models::Geodetic& site) {
  nav::VerticalChannel v;
  v.mode = c.damp_vertical ? nav::VerticalChannel::Mode::ReferenceHeight : nav::VerticalChannel::Mode::Free;
  v.reference_height_m = site.height_m;
  v.loop_period_s = c.vertical_loop_period_s;
  return v;
}
}  // namespace

CalibrationFilter::CalibrationFilter(const FilterConfig& cfg, const nav::NavState& initial,
                                     const models::ImuSample& first, const models::ImuParameters& prior,
                                     const models::Geodetic& site)
    : cfg_((validate(cfg), cfg)),
      prior_(prior),
      site_(site),
      nav_(initial, first, prior, vertical_of(cfg, site)),
      t_last_(first.t) {
  P_ = initial_covariance(cfg);
  dx_.setZero();
  steps_ = ErrorStepBuilder(continuous_noise(cfg));
  comp_terms_ = compensation_terms(prior);
  C_prev_ = initial.q_s_n.toRotationMatrix();
  earth_ = models::earth::local(initial.position.lat_rad, initial.position.height_m);
}

void CalibrationFilter::push(const models::ImuSample& s) {
  const bool finite = std::isfinite(s.t) && s.dtheta.allFinite() && s.dvel.allFinite() &&
                      std::isfinite(s.enc_x) && std::isfinite(s.enc_z);
  if (!finite) throw std::invalid_argument("calibration filter: sample at t = " + std::to_string(s.t) + " has a non-finite value");
  if (!(s.t > t_last_))
    throw std::invalid_argument("calibration filter: time does not increase (" + std::to_string(s.t) + " after " +
                                std::to_string(t_last_) + ")");
  gimbal_before_ = nav_.last_encoder().at_end;  // of the previous sample (zero before the first)
  nav_.push(s);
  const double dt = s.t - t_last_;
  t_last_ = s.t;
  ++stats_.samples;

  // integrate the rotating blocks of F over the sample (trapezoidal attitude)
  const Eigen::Matrix3d C_now = nav_.state().q_s_n.toRotationMatrix();
  const nav::CompensatedIncrement& inc = nav_.last_increment();
  const nav::IntervalMotion& m = nav_.last_motion();
  ErrorModelPoint p;
  p.C_s_n = 0.5 * (C_prev_ + C_now);
  p.f_s = inc.dvel / dt;
  p.w_is_s = m.w_mean;
  p.dw_is_s = (m.w_end - m.w_start) / dt;
  p.compensation = &comp_terms_;
  steps_.accumulate(p, dt);
  C_prev_ = C_now;

  const double prop_period = cfg_.propagation_rate_hz > 0.0 ? 1.0 / cfg_.propagation_rate_hz : 0.0;
  const double zupt_period = cfg_.zupt_rate_hz > 0.0 ? 1.0 / cfg_.zupt_rate_hz : 0.0;
  since_zupt_ += dt;
  const bool due_zupt = since_zupt_ >= zupt_period - 1e-9;
  const bool due_prop = steps_.elapsed() >= prop_period - 1e-9;
  if (due_prop || due_zupt) propagate();
  if (due_zupt) {
    since_zupt_ = 0.0;
    bool any = false;
    if (compensation_unreliable())
      ++stats_.zupt_skipped;
    else
      any |= zupt();
    if (cfg_.known_position) any |= known_position_update();
    if (any && cfg_.feedback) inject();
  }
}

void CalibrationFilter::propagate() {
  const nav::NavState& x = nav_.state();
  if (std::abs(x.position.lat_rad - earth_.lat_rad) > 1e-7 || std::abs(x.position.height_m - earth_.height_m) > 1.0)
    earth_ = models::earth::local(x.position.lat_rad, x.position.height_m);
  steps_.build(earth_, x.v_n, t_last_, step_, nav_.strapdown().vertical_k1(), nav_.strapdown().vertical_k2());
  step_.propagate(P_, scratch_);
  if (!cfg_.feedback) step_.propagate(dx_);
  if (observer_) observer_->on_step(step_);
  ++stats_.propagations;
  check("propagation");
}

bool CalibrationFilter::compensation_unreliable() const {
  if (!(cfg_.zupt_skip_accel_jump_rad_s2 > 0.0)) return false;
  const rotation::GimbalState& now = nav_.last_encoder().at_end;
  return std::max(std::abs(now.accel_x - gimbal_before_.accel_x), std::abs(now.accel_z - gimbal_before_.accel_z)) >
         cfg_.zupt_skip_accel_jump_rad_s2;
}

bool CalibrationFilter::zupt() {
  // z = v̂ of O, true velocity 0: H selects the velocity block
  const Eigen::Vector3d r = nav_.state().v_n - seg<L::vel>(dx_);
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * (cfg_.zupt_sigma_m_s * cfg_.zupt_sigma_m_s);
  const UpdateOutcome o = joseph_update_selector<3, L::kSize>(P_, dx_, L::vel.idx, r, R, cfg_.gate_chi2);
  stats_.last_zupt_t = t_last_;
  stats_.last_zupt_nis = o.nis;
  stats_.last_zupt_innovation = r;
  stats_.last_zupt_accepted = o.accepted;
  if (observer_) observer_->on_zupt(t_last_, nav_.state().v_n, cfg_.zupt_sigma_m_s, o.accepted);
  if (o.accepted) stats_.log_likelihood -= 0.5 * (o.nis + o.log_det_S + 3.0 * std::log(2.0 * std::numbers::pi));
  (o.accepted ? stats_.zupt_accepted : stats_.zupt_rejected)++;
  if (o.accepted) check("zupt");
  return o.accepted;
}

bool CalibrationFilter::known_position_update() {
  const nav::NavState& x = nav_.state();
  const double rm = earth_.rm + site_.height_m, rn = earth_.rn + site_.height_m;
  const Eigen::Vector3d z((x.position.lon_rad - site_.lon_rad) * rn * std::cos(site_.lat_rad),
                          (x.position.lat_rad - site_.lat_rad) * rm, x.position.height_m - site_.height_m);
  // z = p̂ − p_site in ENU metres: H selects the position block
  const Eigen::Vector3d r = z - seg<L::pos>(dx_);
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * (cfg_.position_sigma_m * cfg_.position_sigma_m);
  const UpdateOutcome o = joseph_update_selector<3, L::kSize>(P_, dx_, L::pos.idx, r, R, 0.0);
  (o.accepted ? stats_.position_accepted : stats_.position_rejected)++;
  return o.accepted;
}

void CalibrationFilter::inject() {
  nav::NavState x = nav_.state();
  models::ImuParameters c = nav_.compensator().calibration();
  apply_correction(dx_, x, c);
  nav_.strapdown().set_state(x);
  C_prev_ = x.q_s_n.toRotationMatrix();
  nav_.compensator().set_calibration(c);
  comp_terms_ = compensation_terms(c);
  dx_.setZero();
}

void CalibrationFilter::check(const char* where) {
  const Health h = check_health<L::kSize>(P_, false);  // symmetric by construction
  if (h.ok()) return;
  ++stats_.health_failures;
  health_message_ = std::string("covariance unhealthy after ") + where + " at t = " + std::to_string(t_last_) +
                    (h.finite ? "" : ": non-finite entries") + (h.positive_diagonal ? "" : ": non-positive diagonal") +
                    (h.symmetric ? "" : ": asymmetric");
}

Estimate CalibrationFilter::estimate() const {
  Estimate e;
  e.t = t_last_;
  e.calibration = nav_.compensator().calibration();
  e.sigma = P_.diagonal().cwiseMax(0.0).cwiseSqrt();
  e.error_state = dx_;
  return e;
}

}  // namespace rins::filter
