#include "filter/engine.hpp"

#include <algorithm>
#include <cmath>

namespace rins::filter {

const char* to_string(ModelVerdict::Fit f) noexcept {
  switch (f) {
    case ModelVerdict::Fit::TooEarly: return "too early";
    case ModelVerdict::Fit::Fits: return "fits";
    case ModelVerdict::Fit::DoesNotFit: return "does not fit";
  }
  return "?";
}

ModelVerdict model_verdict(const FilterStats& s, double gate_chi2) noexcept {
  ModelVerdict v;
  v.zupts = s.zupt_accepted + s.zupt_rejected;
  if (v.zupts == 0) return v;
  v.rejected_fraction = static_cast<double>(s.zupt_rejected) / static_cast<double>(v.zupts);
  const double k = static_cast<double>(s.zupt_accepted);
  v.nis_mean = s.zupt_accepted > 0 ? s.zupt_nis_sum / k : 0.0;
  // χ²(3) has variance 6; the gate truncates its tail, which lowers the mean by less than 0.02
  const double half = ModelVerdict::kBandSigmas * std::sqrt(6.0 / std::max(k, 1.0));
  v.nis_low = 3.0 - half;
  v.nis_high = 3.0 + half;
  if (v.zupts < ModelVerdict::kMinZupts) return v;
  const bool gated_out = gate_chi2 > 0.0 && v.rejected_fraction >= ModelVerdict::kMaxRejected;
  const bool nis_low = v.nis_mean < v.nis_low, nis_high = v.nis_mean > v.nis_high;
  v.fit = gated_out || nis_low || nis_high ? ModelVerdict::Fit::DoesNotFit : ModelVerdict::Fit::Fits;
  if (gated_out)
    v.reason = "the gate rejects 1 % of the ZUPTs or more (0.1 % expected)";
  else if (nis_high)
    v.reason = "the ZUPT innovations are larger than the covariance predicts (NIS mean above its band)";
  else if (nis_low)
    v.reason = "the ZUPT innovations are smaller than the covariance predicts (NIS mean below its band)";
  return v;
}

Engine::Engine(const EngineConfig& c, const models::ImuSample& first)
    : config_(c),
      filter_(c.filter, nav::initial_nav_state(c.site, first, c.initial_errors), first, c.prior, c.site.position) {}

Engine::Engine(const EngineConfig& c, CalibrationFilter&& f) : config_(c), filter_(std::move(f)) {}

Engine Engine::restore(const EngineConfig& c, std::span<const std::uint8_t> snapshot) {
  return Engine(c, CalibrationFilter::restore(c.filter, snapshot));
}

CalibrationVector Engine::calibration_residual() const noexcept {
  return estimated_residual(filter_.estimate(), config_.prior);
}

std::span<const std::string_view> Engine::state_names() noexcept { return Layout::state_names; }

}  // namespace rins::filter
