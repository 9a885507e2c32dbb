#include "filter/calibration_filter.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <concepts>
#include <numbers>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "models/earth.hpp"
#include "models/geodesy.hpp"
#include "rotation/kinematics.hpp"

namespace rins::filter {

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
           pos(s.install_angle) && pos(s.gyro_scale) && pos(s.accel_scale) &&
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

double initial_sigma(const InitialSigma& i, const CalState& s) {
  switch (s.q) {
    case Quantity::GyroBias: return i.gyro_bias[s.i];
    case Quantity::AccelBias: return i.accel_bias[s.i];
    case Quantity::InstallAngle: return s.i < 2 ? i.dbeta : i.install_angle;
    case Quantity::LeverArm: return i.lever_arm;
    case Quantity::GyroScale: return i.gyro_scale;
    case Quantity::AccelScale: return i.accel_scale;
  }
  return 0.0;
}

namespace {
/// The density of the random walk of calibration state `s`.
double noise_density(const ProcessNoise& n, const CalState& s) {
  switch (s.q) {
    case Quantity::GyroBias: return n.gyro_bias_rw;
    case Quantity::AccelBias: return n.accel_bias_rw;
    case Quantity::InstallAngle: return n.dbeta_rw;
    case Quantity::LeverArm: return n.lever_arm_rw;
    case Quantity::GyroScale:
    case Quantity::AccelScale: return 0.0;  // random constants
  }
  return 0.0;
}
}  // namespace

template <class L>
StateMatrix<L> initial_covariance(const FilterConfig& cfg) {
  StateVector<L> sd;
  seg<L::att>(sd) = cfg.initial.attitude;
  seg<L::vel>(sd) = cfg.initial.velocity;
  seg<L::pos>(sd) = cfg.initial.position;
  for (int k = 0; k < L::kCal; ++k) sd[L::kNav + k] = initial_sigma(cfg.initial, L::cal_states[static_cast<std::size_t>(k)]);
  return sd.cwiseAbs2().asDiagonal();
}

template <class L>
StateVector<L> continuous_noise(const FilterConfig& cfg) {
  const ProcessNoise& n = cfg.noise;
  StateVector<L> q = StateVector<L>::Zero();
  seg<L::att>(q).setConstant(n.gyro_arw * n.gyro_arw);
  seg<L::vel>(q).setConstant(n.accel_vrw * n.accel_vrw);
  seg<L::pos>(q).setConstant(n.position_rw * n.position_rw);
  for (int k = 0; k < L::kCal; ++k) {
    const double d = noise_density(n, L::cal_states[static_cast<std::size_t>(k)]);
    q[L::kNav + k] = d * d;
  }
  return q;
}

template <class L>
void apply_correction(const StateVector<L>& dx, nav::NavState& x, models::ImuParameters& c) {
  // C_true = exp([φ]×) C_computed
  x.q_s_n = (rotation::rotvec_to_quat(seg<L::att>(dx)) * x.q_s_n).normalized();
  x.v_n -= seg<L::vel>(dx);
  x.position = models::offset_position(x.position, -seg<L::pos>(dx));
  add_to_parameters<L>(dx.template tail<L::kCal>(), c);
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


const char* to_string(PushStatus s) noexcept {
  switch (s) {
    case PushStatus::Ok: return "ok";
    case PushStatus::NonFiniteSample: return "non-finite sample";
    case PushStatus::TimeNotIncreasing: return "time not increasing";
    case PushStatus::CovarianceUnhealthy: return "covariance unhealthy";
  }
  return "unknown push status";
}

const char* to_string(UpdateStatus s) noexcept {
  switch (s) {
    case UpdateStatus::Accepted: return "accepted";
    case UpdateStatus::GateRejected: return "rejected by the gate";
    case UpdateStatus::SingularInnovation: return "singular innovation covariance";
    case UpdateStatus::NonFiniteInput: return "non-finite input";
    case UpdateStatus::InvalidSigma: return "sigma not > 0";
    case UpdateStatus::CovarianceUnhealthy: return "covariance unhealthy";
  }
  return "unknown update status";
}

const char* to_string(HealthStage s) noexcept {
  switch (s) {
    case HealthStage::Propagation: return "propagation";
    case HealthStage::Zupt: return "zupt";
    case HealthStage::KnownPosition: return "known position";
    case HealthStage::VelocityFix: return "velocity fix";
    case HealthStage::PositionFix: return "position fix";
  }
  return "unknown stage";
}

std::string format(const HealthRecord& r) {
  if (!r.failed) return {};
  return std::string("covariance unhealthy after ") + to_string(r.where) + " at t = " + std::to_string(r.t) +
         (r.non_finite ? ": non-finite entries" : "") + (r.non_positive_diagonal ? ": non-positive diagonal" : "");
}

template <class L>
void push_or_throw(CalibrationFilterT<L>& f, const models::ImuSample& sample) {
  const PushStatus st = f.push(sample);
  if (!consumed(st)) throw std::invalid_argument(f.refusal_message(st, sample));
}

namespace {
const FilterConfig& validated(const FilterConfig& cfg, LayoutKind kind) {
  validate(cfg);
  if (cfg.layout != kind)
    throw std::invalid_argument(std::string("filter: the configuration asks for layout '") +
                                std::string(layout_name(cfg.layout)) + "', this filter has layout '" +
                                std::string(layout_name(kind)) + "' (filter.layout)");
  return cfg;
}
}  // namespace

template <class L>
CalibrationFilterT<L>::CalibrationFilterT(const FilterConfig& cfg, const nav::NavState& initial,
                                          const models::ImuSample& first, const models::ImuParameters& prior,
                                          const models::Geodetic& site)
    : cfg_(validated(cfg, L::kind)),
      prior_(prior),
      site_(site),
      nav_(initial, first, prior, vertical_of(cfg, site)),
      t_last_(first.t) {
  P_ = initial_covariance<L>(cfg);
  dx_.setZero();
  steps_ = ErrorStepBuilder(continuous_noise<L>(cfg));
  C_prev_ = initial.q_s_n.toRotationMatrix();
  earth_ = models::earth::local(initial.position.lat_rad, initial.position.height_m);
}

template <class L>
void CalibrationFilterT<L>::set_initial_attitude_covariance(const Eigen::Matrix3d& P_phi) {
  P_.template middleRows<L::att.dof>(L::att.idx).setZero();
  P_.template middleCols<L::att.dof>(L::att.idx).setZero();
  blk<L::att, L::att>(P_) = 0.5 * (P_phi + P_phi.transpose());
}

template <class L>
PushStatus CalibrationFilterT<L>::push(const models::ImuSample& s) noexcept {
  const bool finite = std::isfinite(s.t) && s.dtheta.allFinite() && s.dvel.allFinite() &&
                      std::isfinite(s.enc_x) && std::isfinite(s.enc_z);
  if (!finite) return PushStatus::NonFiniteSample;
  if (!(s.t > t_last_)) return PushStatus::TimeNotIncreasing;
  unhealthy_now_ = false;
  return step(s, /*updates=*/true, nullptr);
}

template <class L>
PushStatus CalibrationFilterT<L>::push_bridged(std::span<const models::ImuSample> bridged,
                                               const GapBounds& bounds) noexcept {
  if (bridged.empty()) return PushStatus::Ok;
  double t = t_last_;
  double w_max = 0.0, f_max = 0.0;
  for (const models::ImuSample& s : bridged) {
    const bool finite = std::isfinite(s.t) && s.dtheta.allFinite() && s.dvel.allFinite() &&
                        std::isfinite(s.enc_x) && std::isfinite(s.enc_z);
    if (!finite) return PushStatus::NonFiniteSample;
    if (!(s.t > t)) return PushStatus::TimeNotIncreasing;
    const double h = s.t - t;
    w_max = std::max(w_max, s.dtheta.norm() / h);
    f_max = std::max(f_max, s.dvel.norm() / h);
    t = s.t;
  }
  const double h = (bridged.back().t - t_last_) / static_cast<double>(bridged.size());
  const GapVariance inflation = gap_variance(static_cast<std::uint32_t>(bridged.size()), h, w_max, f_max,
                                             cfg_.noise.gyro_arw, cfg_.noise.accel_vrw, bounds);
  unhealthy_now_ = false;
  for (std::size_t i = 0; i < bridged.size(); ++i)
    step(bridged[i], /*updates=*/false, i + 1 == bridged.size() ? &inflation : nullptr);
  gap_hold_ = kGapHoldSamples;
  return unhealthy_now_ ? PushStatus::CovarianceUnhealthy : PushStatus::Ok;
}

template <class L>
PushStatus CalibrationFilterT<L>::step(const models::ImuSample& s, bool updates, const GapVariance* inflation) noexcept {
  gimbal_before_ = nav_.last_encoder().at_end;  // of the previous sample (zero before the first)
  nav_.advance(s);  // nav_'s own time is t_last_: the checks above are its preconditions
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
  const Eigen::Matrix3d K = nav::mean_lever_arm_matrix(m, dt);  // exact ∫K dt / dt over the interval
  p.K = &K;
  p.compensation = &nav_.compensator().terms();
  // the scale-factor columns (layout full_scale): the specific force of O on a stationary base,
  // not the measured one, whose noise along u_i is the noise of the velocity error along u_i
  Eigen::Vector3d f_static;
  if constexpr (cal_index<L>(Quantity::AccelScale, 0) >= 0) {
    if (stationary_) {
      f_static.noalias() = -(p.C_s_n.transpose() * earth_.g_n);
      p.f_scale_s = &f_static;
    }
  }
  steps_.accumulate(p, dt);
  C_prev_ = C_now;

  const double prop_period = cfg_.propagation_rate_hz > 0.0 ? 1.0 / cfg_.propagation_rate_hz : 0.0;
  const double zupt_period = cfg_.zupt_rate_hz > 0.0 ? 1.0 / cfg_.zupt_rate_hz : 0.0;
  since_zupt_ += dt;
  const bool due_zupt = since_zupt_ >= zupt_period - 1e-9;
  const bool due_prop = steps_.elapsed() >= prop_period - 1e-9;
  if (due_prop || due_zupt || inflation != nullptr) propagate(inflation);
  if (due_zupt && updates) {
    since_zupt_ = 0.0;
    bool any = false;
    if (!stationary_) {
      ++stats_.zupt_not_stationary;
    } else {
      if (compensation_unreliable() || gap_hold_ > 0)
        ++stats_.zupt_skipped;
      else
        any |= zupt();
      if (cfg_.known_position) any |= known_position_update();
    }
    if (any && cfg_.feedback) inject();
  }
  if (updates && gap_hold_ > 0) --gap_hold_;
  return unhealthy_now_ ? PushStatus::CovarianceUnhealthy : PushStatus::Ok;
}

template <class L>
std::string CalibrationFilterT<L>::refusal_message(PushStatus st, const models::ImuSample& s) const {
  switch (st) {
    case PushStatus::NonFiniteSample:
      return "calibration filter: sample at t = " + std::to_string(s.t) + " has a non-finite value";
    case PushStatus::TimeNotIncreasing:
      return "calibration filter: time does not increase (" + std::to_string(s.t) + " after " +
             std::to_string(t_last_) + ")";
    case PushStatus::Ok:
    case PushStatus::CovarianceUnhealthy: break;
  }
  return {};
}

template <class L>
void CalibrationFilterT<L>::propagate(const GapVariance* inflation) {
  const nav::NavState& x = nav_.state();
  if (std::abs(x.position.lat_rad - earth_.lat_rad) > 1e-7 || std::abs(x.position.height_m - earth_.height_m) > 1.0)
    earth_ = models::earth::local(x.position.lat_rad, x.position.height_m);
  steps_.build(earth_, x.v_n, t_last_, step_, nav_.strapdown().vertical_k1(), nav_.strapdown().vertical_k2());
  if (inflation != nullptr) {  // the bridged gap's error, entering at the end of the step (DESIGN §3.5)
    seg<L::att>(step_.q).array() += inflation->angle_rad2;
    seg<L::vel>(step_.q).array() += inflation->velocity_m2_s2;
  }
  step_.propagate(P_, scratch_);
  if (!cfg_.feedback) step_.propagate(dx_);
  if (observer_) observer_->on_step(step_);
  ++stats_.propagations;
  check(HealthStage::Propagation);
}

// The compensated velocity of O carries (ω̂ − ω) × r of each accelerometer, ω̂ the gimbal rate
// extrapolated from the encoders to the sample (rotation/encoder.hpp): exact while the angular
// acceleration α is constant, off by about ¼ Δα dt for a sample after a jump Δα (a ramp of a
// turn starting or ending) — 0.15 mm/s for a 30°/s² flip at 20 Hz and a 25 mm arm, 150 times
// the shipped ZUPT σ — and the error model predicts the lever-arm effect with the same ω̂, so
// such a ZUPT also mis-scales the lever-arm estimate (with ZUPTs at every sample: lever-arm NEES
// 219 over 50 runs). The ZUPT of a sample where the estimated α of a gimbal changed by more than
// zupt_skip_accel_jump since the previous sample (the two samples after a kink) is skipped: a
// kinematic rule, the same for every noise setting, so the likelihood the tuner maximizes keeps
// the same terms.
template <class L>
bool CalibrationFilterT<L>::compensation_unreliable() const {
  if (!(cfg_.zupt_skip_accel_jump_rad_s2 > 0.0)) return false;
  const rotation::GimbalState& now = nav_.last_encoder().at_end;
  return std::max(std::abs(now.accel_x - gimbal_before_.accel_x), std::abs(now.accel_z - gimbal_before_.accel_z)) >
         cfg_.zupt_skip_accel_jump_rad_s2;
}

template <class L>
bool CalibrationFilterT<L>::zupt() {
  // z = v̂ of O, true velocity 0: H selects the velocity block
  const Eigen::Vector3d r = nav_.state().v_n - seg<L::vel>(dx_);
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * (cfg_.zupt_sigma_m_s * cfg_.zupt_sigma_m_s);
  const UpdateOutcome o = joseph_update_selector<3, L::kSize>(P_, dx_, L::vel.idx, r, R, cfg_.gate_chi2);
  stats_.last_zupt_t = t_last_;
  stats_.last_zupt_nis = o.nis;
  stats_.last_zupt_innovation = r;
  stats_.last_zupt_accepted = o.accepted;
  if (observer_) observer_->on_zupt(t_last_, nav_.state().v_n, cfg_.zupt_sigma_m_s, o.accepted);
  if (o.accepted) {
    stats_.log_likelihood -= 0.5 * (o.nis + o.log_det_S + 3.0 * std::log(2.0 * std::numbers::pi));
    stats_.zupt_nis_sum += o.nis;
  }
  (o.accepted ? stats_.zupt_accepted : stats_.zupt_rejected)++;
  if (o.accepted) check(HealthStage::Zupt);
  return o.accepted;
}

template <class L>
Eigen::Vector3d CalibrationFilterT<L>::enu_offset(const models::Geodetic& ref, const models::Geodetic& p) const {
  // p − ref in local ENU metres about ref, with the radii of the Earth cache
  return models::position_difference_enu(p, ref, earth_.rm, earth_.rn);
}

template <class L>
template <Block B>
UpdateStatus CalibrationFilterT<L>::selector_update(const Eigen::Vector3d& r, const Eigen::Vector3d& sigma, double gate,
                                                HealthStage where) {
  static_assert(B.dof == 3);
  const Eigen::Matrix3d R = sigma.cwiseAbs2().asDiagonal();
  const UpdateOutcome o = joseph_update_selector<3, L::kSize>(P_, dx_, B.idx, r, R, gate);
  if (!o.accepted)
    return std::isfinite(o.nis) && gate > 0.0 && o.nis > gate ? UpdateStatus::GateRejected
                                                               : UpdateStatus::SingularInnovation;
  return check(where) ? UpdateStatus::Accepted : UpdateStatus::CovarianceUnhealthy;
}

template <class L>
bool CalibrationFilterT<L>::known_position_update() {
  // z = p̂ − p_site in ENU metres: H selects the position block
  const Eigen::Vector3d r = enu_offset(site_, nav_.state().position) - seg<L::pos>(dx_);
  const UpdateStatus st = selector_update<L::pos>(r, Eigen::Vector3d::Constant(cfg_.position_sigma_m), 0.0,
                                                  HealthStage::KnownPosition);
  (applied(st) ? stats_.position_accepted : stats_.position_rejected)++;
  return applied(st);
}

namespace {
bool valid_sigma(const Eigen::Vector3d& sigma) { return (sigma.array() > 0.0).all(); }
}  // namespace

template <class L>
UpdateStatus CalibrationFilterT<L>::update_velocity(const Eigen::Vector3d& v_n, const Eigen::Vector3d& sigma,
                                                double gate) noexcept {
  if (!v_n.allFinite() || !sigma.allFinite() || std::isnan(gate)) return UpdateStatus::NonFiniteInput;
  if (!valid_sigma(sigma)) return UpdateStatus::InvalidSigma;
  unhealthy_now_ = false;
  if (steps_.elapsed() > 0.0) propagate();  // P to the time of the last sample
  // z = v̂ − v_fix of O, ENU: H selects the velocity block
  const Eigen::Vector3d r = (nav_.state().v_n - v_n) - seg<L::vel>(dx_);
  const UpdateStatus st =
      selector_update<L::vel>(r, sigma, gate < 0.0 ? cfg_.gate_chi2 : gate, HealthStage::VelocityFix);
  (applied(st) ? stats_.velocity_fix_accepted : stats_.velocity_fix_rejected)++;
  if (applied(st) && cfg_.feedback) inject();
  return applied(st) && unhealthy_now_ ? UpdateStatus::CovarianceUnhealthy : st;
}

template <class L>
UpdateStatus CalibrationFilterT<L>::update_position(const models::Geodetic& p, const Eigen::Vector3d& sigma,
                                                double gate) noexcept {
  const bool finite = std::isfinite(p.lat_rad) && std::isfinite(p.lon_rad) && std::isfinite(p.height_m);
  if (!finite || !sigma.allFinite() || std::isnan(gate)) return UpdateStatus::NonFiniteInput;
  if (!valid_sigma(sigma)) return UpdateStatus::InvalidSigma;
  unhealthy_now_ = false;
  if (steps_.elapsed() > 0.0) propagate();
  // z = p̂ − p_fix in ENU metres about the fix (the known-position formula): H selects the position block
  const Eigen::Vector3d r = enu_offset(p, nav_.state().position) - seg<L::pos>(dx_);
  const UpdateStatus st =
      selector_update<L::pos>(r, sigma, gate < 0.0 ? cfg_.gate_chi2 : gate, HealthStage::PositionFix);
  (applied(st) ? stats_.position_fix_accepted : stats_.position_fix_rejected)++;
  if (applied(st) && cfg_.feedback) inject();
  return applied(st) && unhealthy_now_ ? UpdateStatus::CovarianceUnhealthy : st;
}

template <class L>
void CalibrationFilterT<L>::inject() {
  nav::NavState x = nav_.state();
  models::ImuParameters c = nav_.compensator().calibration();
  apply_correction<L>(dx_, x, c);
  nav_.strapdown().set_state(x);
  C_prev_ = x.q_s_n.toRotationMatrix();
  nav_.compensator().set_calibration(c);
  dx_.setZero();
}

template <class L>
bool CalibrationFilterT<L>::check(HealthStage where) {
  const Health h = check_health<L::kSize>(P_);
  if (h.ok()) return true;
  ++stats_.health_failures;
  health_ = HealthRecord{true, where, t_last_, !h.finite, !h.positive_diagonal};
  unhealthy_now_ = true;
  return false;
}

template <class L>
EstimateT<L> CalibrationFilterT<L>::estimate() const {
  Estimate e;
  e.t = t_last_;
  e.calibration = calibration();
  e.sigma = P_.diagonal().cwiseMax(0.0).cwiseSqrt();
  e.error_state = error_state();
  return e;
}

}  // namespace rins::filter

// ---------------------------------------------------------------------------------------------
// Snapshot (save / restore). Layout, little-endian:
//   magic "RINSCALF" (8) | version u32 | state size u32 | payload length u64 | payload | FNV-1a 64
//   of everything before it (u64).
// Payload: the configuration, then the filter's members in the order of io_members(). Doubles are
// their IEEE-754 bits, booleans and enums one byte, Eigen matrices column-major.
// A change of any serialized struct (a field added, removed or reordered) must bump kVersion.
namespace rins::filter {
namespace {

constexpr std::array<std::uint8_t, 8> kMagic{'R', 'I', 'N', 'S', 'C', 'A', 'L', 'F'};
constexpr std::uint32_t kVersion = 5;  // 3: layouts (the layout in the configuration, generic rotating blocks), the interval-mean K; 4: accelerometer scale factors (ImuParameters, InitialSigma, CompensationTerms); 5: the compensation's terms are the navigator's (not saved: derived from its calibration)
constexpr std::size_t kHeaderBytes = 8 + 4 + 4 + 8, kTrailerBytes = 8;

[[noreturn]] void corrupt(const std::string& why) { throw std::invalid_argument("filter snapshot: " + why); }

std::uint64_t fnv1a(std::span<const std::uint8_t> b) {
  std::uint64_t h = 14695981039346656037ull;
  for (const std::uint8_t c : b) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

template <class T>
concept EigenDense = requires { T::RowsAtCompileTime; T::ColsAtCompileTime; typename T::Scalar; };
template <class T>
concept StdArray = requires { std::tuple_size<T>::value; } && !EigenDense<T>;

// Field lists, shared by the writer (T const) and the reader (T mutable).
template <class T, class U>
concept Is = std::same_as<std::remove_const_t<T>, U>;

template <class A, Is<models::Geodetic> T> void io(A& a, T& g) { a(g.lat_rad, g.lon_rad, g.height_m); }
template <class A, Is<nav::NavState> T> void io(A& a, T& x) { a(x.t, x.q_s_n.coeffs(), x.v_n, x.position); }
template <class A, Is<models::InstallationAngles> T> void io(A& a, T& i) {
  a(i.beta_ax, i.beta_ay, i.alpha_ax, i.alpha_ay, i.delta_azx, i.delta_azy);
}
template <class A, Is<models::ImuParameters> T> void io(A& a, T& p) {
  a(p.gyro_bias, p.gyro_scale_misalignment, p.accel_bias, p.accel_scale, p.install, p.lever_arm);
}
template <class A, Is<nav::VerticalChannel> T> void io(A& a, T& v) { a(v.mode, v.reference_height_m, v.loop_period_s); }
template <class A, Is<nav::Strapdown::Snapshot> T> void io(A& a, T& s) {
  a(s.state, s.vertical, s.have_prev, s.prev_dtheta, s.prev_dvel, s.prev_v_n, s.f_n, s.cached_lat, s.cached_h, s.rm,
    s.rn, s.g_n, s.w_ie_n, s.k1, s.k2);
}
template <class A, Is<rotation::EncoderDifferentiator::Snapshot> T> void io(A& a, T& d) {
  a(d.n, d.t_prev, d.ux, d.uz, d.wx_prev, d.wz_prev, d.dt_prev, d.rx_end, d.rz_end, d.nh, d.ht, d.hx, d.hz, d.cx_end,
    d.cz_end);
}
template <class A, Is<rotation::GimbalState> T> void io(A& a, T& g) {
  a(g.theta_x, g.theta_z, g.rate_x, g.rate_z, g.accel_x, g.accel_z);
}
template <class A, Is<rotation::EncoderRates> T> void io(A& a, T& e) {
  a(e.dt, e.mean_rate_x, e.mean_rate_z, e.at_end, e.rate_x_start, e.rate_z_start, e.cubic_rate_x, e.cubic_rate_z,
    e.cubic_rate_x_start, e.cubic_rate_z_start);
}
template <class A, Is<nav::IntervalMotion> T> void io(A& a, T& m) { a(m.w_mean, m.w_start, m.w_end, m.ww_mean); }
template <class A, Is<nav::CompensatedIncrement> T> void io(A& a, T& c) { a(c.t, c.dt, c.dtheta, c.dvel); }
template <class A, Is<nav::Navigator::Snapshot> T> void io(A& a, T& n) {
  a(n.calibration, n.strapdown, n.differentiator, n.encoder, n.motion, n.increment, n.t_last);
}
template <class T>
concept RotatingBlocksLike = requires(T& r) { r.f_n_cross; r.cal; };
template <class T>
concept BuilderSnapshotLike = requires(T& s) { s.rotating; s.elapsed; };
template <class A, RotatingBlocksLike T> void io(A& a, T& r) { a(r.f_n_cross, r.cal); }
template <class A, BuilderSnapshotLike T> void io(A& a, T& s) { a(s.rotating, s.elapsed); }
template <class A, Is<models::earth::Local> T> void io(A& a, T& e) {
  a(e.lat_rad, e.height_m, e.rm, e.rn, e.drm_dlat, e.drn_dlat, e.g_n, e.dg_dlat, e.dg_dh, e.w_ie_n);
}
template <class A, Is<FilterStats> T> void io(A& a, T& s) {
  a(s.samples, s.propagations, s.zupt_accepted, s.zupt_rejected, s.zupt_skipped, s.zupt_not_stationary,
    s.position_accepted, s.position_rejected, s.velocity_fix_accepted, s.velocity_fix_rejected,
    s.position_fix_accepted, s.position_fix_rejected, s.health_failures, s.last_zupt_t, s.last_zupt_nis,
    s.last_zupt_innovation, s.last_zupt_accepted, s.log_likelihood, s.zupt_nis_sum);
}
template <class A, Is<HealthRecord> T> void io(A& a, T& h) { a(h.failed, h.where, h.t, h.non_finite, h.non_positive_diagonal); }
template <class A, Is<ProcessNoise> T> void io(A& a, T& n) {
  a(n.gyro_arw, n.accel_vrw, n.gyro_bias_rw, n.accel_bias_rw, n.dbeta_rw, n.lever_arm_rw, n.position_rw);
}
template <class A, Is<InitialSigma> T> void io(A& a, T& s) {
  a(s.attitude, s.velocity, s.position, s.gyro_bias, s.accel_bias, s.dbeta, s.lever_arm, s.install_angle, s.gyro_scale, s.accel_scale);
}
template <class A, Is<FilterConfig> T> void io(A& a, T& c) {
  a(c.layout, c.noise, c.initial, c.propagation_rate_hz, c.zupt_rate_hz, c.zupt_sigma_m_s, c.gate_chi2,
    c.zupt_skip_accel_jump_rad_s2, c.known_position, c.position_sigma_m, c.feedback, c.damp_vertical,
    c.vertical_loop_period_s);
}

// the largest valid value of each serialized enum
constexpr std::uint8_t enum_max(nav::VerticalChannel::Mode) { return static_cast<std::uint8_t>(nav::VerticalChannel::Mode::Free); }
constexpr std::uint8_t enum_max(LayoutKind) { return static_cast<std::uint8_t>(LayoutKind::FullScale); }
constexpr std::uint8_t enum_max(HealthStage) { return static_cast<std::uint8_t>(HealthStage::PositionFix); }

class Writer {
 public:
  std::vector<std::uint8_t> bytes;

  template <class... Ts>
  void operator()(const Ts&... xs) {
    (one(xs), ...);
  }
  void u32(std::uint32_t v) { raw(v, 4); }
  void u64(std::uint64_t v) { raw(v, 8); }

 private:
  void raw(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) bytes.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  template <class T>
  void one(const T& x) {
    if constexpr (std::same_as<T, bool>) {
      raw(x ? 1 : 0, 1);
    } else if constexpr (std::is_enum_v<T>) {
      raw(static_cast<std::uint8_t>(x), 1);
    } else if constexpr (std::same_as<T, double>) {
      raw(std::bit_cast<std::uint64_t>(x), 8);
    } else if constexpr (std::same_as<T, std::uint64_t>) {
      raw(x, 8);
    } else if constexpr (std::same_as<T, int>) {
      raw(static_cast<std::uint64_t>(static_cast<std::int64_t>(x)), 8);
    } else if constexpr (EigenDense<T>) {
      for (Eigen::Index j = 0; j < x.cols(); ++j)
        for (Eigen::Index i = 0; i < x.rows(); ++i) one(static_cast<double>(x(i, j)));
    } else if constexpr (StdArray<T>) {
      for (const auto& e : x) one(e);
    } else {
      io(*this, x);
    }
  }
};

class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> in) : in_(in) {}

