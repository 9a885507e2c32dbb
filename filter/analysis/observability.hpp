#pragma once
// Observability of the calibration states under a rotation scheme, by covariance analysis
// (docs/DESIGN.md §3.4): the filter runs over a noise-free simulation of the scheme whose truth is
// the prior and whose navigation starts without error, so that its covariance evolves exactly
// as the linearized model dictates (innovations are zero; the estimates do not move). The
// degree of observability of state i is its covariance reduction σ_T/σ₀ (η = σ₀/σ_T) after
// the run, with the filter's initial σ₀ and process noise:
//   observable   σ_T/σ₀ < 0.1   (the data determine the state to a tenth of the prior)
//   weak         0.1 … 0.5
//   unobservable σ_T/σ₀ > 0.5   (at most a quarter of the prior variance removed)
// The correlations of Δβ_ax with ∇_x and of Δβ_ay with ∇_y are reported too: with Z always up
// f_z = g and the accelerometer error δf_x = ∇_x + g Δβ_ax (δf_y = ∇_y − g Δβ_ay) shows only
// the sum, so the two stay strongly correlated until X flips turn f_z to −g.

#include <array>
#include <string_view>
#include <vector>

#include "filter/analysis/consistency.hpp"

namespace rins::filter {

enum class Observability { Observable, Weak, Unobservable };
inline constexpr double kObservableRatio = 0.1;    ///< σ_T/σ₀ below: observable
inline constexpr double kUnobservableRatio = 0.5;  ///< σ_T/σ₀ above: unobservable
const char* to_string(Observability o);
Observability classify(double sigma_ratio);

struct StateObservability {
  std::string_view name;               ///< the layout's state_names
  CalState state{Quantity::GyroBias};  ///< what the state is
  double sigma0 = 0.0, sigma_T = 0.0;  ///< SI
  double ratio() const { return sigma_T / sigma0; }
  double eta() const { return sigma0 / sigma_T; }
  Observability klass() const { return classify(ratio()); }
};

struct ObservabilityResult {
  double duration_s = 0.0;
  LayoutKind layout = LayoutKind::Paper;     ///< the filter's (setup.filter.layout)
  std::vector<StateObservability> states;    ///< the calibration states, layout order
  double corr_dbeta_ax_accel_x = 0.0, corr_dbeta_ay_accel_y = 0.0;  ///< at the end
  std::uint64_t health_failures = 0;
};

/// Covariance analysis of `setup` over setup.sim.duration_s (noise, bump and truth of the
/// simulation are replaced as described above; the filter's configuration, its layout included,
/// is used as given).
ObservabilityResult analyze_observability(const SimulationSetup& setup);

}  // namespace rins::filter
