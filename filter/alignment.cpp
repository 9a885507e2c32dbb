#include "filter/alignment.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "rotation/kinematics.hpp"

namespace rins::filter {

void validate(const AlignmentConfig& a) {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("alignment: ") + what);
  };
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  need(pos(a.window_s), "the window (align S) must be a number of seconds > 0");
  need(pos(a.coarse_fraction) && a.coarse_fraction < 1.0, "coarse_fraction must lie in (0, 1)");
  need(pos(a.coarse_sigma_factor), "coarse_sigma_factor must be > 0");
  need(pos(a.max_block_deviation_m_s2) && pos(a.max_earth_rate_error) && pos(a.max_gravity_error) &&
           pos(a.max_rejected_zupts),
       "the motion tolerances must be > 0");
  need(pos(a.max_abs_latitude_rad) && a.max_abs_latitude_rad < 1.5707963267948966,
       "max_abs_latitude must lie in (0, 90) degrees");
}

const char* to_string(AlignFailure f) noexcept {
  switch (f) {
    case AlignFailure::None: return "";
    case AlignFailure::Moving:
      return "the unit moved during the coarse alignment (a 1 s mean of the specific force in the base frame left the "
             "window mean by more than the tolerance): the alignment window must be at rest";
    case AlignFailure::NotGravity:
      return "the mean specific force in the coarse alignment window is not normal gravity (the unit accelerated, or the "
             "accelerometer units or axes are wrong)";
    case AlignFailure::NotEarthRate:
      return "the rotation of the base seen by the gyros in the coarse alignment window is not the Earth rate (the base "
             "turned, the encoder angles do not match the gyros, or the gyros cannot resolve the Earth rate)";
    case AlignFailure::ZuptsRejected:
      return "the fine alignment's gate rejected too many zero-velocity updates: the unit moved during the window";
    case AlignFailure::FilterUnhealthy:
      return "a covariance check of the fine alignment failed (look at the filter's noise and initial sigma values)";
  }
  return "?";
}

template <class L>
AlignerT<L>::AlignerT(const FilterConfig& cfg, const models::ImuParameters& prior, const models::Geodetic& site,
                      const AlignmentConfig& align, const models::ImuSample& first)
    : cfg_(cfg),
      prior_(prior),
      site_(site),
      align_(align),
      coarse_(prior, first),
      t_last_(first.t),
      last_enc_x_(first.enc_x),
      last_enc_z_(first.enc_z) {
  validate(cfg);
  validate(align);
  if (cfg.layout != L::kind) throw std::invalid_argument("alignment: the filter configuration's layout is not the aligner's");
  if (!(std::abs(site.lat_rad) <= align.max_abs_latitude_rad))
    throw std::invalid_argument("alignment: gyrocompassing needs the horizontal Earth rate; the site's latitude is "
                                "beyond max_abs_latitude");
  result_.t_start = result_.t_coarse = result_.t_end = first.t;
}

template <class L>
PushStatus AlignerT<L>::push(const models::ImuSample& s) noexcept {
  if (phase_ == AlignPhase::Done || phase_ == AlignPhase::Failed) return PushStatus::Ok;
  const bool finite =
      std::isfinite(s.t) && s.dtheta.allFinite() && s.dvel.allFinite() && std::isfinite(s.enc_x) && std::isfinite(s.enc_z);
  if (!finite) return PushStatus::NonFiniteSample;
  if (!(s.t > t_last_)) return PushStatus::TimeNotIncreasing;
  t_last_ = s.t;
  last_enc_x_ = s.enc_x;
  last_enc_z_ = s.enc_z;
  if (phase_ == AlignPhase::Coarse) {
    coarse_.push(s);
    if (s.t - result_.t_start >= align_.coarse_fraction * align_.window_s) start_fine(s);
    return PushStatus::Ok;
  }
  const PushStatus st = filter_->push(s);
  if (st == PushStatus::CovarianceUnhealthy) fail(AlignFailure::FilterUnhealthy);
  else if (s.t - result_.t_start >= align_.window_s) finish();
  return st;
}

template <class L>
void AlignerT<L>::start_fine(const models::ImuSample& s) noexcept {
  const double lat = site_.lat_rad;
  result_.t_coarse = s.t;
  result_.f_b = coarse_.specific_force_b();
  result_.w_ie_b = coarse_.earth_rate_b();
  result_.block_deviation_m_s2 = coarse_.max_block_deviation_m_s2();
  const double g = models::earth::gravity_n(lat, site_.height_m).norm(), w = models::earth::rate();
  if (result_.block_deviation_m_s2 > align_.max_block_deviation_m_s2) return fail(AlignFailure::Moving);
  if (std::abs(result_.f_b.norm() - g) > align_.max_gravity_error * g) return fail(AlignFailure::NotGravity);
  if (std::abs(result_.w_ie_b.norm() - w) > align_.max_earth_rate_error * w) return fail(AlignFailure::NotEarthRate);
  result_.C_b_n_coarse = coarse_.C_b_n(lat, site_.height_m);
  const InitialSigma& i = cfg_.initial;
  result_.coarse_sigma =
      align_.coarse_sigma_factor * nav::coarse_alignment_sigma(coarse_.duration_s(), lat, i.accel_bias.head<2>().maxCoeff(),
                                                               i.gyro_bias.head<2>().maxCoeff(), cfg_.noise.accel_vrw,
                                                               cfg_.noise.gyro_arw);
  nav::NavState x0;
  x0.t = s.t;
  x0.q_s_n = Eigen::Quaterniond(result_.C_b_n_coarse * rotation::C_s_to_b(s.enc_x, s.enc_z)).normalized();
  x0.position = site_;
  // the sample that ends the coarse part is the fine part's initial epoch: its increments are
  // not used again
  filter_.emplace(cfg_, x0, s, prior_, site_);
  filter_->set_initial_attitude_covariance(result_.coarse_sigma.cwiseAbs2().asDiagonal());
  phase_ = AlignPhase::Fine;
}

template <class L>
void AlignerT<L>::finish() noexcept {
  const CalibrationFilterT<L>& f = *filter_;
  result_.t_end = f.time();
  result_.state = f.nav_state();
  result_.calibration = f.estimate().calibration;
  result_.zupts_accepted = f.stats().zupt_accepted;
  result_.zupts_rejected = f.stats().zupt_rejected;
  const double made = static_cast<double>(result_.zupts_accepted + result_.zupts_rejected);
  // C_b^n = C_s^n C_b^s: φ of C_s^n is φ of C_b^n (the error multiplies from the left)
  result_.C_b_n = result_.state.q_s_n.toRotationMatrix() * rotation::C_s_to_b(last_enc_x_, last_enc_z_).transpose();
  result_.P_phi = blk<L::att, L::att>(f.covariance());
  result_.angles = nav::base_angles(result_.C_b_n);
  const Eigen::Matrix3d J = nav::base_angles_jacobian(result_.C_b_n);
  result_.angles_sigma = (J * result_.P_phi * J.transpose()).diagonal().cwiseMax(0.0).cwiseSqrt();
  if (made > 0.0 && static_cast<double>(result_.zupts_rejected) > align_.max_rejected_zupts * made)
    return fail(AlignFailure::ZuptsRejected);
  phase_ = AlignPhase::Done;
}

template class AlignerT<PaperLayout>;
template class AlignerT<FullLayout>;
template class AlignerT<FullGyroScaleLayout>;
template class AlignerT<FullScaleLayout>;

}  // namespace rins::filter