  template <class... Ts>
  void operator()(Ts&&... xs) {
    (one(xs), ...);
  }
  std::uint64_t raw(int n) {
    if (in_.size() - pos_ < static_cast<std::size_t>(n)) corrupt("truncated payload");
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(in_[pos_ + i]) << (8 * i);
    pos_ += static_cast<std::size_t>(n);
    return v;
  }
  std::size_t position() const { return pos_; }
  std::size_t remaining() const { return in_.size() - pos_; }

 private:
  template <class T>
  void one(T& x) {
    if constexpr (std::same_as<T, bool>) {
      const std::uint64_t v = raw(1);
      if (v > 1) corrupt("a boolean is neither 0 nor 1");
      x = v == 1;
    } else if constexpr (std::is_enum_v<T>) {
      const std::uint64_t v = raw(1);
      if (v > enum_max(T{})) corrupt("an enumeration is out of range");
      x = static_cast<T>(v);
    } else if constexpr (std::same_as<T, double>) {
      x = std::bit_cast<double>(raw(8));
    } else if constexpr (std::same_as<T, std::uint64_t>) {
      x = raw(8);
    } else if constexpr (std::same_as<T, int>) {
      const auto v = static_cast<std::int64_t>(raw(8));
      if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) corrupt("an integer is out of range");
      x = static_cast<int>(v);
    } else if constexpr (EigenDense<std::remove_cvref_t<T>>) {
      for (Eigen::Index j = 0; j < x.cols(); ++j)
        for (Eigen::Index i = 0; i < x.rows(); ++i) x(i, j) = std::bit_cast<double>(raw(8));
    } else if constexpr (StdArray<T>) {
      for (auto& e : x) one(e);
    } else {
      io(*this, x);
    }
  }

