#pragma once
// --align S of `rins navigate` and `rins calibrate`: the alignment of a base at rest
// (filter/alignment.hpp) over the first S seconds of a log or a simulation, its errors against a
// truth when there is one, and its printed summary.

#include <functional>
#include <iosfwd>
#include <string>

#include <Eigen/Core>

#include "config/scenario.hpp"
#include "filter/alignment.hpp"
#include "tools/csv.hpp"
#include "tools/pipeline.hpp"

namespace rins::tools {

struct AlignmentSummary {
  double window_s = 0.0;                                     ///< S
  filter::AlignmentResult result;
  bool have_truth = false;
  nav::BaseAngles truth_angles;                              ///< true base attitude at t_end (with a truth)
  Eigen::Vector3d angle_errors = Eigen::Vector3d::Zero();    ///< aligned − true heading, pitch, roll, rad
  Eigen::Vector3d phi_error = Eigen::Vector3d::Zero();       ///< φ of the aligned attitude against the truth, ENU, rad
};

/// The alignment settings of --align S (filter::AlignmentConfig's defaults otherwise).
filter::AlignmentConfig alignment_config(double window_s);

/// Feeds `stream`, at its initial epoch, into `aligner` until the alignment is done; the stream
/// is then at the sample that ends it (t_end). Throws InputError "--align S: <reason> (<where>)"
/// when the alignment fails (the unit moved, ...) or the source ends before t0 + S; LogError on a
/// refused sample. `each` (if set) runs after every sample pushed.
template <class L>
AlignmentSummary run_alignment(filter::AlignerT<L>& aligner, SampleStream& stream,
                               const std::function<void()>& each = {});

/// The alignment alone over `source` with the scenario's prior, filter and site position.
AlignmentSummary align_source(const config::Scenario& scenario, const SampleSource& source, double window_s);

/// The scenario with the site attitude of the alignment (the base angles of C_b^n) and no
/// nav.initial attitude error: for the stages that start from the site attitude (smoother, fit).
config::Scenario with_aligned_site(const config::Scenario& scenario, const AlignmentSummary& a);

/// The navigation start the alignment hands on: its state at t_end and its compensation.
NavStart navigation_start(const AlignmentSummary& a);

/// "aligned over ... : heading H deg ± σ arcsec, pitch ..., roll ..." (+ the errors with a truth).
void print_alignment(std::ostream& os, const AlignmentSummary& a);

}  // namespace rins::tools
