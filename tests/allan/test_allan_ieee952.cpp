// filter/analysis/allan: the full IEEE 952 model (fit_ieee952) on synthetic rate-integrating data
// whose terms are known by construction: a quantized accumulated angle (quantum q: Q = q/√12,
// the quantization error randomized by a large dither angle that is stripped exactly, as in a
// ring-laser gyro), white rate noise, flicker noise synthesized as a sum of first-order Markov
// processes two per decade (its 1/f level from the spectra, checked against the exact Allan
// variance of the sum), a rate random walk, a rate ramp and a residual sinusoidal dither.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "filter/analysis/allan.hpp"

namespace rins::test {
namespace {

using filter::AllanCurve;
using filter::Ieee952Fit;
using filter::Ieee952Model;

constexpr double kFlickerFloor = 2.0 * std::numbers::ln2 / std::numbers::pi;  // AVAR / B² of the floor
constexpr double kPi = std::numbers::pi;

/// A synthetic static sensor, rates in a unit u (think deg/h), τ0 s apart.
struct Synthetic {
  double tau0_s = 0.01;
  double duration_s = 1860.0;
  double quantum = 0.0;  ///< angle quantum q, u·s (0: not quantized)
  double N = 0.0;        ///< white rate noise, u·√s
  double B = 0.0;        ///< flicker rate noise, u
  double K = 0.0;        ///< rate random walk, u/√s
  double R = 0.0;        ///< rate ramp, u/s
  double sine_amplitude = 0.0, sine_hz = 0.0;  ///< residual dither rate a sin(2π f t), u
  double constant_rate = 15.0;                 ///< u (an Earth-rate component)
  std::uint64_t seed = 1;
};

// Flicker by a bank of first-order Markov processes with correlation times T_i = T_lo r^i,
// r = √10, each of variance c. Their two-sided spectra 2cT/(1 + (2πfT)²) summed over ln T with
// density 1/ln r give c/(2 f ln r) inside the band, the IEEE 952 flicker spectrum B²/(2π f) when
// c = B² ln r/π.
constexpr double kBankRatio = 3.1622776601683795;
constexpr double kBankLo = 0.01, kBankHi = 1e6;
std::vector<double> bank_times() {
  std::vector<double> T;
  for (double t = kBankLo; t <= kBankHi * 1.0001; t *= kBankRatio) T.push_back(t);
  return T;
}
double bank_variance(double B) { return B * B * std::log(kBankRatio) / kPi; }

/// The phase x_0 … x_M (u·s) of the sensor.
std::vector<double> synthesize(const Synthetic& s) {
  const auto M = static_cast<std::size_t>(std::llround(s.duration_s / s.tau0_s));
  std::mt19937_64 rng(s.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double dt = s.tau0_s;
  const std::vector<double> T = bank_times();
  const double c = bank_variance(s.B);
  std::vector<double> g(T.size()), phi(T.size()), drive(T.size());
  for (std::size_t i = 0; i < T.size(); ++i) {
    phi[i] = std::exp(-dt / T[i]);
    drive[i] = std::sqrt(c * (1.0 - phi[i] * phi[i]));
    g[i] = std::sqrt(c) * gauss(rng);  // stationary start
  }
  // the dither angle: 1000 quanta at 461.8 Hz (an alias of golden-ratio phase), its amplitude
  // randomly modulated by ±20 % from sample to sample (the random dither of an RLG)
  const double dither_amplitude = 1000.0 * s.quantum, dither_hz = 100.0 * (4.0 + 0.5 * (std::sqrt(5.0) - 1.0));
  std::uniform_real_distribution<double> jitter(0.8, 1.2);
  double theta = 0.0, walk = 0.0;
  std::vector<double> x(M + 1);
  for (std::size_t k = 0;; ++k) {
    const double t = static_cast<double>(k) * dt;
    if (s.quantum > 0.0) {
      const double d = dither_amplitude * jitter(rng) * std::sin(2.0 * kPi * dither_hz * t);
      x[k] = s.quantum * std::round((theta + d) / s.quantum) - d;  // counted, then the dither stripped
    } else {
      x[k] = theta;
    }
    if (k == M) break;
    double rate = s.constant_rate + walk + s.R * (t + 0.5 * dt);  // the ramp's mean over the interval
    for (std::size_t i = 0; i < T.size(); ++i) {
      rate += g[i];
      g[i] = phi[i] * g[i] + drive[i] * gauss(rng);
    }
    theta += rate * dt + s.N * std::sqrt(dt) * gauss(rng);
    if (s.sine_amplitude > 0.0) {
      const double w = 2.0 * kPi * s.sine_hz;
      theta += s.sine_amplitude / w * (std::cos(w * t) - std::cos(w * (t + dt)));
    }
    walk += s.K * std::sqrt(dt) * gauss(rng);
  }
  return x;
}

/// The sinusoid's exact Allan variance: a² sin⁴(π f τ)/(π f τ)².
double sine_avar(double a, double f, double tau) {
  const double u = kPi * f * tau, s = std::sin(u);
  return a * a * s * s * s * s / (u * u);
}

Ieee952Model truth_of(const Synthetic& s) {
  Ieee952Model m;
  m.coef = {s.quantum / std::sqrt(12.0), s.N, s.B, s.K, s.R};
  return m;
}

void print_fit(const char* what, const Ieee952Fit& fit, const Ieee952Model& truth) {
  std::printf("[measured] %s:", what);
  for (int j = 0; j < filter::kIeee952Terms; ++j) {
    const double t = truth.coef[static_cast<std::size_t>(j)], f = fit.model.coef[static_cast<std::size_t>(j)];
    if (fit.supported[static_cast<std::size_t>(j)])
      std::printf(" %s %.4g (truth %.4g, ×%.4f, LR %.3g)", filter::ieee952_symbol(j), f, t, t > 0 ? f / t : 0.0,
                  fit.lr[static_cast<std::size_t>(j)]);
    else
      std::printf(" %s unsupported (truth %.4g, LR %.3g)", filter::ieee952_symbol(j), t,
                  fit.lr[static_cast<std::size_t>(j)]);
  }
  std::printf("; %zu bumps\n", fit.bumps.size());
  for (const auto& b : fit.bumps)
    std::printf("[measured]   bump τ %.4g … %.4g s, peak ×%.4g (%.3g dB) at %.4g s\n", b.tau_first_s, b.tau_last_s,
                b.excess, b.excess_db(), b.tau_peak_s);
}

TEST(Ieee952, TermsHaveTheirClosedForms) {
  // each term's Allan variance, per the header's table
  Ieee952Model m;
  m.coef = {2.0, 0.0, 0.0, 0.0, 0.0};
  EXPECT_DOUBLE_EQ(m.avar(0.5), 3.0 * 4.0 / 0.25);
  m.coef = {0.0, 3.0, 0.0, 0.0, 0.0};
  EXPECT_DOUBLE_EQ(m.avar(2.0), 9.0 / 2.0);
  m.coef = {0.0, 0.0, 1.5, 0.0, 0.0};
  EXPECT_DOUBLE_EQ(m.avar(7.0), kFlickerFloor * 2.25);
  m.coef = {0.0, 0.0, 0.0, 0.2, 0.0};
  EXPECT_DOUBLE_EQ(m.avar(30.0), 0.04 * 10.0);
  m.coef = {0.0, 0.0, 0.0, 0.0, 0.1};
  EXPECT_DOUBLE_EQ(m.avar(10.0), 0.01 * 50.0);
  // Wilson–Hilferty against tabulated χ² quantiles (its known accuracy, ~1 % at ν ≥ 10 in this
  // tail): χ²(10) 0.999 = 29.588, χ²(100) 0.999 = 149.449, χ²(1000) 0.9999 = 1178.2
  EXPECT_NEAR(filter::chi2_upper_over_nu(1e-3, 10.0) * 10.0 / 29.588, 1.0, 0.01);
  EXPECT_NEAR(filter::chi2_upper_over_nu(1e-3, 100.0) * 100.0 / 149.449, 1.0, 0.001);
  AllanCurve two(2);
  two[0].tau_s = 1.0, two[0].adev = 1.0, two[0].edf = 10.0;
  two[1].tau_s = 2.0, two[1].adev = 0.7, two[1].edf = 5.0;
  filter::Ieee952Options bad;
  bad.term_alpha = 0.0;
  EXPECT_THROW(filter::fit_ieee952(two, bad), std::invalid_argument);
  bad = {};
  bad.bump_alpha = 1.0;
  EXPECT_THROW(filter::fit_ieee952(two, bad), std::invalid_argument);
  // a noiseless sensor (adev 0 but at one point): no term, no point fitted
  two[1].adev = 0.0;
  for (const AllanCurve& c : {AllanCurve{}, two}) {
    const Ieee952Fit none = filter::fit_ieee952(c);
    for (int j = 0; j < filter::kIeee952Terms; ++j) EXPECT_FALSE(none.supported[static_cast<std::size_t>(j)]);
    EXPECT_TRUE(none.bumps.empty());
    EXPECT_EQ(none.used, std::vector<bool>(c.size(), false));
  }
}

TEST(Ieee952, SyntheticTermsHaveTheirAllanVariance) {
  // the flicker bank: the exact Allan variance of the sum is the IEEE 952 floor inside the band
  // (two decades in from its ends; it falls below outside, by 2.5 % one and a half decades in)
  const double B = 0.1, c = bank_variance(B);
  double worst = 0.0;
  for (double tau = 100.0 * kBankLo; tau <= kBankHi / 100.0; tau *= 1.1) {
    double avar = 0.0;
    for (const double T : bank_times()) avar += filter::gauss_markov_avar(std::sqrt(c), T, tau);
    worst = std::max(worst, std::abs(avar / (kFlickerFloor * B * B) - 1.0));
  }
  std::printf("[measured] flicker bank: Allan variance within %.3g %% of (2 ln2/π)B² over τ = %g … %g s\n",
              100.0 * worst, 100.0 * kBankLo, kBankHi / 100.0);
  EXPECT_LT(worst, 0.01);
  // the quantized angle alone (plus the dither, stripped) is white phase noise of variance q²/12
  Synthetic s;
  s.quantum = 0.1, s.duration_s = 600.0, s.seed = 3;
  const AllanCurve q = filter::allan_deviation_phase(synthesize(s), s.tau0_s);
  for (std::size_t j = 0; j < 6; ++j)
    EXPECT_NEAR(q[j].adev / std::sqrt(3.0 * s.quantum * s.quantum / 12.0) * q[j].tau_s, 1.0, 0.02) << q[j].tau_s;
  // the sinusoid alone against its closed form
  Synthetic w;
  w.sine_amplitude = 1.0, w.sine_hz = 2.0, w.duration_s = 300.0, w.constant_rate = 0.0;
  const AllanCurve sw = filter::allan_deviation_phase(synthesize(w), w.tau0_s, {filter::AllanKind::Overlapping, 10});
  for (const auto& p : sw)
    if (p.tau_s < 2.0) {
      EXPECT_NEAR(p.adev * p.adev, sine_avar(1.0, 2.0, p.tau_s), 0.02 * sine_avar(1.0, 2.0, p.tau_s) + 1e-4);
    }
}

// Q, N, B and K each dominating in turn (Q below 0.1 s, N to 3 s, B to 30 s, K beyond), 8 h at
// 100 Hz, three seeds.
TEST(Ieee952, RecoversQuantizationWhiteFlickerAndRateRandomWalk) {
  Synthetic s;
  s.duration_s = 8.0 * 3600.0;
  s.quantum = 0.1;                                            // 0.1″ in deg/h·s: Q = 0.0289
  s.N = std::sqrt(3.0 * s.quantum * s.quantum / 12.0 / 0.1);  // Q and N cross at 0.1 s
  s.B = std::sqrt(s.N * s.N / 3.0 / kFlickerFloor);            // N and B at 3 s
  s.K = std::sqrt(3.0 * kFlickerFloor * s.B * s.B / 30.0);     // B and K at 30 s
  const Ieee952Model truth = truth_of(s);
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    s.seed = seed;
    const AllanCurve curve = filter::allan_deviation_phase(synthesize(s), s.tau0_s);
    const Ieee952Fit fit = filter::fit_ieee952(curve);
    char what[64];
    std::snprintf(what, sizeof what, "Q+N+B+K, 8 h, seed %u", static_cast<unsigned>(seed));
    print_fit(what, fit, truth);
    for (int j = 0; j < 4; ++j) {
      EXPECT_TRUE(fit.supported[static_cast<std::size_t>(j)]) << filter::ieee952_symbol(j) << " seed " << seed;
      EXPECT_NEAR(fit.model.coef[static_cast<std::size_t>(j)] / truth.coef[static_cast<std::size_t>(j)], 1.0, 0.10)
          << filter::ieee952_symbol(j) << " seed " << seed;
    }
    EXPECT_FALSE(fit.supported[filter::kTermRateRamp]) << "seed " << seed;
    EXPECT_TRUE(fit.bumps.empty()) << "seed " << seed;
  }
}

// A navigation-grade RLG record like PSINS's: 31 min at 100 Hz, 0.1″ quanta, ARW 0.002 deg/√h and
// no floor within reach; with and without a residual 2 Hz dither of 1 deg/h.
TEST(Ieee952, FlagsADitherHumpAndExcludesIt) {
  Synthetic s;
  s.duration_s = 1860.0;
  s.quantum = 0.1;
  s.N = 0.002 * 60.0;  // deg/h·√s
  const Ieee952Model truth = truth_of(s);
  for (const bool hump : {false, true}) {
    s.seed = 7;
    s.sine_amplitude = hump ? 1.0 : 0.0, s.sine_hz = 2.0;
    const AllanCurve curve = filter::allan_deviation_phase(synthesize(s), s.tau0_s, {filter::AllanKind::Overlapping, 10});
    const Ieee952Fit fit = filter::fit_ieee952(curve);
    print_fit(hump ? "RLG 31 min with a 2 Hz 1 deg/h dither" : "RLG 31 min, no dither", fit, truth);
    for (int j = 0; j < 2; ++j) {
      EXPECT_TRUE(fit.supported[static_cast<std::size_t>(j)]) << filter::ieee952_symbol(j);
      EXPECT_NEAR(fit.model.coef[static_cast<std::size_t>(j)] / truth.coef[static_cast<std::size_t>(j)], 1.0, 0.10)
          << filter::ieee952_symbol(j) << (hump ? " with the hump" : "");
    }
    for (int j = 2; j < 5; ++j) EXPECT_FALSE(fit.supported[static_cast<std::size_t>(j)]) << filter::ieee952_symbol(j);
    if (!hump) {
      EXPECT_TRUE(fit.bumps.empty());
      continue;
    }
    // the sinusoid's Allan deviation peaks at π f τ = 1.1656 (τ = 0.186 s here) and has lobes
    // between its zeros at τ = k/f: each lobe that stands out of the noise is a bump
    const double tau_peak = 1.1656 / (kPi * s.sine_hz);
    ASSERT_GE(fit.bumps.size(), 1u);
    EXPECT_LE(fit.bumps[0].tau_first_s, tau_peak);
    EXPECT_GE(fit.bumps[0].tau_last_s, tau_peak);
    for (std::size_t i = 0; i < curve.size(); ++i) {
      const double noise = truth.avar(curve[i].tau_s), share = sine_avar(1.0, s.sine_hz, curve[i].tau_s) / noise;
      const filter::AllanBump* in = nullptr;
      for (const auto& b : fit.bumps)
        if (i >= b.first && i <= b.last) in = &b;
      EXPECT_EQ(in == nullptr, fit.used[i]) << "τ " << curve[i].tau_s;
      if (in) {
        EXPECT_GT(share, 0.005) << "flagged at τ " << curve[i].tau_s << " s where the sinusoid adds " << share;
        if (curve[i].tau_s == in->tau_peak_s) {  // the excess against the exact one
          EXPECT_NEAR(in->excess / std::sqrt(1.0 + share), 1.0, 0.05) << "peak at " << in->tau_peak_s;
        }
      }
      if (share > 0.5) {
        EXPECT_TRUE(in) << "not flagged at τ " << curve[i].tau_s << " s where the sinusoid adds " << share;
      }
    }
  }
}

TEST(Ieee952, RecoversARateRamp) {
  Synthetic s;
  s.duration_s = 2.0 * 3600.0;
  s.tau0_s = 0.1;
  s.N = 0.1;
  s.R = std::sqrt(2.0 * s.N * s.N / std::pow(200.0, 3.0));  // N and R cross at 200 s
  const Ieee952Model truth = truth_of(s);
  s.seed = 5;
  const Ieee952Fit fit = filter::fit_ieee952(filter::allan_deviation_phase(synthesize(s), s.tau0_s));
  print_fit("N+R, 2 h", fit, truth);
  EXPECT_TRUE(fit.supported[filter::kTermWhite]);
  EXPECT_TRUE(fit.supported[filter::kTermRateRamp]);
  EXPECT_NEAR(fit.model.coef[filter::kTermWhite] / s.N, 1.0, 0.10);
  EXPECT_NEAR(fit.model.coef[filter::kTermRateRamp] / s.R, 1.0, 0.10);
  EXPECT_FALSE(fit.supported[filter::kTermQuantization]);
  EXPECT_FALSE(fit.supported[filter::kTermFlicker]);
  EXPECT_TRUE(fit.bumps.empty());
}

}  // namespace
}  // namespace rins::test