  std::span<const std::uint8_t> in_;
  std::size_t pos_ = 0;
};

}  // namespace

// Not saved: step_ and scratch_ (scratch space, written in full before every read) and observer_
// (a pointer into the host; a restored filter has none). The configuration (cfg_) precedes these.
template <class L>
template <class A, class Self>
void CalibrationFilterT<L>::io_members(A& a, Self& f, nav::Navigator::Snapshot& nav, typename ErrorStepBuilder::Snapshot& steps) {
  a(f.prior_, f.site_, nav, f.P_, f.dx_, steps, f.since_zupt_, f.C_prev_, f.earth_, f.stats_, f.health_,
    f.unhealthy_now_, f.stationary_, f.t_last_, f.gimbal_before_, f.gap_hold_);
}

template <class L>
std::vector<std::uint8_t> CalibrationFilterT<L>::save() const {
  Writer payload;
  payload(cfg_);
  nav::Navigator::Snapshot nav = nav_.snapshot();
  typename ErrorStepBuilder::Snapshot steps = steps_.snapshot();
  io_members(payload, *this, nav, steps);

  Writer out;
  out.bytes.assign(kMagic.begin(), kMagic.end());
  out.u32(kVersion);
  out.u32(static_cast<std::uint32_t>(L::kSize));
  out.u64(payload.bytes.size());
  out.bytes.insert(out.bytes.end(), payload.bytes.begin(), payload.bytes.end());
  out.u64(fnv1a(out.bytes));
  return std::move(out.bytes);
}

