#include "filter/engine.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace rins::filter {

const char* to_string(ModelVerdict::Fit f) noexcept {
  switch (f) {
    case ModelVerdict::Fit::TooEarly: return "too early";
    case ModelVerdict::Fit::Fits: return "fits";
    case ModelVerdict::Fit::DoesNotFit: return "does not fit";
  }
  return "?";
}

namespace {

/// Mean and variance of a χ²(3) variable conditioned on being below `gate` (gate <= 0: none).
/// With F_k the χ²(k) CDF: P = F_3(g), E[X; X<g] = 3 F_5(g), E[X²; X<g] = 15 F_7(g), and for odd k
/// F_{k+2}(x) = F_k(x) − (x/2)^{k/2} e^{−x/2} / Γ(k/2 + 1).
void truncated_chi2_3(double gate, double& mean, double& var) noexcept {
  if (!(gate > 0.0)) {
    mean = 3.0;
    var = 6.0;
    return;
  }
  const double h = 0.5 * gate;
  const double F3 = std::erf(std::sqrt(h)) - std::sqrt(4.0 * h / std::numbers::pi) * std::exp(-h);
  const double F5 = F3 - std::pow(h, 1.5) * std::exp(-h) / std::tgamma(2.5);
  const double F7 = F5 - std::pow(h, 2.5) * std::exp(-h) / std::tgamma(3.5);
  mean = 3.0 * F5 / F3;
  var = 15.0 * F7 / F3 - mean * mean;
}

}  // namespace

ModelVerdict model_verdict(const FilterStats& s, double gate_chi2) noexcept {
  ModelVerdict v;
  v.zupts = s.zupt_accepted + s.zupt_rejected;
  if (v.zupts == 0) return v;
  v.rejected_fraction = static_cast<double>(s.zupt_rejected) / static_cast<double>(v.zupts);
  const double k = static_cast<double>(s.zupt_accepted);
  v.nis_mean = s.zupt_accepted > 0 ? s.zupt_nis_sum / k : 0.0;
  double mean = 0.0, var = 0.0;
  truncated_chi2_3(gate_chi2, mean, var);
  const double half = std::max(ModelVerdict::kBandSigmas * std::sqrt(var / std::max(k, 1.0)),
                               ModelVerdict::kNisTolerance * mean);
  v.nis_low = mean - half;
  v.nis_high = mean + half;
  if (v.zupts < ModelVerdict::kMinZupts) return v;
  const bool gated_out = gate_chi2 > 0.0 && v.rejected_fraction >= ModelVerdict::kMaxRejected;
  const bool nis_low = v.nis_mean < v.nis_low, nis_high = v.nis_mean > v.nis_high;
  v.fit = gated_out || nis_low || nis_high ? ModelVerdict::Fit::DoesNotFit : ModelVerdict::Fit::Fits;
  if (gated_out)
    v.reason = "the gate rejects 1 % of the ZUPTs or more";
  else if (nis_high)
    v.reason = "the ZUPT innovations are larger than the covariance predicts (NIS mean above its band)";
  else if (nis_low)
    v.reason = "the ZUPT innovations are smaller than the covariance predicts (NIS mean below its band)";
  return v;
}

Engine::Engine(const EngineConfig& c, const models::ImuSample& first)
    : config_(c),
      filter_(c.filter, nav::initial_nav_state(c.site, first, c.initial_errors), first, c.prior, c.site.position) {}

namespace {
CalibrationFilter released(const EngineConfig& c, Aligner&& a) {
  if (!a.done())
    throw std::invalid_argument(std::string("engine: the alignment is not done (") +
                                (a.phase() == AlignPhase::Failed ? to_string(a.failure()) : "still aligning") + ")");
  try {  // the snapshot carries the configuration and refuses another one
    (void)CalibrationFilter::restore(c.filter, a.filter()->save());
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument("engine: the aligner ran with another filter configuration than config.filter");
  }
  return std::move(a).release();
}
}  // namespace

Engine::Engine(const EngineConfig& c, Aligner&& a) : config_(c), filter_(released(c, std::move(a))) {}

Engine::Engine(const EngineConfig& c, CalibrationFilter&& f) : config_(c), filter_(std::move(f)) {}

Engine Engine::restore(const EngineConfig& c, std::span<const std::uint8_t> snapshot) {
  return Engine(c, CalibrationFilter::restore(c.filter, snapshot));
}

CalibrationVector Engine::calibration_residual() const noexcept {
  return estimated_residual(filter_.estimate(), config_.prior);
}

std::span<const std::string_view> Engine::state_names() noexcept { return DefaultLayout::state_names; }

}  // namespace rins::filter
