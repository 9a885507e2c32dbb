#include "tools/align.hpp"

#include <cmath>
#include <cstdio>
#include <optional>
#include <numbers>
#include <ostream>

#include "models/units.hpp"
#include "nav/alignment.hpp"
#include "rotation/kinematics.hpp"

namespace rins::tools {

filter::AlignmentConfig alignment_config(double window_s) {
  filter::AlignmentConfig a;
  a.window_s = window_s;
  return a;
}

namespace {
std::string window_text(double S) { return "--align " + format_double(S); }
std::string fixed(double v, int decimals) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}
}  // namespace

template <class L>
AlignmentSummary run_alignment(filter::AlignerT<L>& aligner, SampleStream& stream, const std::function<void()>& each) {
  AlignmentSummary out;
  out.window_s = aligner.config().window_s;
  const double t0 = stream.sample().t;
  while (!aligner.done()) {
    if (aligner.phase() == filter::AlignPhase::Failed)
      throw InputError(window_text(out.window_s) + ": " + filter::to_string(aligner.failure()) + " (at t = " +
                       format_double(stream.sample().t) + " s, " + stream.where() + ")");
    if (!stream.next())
      throw InputError(window_text(out.window_s) + ": the alignment window is longer than the data: it ends at t = " +
                       format_double(stream.sample().t) + " s, " + format_double(stream.sample().t - t0) +
                       " s after its first sample (" + stream.where() + ")");
    const filter::PushStatus st = aligner.push(stream.sample());
    if (!filter::consumed(st)) stream.fail(std::string("alignment: ") + filter::to_string(st));
    if (each) each();
  }
  out.result = aligner.result();
  if (const models::TruthState* t = stream.truth()) {
    out.have_truth = true;
    const Eigen::Matrix3d C_b_n_true =
        t->q_s_n.toRotationMatrix() * rotation::C_s_to_b(stream.sample().enc_x, stream.sample().enc_z).transpose();
    out.truth_angles = nav::base_angles(C_b_n_true);
    const nav::BaseAngles& a = out.result.angles;
    out.angle_errors = {std::remainder(a.heading_rad - out.truth_angles.heading_rad, 2 * std::numbers::pi),
                        a.pitch_rad - out.truth_angles.pitch_rad,
                        std::remainder(a.roll_rad - out.truth_angles.roll_rad, 2 * std::numbers::pi)};
    out.phi_error = nav::attitude_error(Eigen::Quaterniond(out.result.C_b_n), Eigen::Quaterniond(C_b_n_true));
  }
  return out;
}

template AlignmentSummary run_alignment<filter::PaperLayout>(filter::AlignerT<filter::PaperLayout>&, SampleStream&,
                                                                     const std::function<void()>&);
template AlignmentSummary run_alignment<filter::FullLayout>(filter::AlignerT<filter::FullLayout>&, SampleStream&,
                                                                     const std::function<void()>&);
template AlignmentSummary run_alignment<filter::FullGyroScaleLayout>(filter::AlignerT<filter::FullGyroScaleLayout>&,
                                                                     SampleStream&, const std::function<void()>&);
template AlignmentSummary run_alignment<filter::FullScaleLayout>(filter::AlignerT<filter::FullScaleLayout>&,
                                                                 SampleStream&, const std::function<void()>&);

AlignmentSummary align_source(const config::Scenario& scenario, const SampleSource& source, double window_s) {
  SampleStream stream(source);
  return filter::with_layout(scenario.filter.layout, [&]<class L>(L) {
    std::optional<filter::AlignerT<L>> aligner;
    try {
      aligner.emplace(scenario.filter, scenario.prior, scenario.sim.site.position, alignment_config(window_s),
                      stream.sample());
    } catch (const std::invalid_argument& e) {
      throw InputError(window_text(window_s) + ": " + e.what());
    }
    return run_alignment(*aligner, stream);
  });
}

config::Scenario with_aligned_site(const config::Scenario& scenario, const AlignmentSummary& a) {
  config::Scenario s = scenario;
  s.sim.site.heading_rad = a.result.angles.heading_rad;
  s.sim.site.pitch_rad = a.result.angles.pitch_rad;
  s.sim.site.roll_rad = a.result.angles.roll_rad;
  s.nav.initial.attitude_error_rad.setZero();
  return s;
}

NavStart navigation_start(const AlignmentSummary& a) {
  NavStart s;
  s.t = a.result.t_end;
  s.state = a.result.state;
  s.calibration = a.result.calibration;
  return s;
}

void print_alignment(std::ostream& os, const AlignmentSummary& a) {
  const filter::AlignmentResult& r = a.result;
  const double as = units::kArcsecToRad, deg = units::kDegToRad;
  os << "alignment (" << window_text(a.window_s) << "): coarse " << fixed(r.t_coarse - r.t_start, 2) << " s, fine "
     << fixed(r.t_end - r.t_coarse, 2) << " s (t = " << fixed(r.t_start, 3) << " to " << fixed(r.t_end, 3)
     << " s), ZUPTs " << r.zupts_accepted << " accepted / " << r.zupts_rejected << " rejected\n"
     << "  heading " << fixed(r.angles.heading_rad / deg, 5) << " deg ± " << fixed(r.angles_sigma[0] / as, 2)
     << " arcsec, pitch " << fixed(r.angles.pitch_rad / deg, 5) << " deg ± " << fixed(r.angles_sigma[1] / as, 2)
     << " arcsec, roll " << fixed(r.angles.roll_rad / deg, 5) << " deg ± " << fixed(r.angles_sigma[2] / as, 2)
     << " arcsec (1σ)\n";
  if (a.have_truth)
    os << "  error against the truth: heading " << fixed(a.angle_errors[0] / as, 2) << ", pitch "
       << fixed(a.angle_errors[1] / as, 3) << ", roll " << fixed(a.angle_errors[2] / as, 3) << " arcsec\n";
}

}  // namespace rins::tools