template <class L>
CalibrationFilterT<L> CalibrationFilterT<L>::restore(const FilterConfig& cfg, std::span<const std::uint8_t> b) {
  if (b.size() < kHeaderBytes + kTrailerBytes)
    corrupt("too short (" + std::to_string(b.size()) + " bytes, the header alone has " +
            std::to_string(kHeaderBytes + kTrailerBytes) + ")");
  if (!std::equal(kMagic.begin(), kMagic.end(), b.begin())) corrupt("wrong magic (not a calibration filter snapshot)");
  Reader header(b.subspan(kMagic.size(), kHeaderBytes - kMagic.size()));
  const auto version = static_cast<std::uint32_t>(header.raw(4));
  if (version != kVersion)
    corrupt("unsupported version " + std::to_string(version) + " (this build reads " + std::to_string(kVersion) + ")");
  const auto state_size = static_cast<std::uint32_t>(header.raw(4));
  if (state_size != static_cast<std::uint32_t>(L::kSize))
    corrupt("state size " + std::to_string(state_size) + " (this build's layout has " + std::to_string(L::kSize) + ")");
  const std::uint64_t length = header.raw(8);
  if (length != b.size() - kHeaderBytes - kTrailerBytes)
    corrupt("payload length " + std::to_string(length) + " does not match the " + std::to_string(b.size()) +
            "-byte snapshot (truncated or trailing bytes)");
  const std::uint64_t stored = Reader(b.last(kTrailerBytes)).raw(8);
  if (stored != fnv1a(b.first(b.size() - kTrailerBytes))) corrupt("checksum mismatch (corrupted data)");

  const std::span<const std::uint8_t> payload = b.subspan(kHeaderBytes, static_cast<std::size_t>(length));
  Writer expected;
  expected(cfg);
  if (payload.size() < expected.bytes.size() || !std::equal(expected.bytes.begin(), expected.bytes.end(), payload.begin()))
    corrupt("saved with a different filter configuration");

  // a filter of this configuration whose every mutable member is then overwritten
  CalibrationFilterT f(cfg, nav::NavState{}, models::ImuSample{}, models::ImuParameters{}, models::Geodetic{});
  Reader r(payload.subspan(expected.bytes.size()));
  nav::Navigator::Snapshot nav;
  typename ErrorStepBuilder::Snapshot steps;
  io_members(r, f, nav, steps);
  if (r.remaining() != 0) corrupt(std::to_string(r.remaining()) + " unread bytes at the end of the payload");
  f.nav_.restore(nav);
  f.steps_.restore(steps);
  return f;
}

#define RINS_FILTER_LAYOUT(Lay)                                                                              \
  template class CalibrationFilterT<Lay>;                                                                     \
  template void push_or_throw<Lay>(CalibrationFilterT<Lay>&, const models::ImuSample&);                      \
  template StateMatrix<Lay> initial_covariance<Lay>(const FilterConfig&);                                    \
  template StateVector<Lay> continuous_noise<Lay>(const FilterConfig&);                                      \
  template void apply_correction<Lay>(const StateVector<Lay>&, nav::NavState&, models::ImuParameters&);
RINS_FILTER_LAYOUT(PaperLayout)
RINS_FILTER_LAYOUT(FullLayout)
RINS_FILTER_LAYOUT(FullGyroScaleLayout)
RINS_FILTER_LAYOUT(FullScaleLayout)
#undef RINS_FILTER_LAYOUT

}  // namespace rins::filter
