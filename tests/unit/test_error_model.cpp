// filter/error_model: every block of the analytic continuous F (docs/DESIGN.md §3.2) against the
// numerical Jacobian of an independent nonlinear model of the error dynamics, written here
// from first principles; RotatingBlocks::accumulate against a quadrature of continuous_F; and
// the ZUPT / known-position measurement models against their numerical Jacobians.
//
// The nonlinear model (conventions of the error state, docs/DESIGN.md §3.2):
//   truth    C = C_s^n, v (of O, ENU), (L, λ, h); calibration ε, ∇ (per accelerometer), the six
//            installation angles, lever arms r_x, r_y, r_z (in s); instantaneous ω = ω_is^s,
//            ω̇, f (specific force at O, in s); the true nav equations
//              Ċ = C[ω]× − [ω_in]× C,  v̇ = C f − (2ω_ie + ω_en)×v + g,
//              L̇ = v_N/(R_M+h), λ̇ = v_E/((R_N+h) cos L), ḣ = v_U;
//   sensors  ω̃ = ω + ε,  f̃_i = u_i·(f + ω̇×r_i + ω×(ω×r_i)) + ∇_i  (u_i rows of Eq 8);
//   nominal  from δx: Ĉ = exp(−[φ]×) C, v̂ = v + δv, L̂ = L + δp_N/(R_M+h),
//            λ̂ = λ + δp_E/((R_N+h) cos L), ĥ = h + δp_U (metric at the true position);
//            compensation = truth − residual (ε, ∇, β_ax, β_ay, r_y·e_{y,z}, r_z·e_{y,z});
//            the same nav equations driven by ω̂ = ω̃ − ε̂ and
//            f̂ = Ĉ_a_s (f̃ − ∇̂ − [û_i·(ω̇×r̂_i + ω×(ω×r̂_i))]_i);
//   error rate, exact (closed form from the two sets of rates, no small-angle step):
//     φ:  E = Ĉ Cᵀ = exp([ψ]×), ψ = −φ. From the two attitude equations
//         Ė Eᵀ = [w_E]×, w_E = Ĉ(ω̂ − ω) − ω̂_in + E ω_in, and Ė Eᵀ = [J_l(ψ) ψ̇]× (left
//         Jacobian of SO(3)), so φ̇ = −J_l(−φ)⁻¹ w_E;
//     δv̇ = v̂̇ − v̇;
//     δp: the time derivative of δp_E = (λ̂ − λ)(R_N(L)+h) cos L, δp_N = (L̂ − L)(R_M(L)+h),
//         δp_U = ĥ − h along both trajectories (product rule, including the metric's rate);
//     calibration states are constants: zero rates.

#include <gtest/gtest.h>

#include <GeographicLib/Constants.hpp>
#include <GeographicLib/LocalCartesian.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include <Eigen/LU>

#include "filter/error_model.hpp"
#include "filter/layout_ops.hpp"
#include "filter/state_layout.hpp"
#include "models/earth.hpp"
#include "models/imu_model.hpp"
#include "rotation/kinematics.hpp"
#include "models/units.hpp"

namespace rins::test {
namespace {

using filter::Block;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using rotation::skew;

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr int kStates = 20;

// ---------------------------------------------------------------------------------------------
// Truth and nominal states

/// Everything the truth is at one instant.
struct Truth {
  Matrix3d C_s_n = Matrix3d::Identity();
  Vector3d v_n = Vector3d::Zero();
  models::Geodetic pos;
  models::ImuParameters imu;  ///< true ε, ∇, installation angles, lever arms
  Vector3d w_is_s = Vector3d::Zero();
  Vector3d dw_is_s = Vector3d::Zero();
  Vector3d f_s = Vector3d::Zero();  ///< true specific force at O, in s
};

/// Navigation state (truth or computed).
struct NavState {
  Matrix3d C_s_n = Matrix3d::Identity();
  Vector3d v_n = Vector3d::Zero();
  models::Geodetic pos;
};

/// Right-hand side of the nav equations. The attitude equation Ċ = C[ω]× − [ω_in]× C is kept
/// as its two rates, from which the attitude-error rate is formed exactly.
struct NavRates {
  Vector3d w_is_s = Vector3d::Zero();  ///< ω in Ċ = C[ω]× − [ω_in]× C
  Vector3d w_in_n = Vector3d::Zero();  ///< ω_in
  Vector3d dv_n = Vector3d::Zero();
  double dlat = 0.0, dlon = 0.0, dh = 0.0;
};

double rm_h(const models::Geodetic& p) { return models::earth::radius_meridian(p.lat_rad) + p.height_m; }
double rn_h(const models::Geodetic& p) { return models::earth::radius_transverse(p.lat_rad) + p.height_m; }

NavRates nav_rates(const NavState& x, const Vector3d& w_is_s, const Vector3d& f_s) {
  namespace earth = models::earth;
  const Vector3d w_ie = earth::w_ie_n(x.pos.lat_rad);
  const Vector3d w_en = earth::w_en_n(x.pos.lat_rad, x.pos.height_m, x.v_n);
  NavRates r;
  r.w_is_s = w_is_s;
  r.w_in_n = w_ie + w_en;
  r.dv_n = x.C_s_n * f_s - (2.0 * w_ie + w_en).cross(x.v_n) + earth::gravity_n(x.pos.lat_rad, x.pos.height_m);
  r.dlat = x.v_n.y() / rm_h(x.pos);
  r.dlon = x.v_n.x() / (rn_h(x.pos) * std::cos(x.pos.lat_rad));
  r.dh = x.v_n.z();
  return r;
}

/// Specific force at a point r of the rigid IMU: f + ω̇×r + ω×(ω×r).
Vector3d force_at(const Vector3d& f, const Vector3d& w, const Vector3d& dw, const Vector3d& r) {
  return f + dw.cross(r) + w.cross(w.cross(r));
}

struct SensorOutputs {
  Vector3d gyro = Vector3d::Zero();   ///< ω̃, rad/s
  Vector3d accel = Vector3d::Zero();  ///< f̃_i per accelerometer, m/s^2
};

SensorOutputs sensor_outputs(const Truth& t) {
  const Matrix3d U = models::installation_matrix(t.imu.install);
  SensorOutputs s;
  s.gyro = (Matrix3d::Identity() + t.imu.gyro_scale_misalignment) * t.w_is_s + t.imu.gyro_bias;
  for (int i = 0; i < 3; ++i)
    s.accel[i] = (1.0 + t.imu.accel_scale[i]) * U.row(i).dot(force_at(t.f_s, t.w_is_s, t.dw_is_s, t.imu.lever_arm[i])) +
                 t.imu.accel_bias[i];
  return s;
}

/// Everything that depends on the layout, for each layout.
template <class L>
struct Checks {
using StateVec = filter::StateVector<L>;
using StateMat = filter::StateMatrix<L>;
static constexpr int kBlocks = static_cast<int>(L::blocks.size());

/// The compensation parameters belonging to δx: truth − residual.
static models::ImuParameters compensation(const Truth& t, const StateVec& dx) {
  models::ImuParameters c = t.imu;
  for (int k = 0; k < L::kCal; ++k) filter::parameter(c, L::cal_states[static_cast<std::size_t>(k)]) -= dx[L::kNav + k];
  return c;
}

/// f̂ = Ĉ_a_s ([(f̃_i − ∇̂_i)/(1 + k̂_i)]_i − [û_i·(ω̇×r̂_i + ω×(ω×r̂_i))]_i), with the true ω, ω̇ (encoders).
static Vector3d compensated_force(const models::ImuParameters& c, const Vector3d& accel, const Vector3d& w,
                           const Vector3d& dw) {
  const Matrix3d U = models::installation_matrix(c.install);
  Vector3d y = (accel - c.accel_bias).cwiseQuotient(Vector3d::Ones() + c.accel_scale);
  for (int i = 0; i < 3; ++i) y[i] -= U.row(i).dot(force_at(Vector3d::Zero(), w, dw, c.lever_arm[i]));
  return U.inverse() * y;
}

static NavState truth_nav(const Truth& t) { return {t.C_s_n, t.v_n, t.pos}; }

static NavState nominal_nav(const Truth& t, const StateVec& dx) {
  NavState x = truth_nav(t);
  x.C_s_n = rotation::rotvec_to_matrix(-filter::seg<L::att>(dx)) * t.C_s_n;
  x.v_n += filter::seg<L::vel>(dx);
  x.pos.lon_rad += dx[L::pos.idx] / (rn_h(t.pos) * std::cos(t.pos.lat_rad));
  x.pos.lat_rad += dx[L::pos.idx + 1] / rm_h(t.pos);
  x.pos.height_m += dx[L::pos.idx + 2];
  return x;
}

/// Left Jacobian of SO(3): d/dt exp([ψ]×) = [J_l(ψ) ψ̇]× exp([ψ]×).
static Matrix3d left_jacobian(const Vector3d& psi) {
  const double a = psi.norm();
  const Matrix3d S = skew(psi);
  // series below 1e-4 rad: the next terms are below 1e-18
  const double c1 = a < 1e-4 ? 0.5 - a * a / 24.0 : (1.0 - std::cos(a)) / (a * a);
  const double c2 = a < 1e-4 ? 1.0 / 6.0 - a * a / 120.0 : (a - std::sin(a)) / (a * a * a);
  return Matrix3d::Identity() + c1 * S + c2 * S * S;
}

/// d/dL of the radii of curvature, from the WGS84 ellipse: R_N = a/W, R_M = a(1−e²)/W³,
/// W = √(1 − e² sin² L).
struct RadiiRates {
  double drm_dlat, drn_dlat;
};
static RadiiRates radii_rates(double lat) {
  const double a = GeographicLib::Constants::WGS84_a(), f = GeographicLib::Constants::WGS84_f();
  const double e2 = f * (2.0 - f), s = std::sin(lat), c = std::cos(lat);
  const double W2 = 1.0 - e2 * s * s, W = std::sqrt(W2);
  return {3.0 * a * (1.0 - e2) * e2 * s * c / (W2 * W2 * W), a * e2 * s * c / (W2 * W)};
}

/// The exact nonlinear error rate δẋ at error δx (see the head of the file).
static StateVec error_rate(const Truth& t, const StateVec& dx) {
  const NavState x = truth_nav(t);
  const NavRates r = nav_rates(x, t.w_is_s, t.f_s);

  const SensorOutputs s = sensor_outputs(t);
  const models::ImuParameters c = compensation(t, dx);
  const NavState xh = nominal_nav(t, dx);
  const NavRates rh = nav_rates(xh, (Matrix3d::Identity() + c.gyro_scale_misalignment).inverse() * (s.gyro - c.gyro_bias), compensated_force(c, s.accel, t.w_is_s, t.dw_is_s));

  StateVec d = StateVec::Zero();
  const Matrix3d E = xh.C_s_n * x.C_s_n.transpose();
  const Vector3d w_E = xh.C_s_n * (rh.w_is_s - r.w_is_s) - rh.w_in_n + E * r.w_in_n;
  filter::seg<L::att>(d) = -left_jacobian(-filter::seg<L::att>(dx)).lu().solve(w_E);

  filter::seg<L::vel>(d) = rh.dv_n - r.dv_n;

  const double lat = x.pos.lat_rad, cl = std::cos(lat), sl = std::sin(lat);
  const double rm = rm_h(x.pos), rn = rn_h(x.pos);
  const RadiiRates dr = radii_rates(lat);
  const double dlat = xh.pos.lat_rad - lat, dlon = xh.pos.lon_rad - x.pos.lon_rad;
  const double metric_e_rate = (dr.drn_dlat * r.dlat + r.dh) * cl - rn * sl * r.dlat;  // d/dt (R_N+h) cos L
  const double metric_n_rate = dr.drm_dlat * r.dlat + r.dh;                            // d/dt (R_M+h)
  d[L::pos.idx] = (rh.dlon - r.dlon) * rn * cl + dlon * metric_e_rate;
  d[L::pos.idx + 1] = (rh.dlat - r.dlat) * rm + dlat * metric_n_rate;
  d[L::pos.idx + 2] = rh.dh - r.dh;
  return d;  // calibration rows stay zero: constants
}

static filter::ErrorModelPoint model_point(const Truth& t) {
  static thread_local filter::CompensationTerms terms;
  terms = filter::compensation_terms(t.imu);  // at δx = 0 the compensation equals the truth
  filter::ErrorModelPoint p;
  p.compensation = &terms;
  p.C_s_n = t.C_s_n;
  p.f_s = t.f_s;
  p.w_is_s = t.w_is_s;
  p.dw_is_s = t.dw_is_s;
  return p;
}

static StateMat analytic_F(const Truth& t) {
  return filter::continuous_F<L>(model_point(t), models::earth::local(t.pos.lat_rad, t.pos.height_m), t.v_n);
}

// ---------------------------------------------------------------------------------------------
// Random non-degenerate states

class StateSampler {
 public:
  explicit StateSampler(unsigned seed) : rng_(seed) {}

  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  double signed_uniform(double lo, double hi) { return (uniform(0.0, 1.0) < 0.5 ? -1.0 : 1.0) * uniform(lo, hi); }
  /// A vector of random direction and a norm uniform in [lo, hi].
  Vector3d vector(double lo, double hi) {
    std::normal_distribution<double> n(0.0, 1.0);
    const Vector3d d(n(rng_), n(rng_), n(rng_));
    return uniform(lo, hi) * d.normalized();
  }

  /// Rotating (|ω| > 0.1 rad/s, ω̇ ≠ 0), moving (|v| ≥ 1 m/s), latitude 20°–60° N or S, all six
  /// installation angles tens of arcsec, every lever arm 1–3 cm.
  Truth truth(bool ideal_installation = false) {
    Truth t;
    t.pos.lat_rad = signed_uniform(20.0, 60.0) * units::kDegToRad;
    t.pos.lon_rad = uniform(-180.0, 180.0) * units::kDegToRad;
    t.pos.height_m = uniform(0.0, 1000.0);
    t.C_s_n = rotation::rotvec_to_matrix(vector(0.0, std::numbers::pi));
    t.v_n = vector(1.0, 5.0);
    t.w_is_s = vector(0.2, 0.8);
    t.dw_is_s = vector(0.2, 0.8);
    t.f_s = t.C_s_n.transpose() * -models::earth::gravity_n(t.pos.lat_rad, t.pos.height_m) + vector(0.05, 0.15);
    t.imu.gyro_bias = vector(0.005, 0.05) * units::kDegToRad / 3600.0;
    t.imu.accel_bias = vector(1e-4, 1e-3);
    for (int i = 0; i < 9; ++i) t.imu.gyro_scale_misalignment(i / 3, i % 3) = signed_uniform(20.0, 200.0) * 1e-6;
    if (!ideal_installation) {
      models::InstallationAngles& a = t.imu.install;
      for (double* angle : {&a.beta_ax, &a.beta_ay, &a.alpha_ax, &a.alpha_ay, &a.delta_azx, &a.delta_azy})
        *angle = signed_uniform(10.0, 60.0) * units::kArcsecToRad;
      for (Vector3d& r : t.imu.lever_arm) r = vector(0.01, 0.03);
    }
    // accelerometer scale factors of 20–200 ppm where the layout has them (drawn last, so that
    // the other layouts' truths are those without them)
    if constexpr (filter::cal_index<L>(filter::Quantity::AccelScale, 0) >= 0)
      for (int i = 0; i < 3; ++i) t.imu.accel_scale[i] = signed_uniform(20.0, 200.0) * 1e-6;
    return t;
  }

 private:
  std::mt19937 rng_;
};

// ---------------------------------------------------------------------------------------------
// Numerical Jacobians and the block comparison

/// Per-state central-difference steps, of the size of each state (the brief's magnitudes).
static StateVec base_steps() {
  StateVec s;
  const auto set = [&s](Block b, double v) { s.segment(b.idx, b.dof).setConstant(v); };
  set(L::att, 1e-6);
  set(L::vel, 1e-4);
  set(L::pos, 1.0);
  for (int k = 0; k < L::kCal; ++k) {
    double step = 0.0;
    switch (L::cal_states[static_cast<std::size_t>(k)].q) {
      case filter::Quantity::GyroBias: step = 1e-7; break;  // above the rounding of ω̂ = Ĝ(ω̃ − ε̂) at |ω| ≈ 1 rad/s
      case filter::Quantity::AccelBias: step = 1e-5; break;
      case filter::Quantity::InstallAngle: step = 1e-6; break;
      case filter::Quantity::LeverArm: step = 1e-4; break;
      case filter::Quantity::GyroScale: step = 1e-6; break;
      case filter::Quantity::AccelScale: step = 1e-6; break;
    }
    s[L::kNav + k] = step;
  }
  return s;
}

/// Central differences, column by column: J_j = (g(+s_j e_j) − g(−s_j e_j)) / (2 s_j).
template <int Rows>
static Eigen::Matrix<double, Rows, L::kSize> numerical_jacobian(const std::function<Eigen::Matrix<double, Rows, 1>(const StateVec&)>& g,
                                                         const StateVec& steps) {
  Eigen::Matrix<double, Rows, L::kSize> J;
  for (int j = 0; j < L::kSize; ++j) {
    StateVec e = StateVec::Zero();
    e[j] = steps[j];
    J.col(j) = (g(e) - g(-e)) / (2.0 * steps[j]);
  }
  return J;
}

static StateMat numerical_F(const Truth& t, const StateVec& steps) {
  return numerical_jacobian<L::kSize>([&t](const StateVec& dx) { return error_rate(t, dx); }, steps);
}

/// Magnitude of the largest quantity whose rounding enters a row's error rate and differs
/// between the ±s evaluations: rad/s for φ̇ (Earth and transport rates; the rounding of ω̂ − ω
/// on the gyro columns is 1e-8 relative, inside kRelTol), m/s^2 for δv̇ (gravity, C f), m/s for
/// δṗ; zero for the constant calibration states, whose analytic rows must be exactly zero.
static double row_scale(int block_index) {
  constexpr std::array<double, 3> scale{1e-3, 20.0, 10.0};
  return block_index < 3 ? scale[static_cast<std::size_t>(block_index)] : 0.0;
}

static constexpr double kRelTol = 1e-6;
static constexpr double kRoundoffFactor = 64.0;

/// Absolute floor of a block comparison: rounding of the row's quantities amplified by 1/(2s).
static double abs_floor(int row_block, int col_block, const StateVec& steps) {
  const Block c = L::blocks[static_cast<std::size_t>(col_block)];
  return kRoundoffFactor * kEps * row_scale(row_block) / steps[c.idx];
}

template <class M>
static Eigen::MatrixXd block_of(const M& m, Block r, Block c) {
  return m.block(r.idx, c.idx, r.dof, c.dof);
}

static std::string pair_name(int i, int j) {
  return std::string(L::block_names[static_cast<std::size_t>(i)]) + " <- " +
         std::string(L::block_names[static_cast<std::size_t>(j)]);
}

/// Worst case over states, per block pair.
struct BlockStats {
  std::array<std::array<double, kBlocks>, kBlocks> rel{};   ///< max ‖ΔF‖/‖F_num‖ (where F_num ≠ 0)
  std::array<std::array<double, kBlocks>, kBlocks> abs{};   ///< max ‖ΔF‖
  std::array<std::array<double, kBlocks>, kBlocks> norm{};  ///< max ‖F_num‖
  std::array<std::array<bool, kBlocks>, kBlocks> fail{};

  void print(const char* title) const {
    std::printf("[measured] %s: worst over states, per block (row <- column)\n", title);
    for (int i = 0; i < kBlocks; ++i)
      for (int j = 0; j < kBlocks; ++j)
        if (norm[i][j] > 0.0 || abs[i][j] > 0.0 || fail[i][j])
          std::printf("  %-26s |F| %.3e  rel err %.2e  abs err %.2e%s\n", pair_name(i, j).c_str(), norm[i][j],
                      rel[i][j], abs[i][j], fail[i][j] ? "  FAIL" : "");
    std::printf("  (every other block pair, the calibration rows included, is exactly zero in both)\n");
  }
};

/// Compare every block of `test` with `reference`: ‖Δ‖ ≤ rel_tol·‖reference‖ + floor.
static void compare_blocks(const StateMat& test, const StateMat& reference, const StateVec& steps, double rel_tol,
                    const std::string& what, BlockStats& stats) {
  for (int i = 0; i < kBlocks; ++i)
    for (int j = 0; j < kBlocks; ++j) {
      const Block r = L::blocks[static_cast<std::size_t>(i)], c = L::blocks[static_cast<std::size_t>(j)];
      const double ref = block_of(reference, r, c).norm();
      const double err = (block_of(test, r, c) - block_of(reference, r, c)).norm();
      const double tol = rel_tol * ref + abs_floor(i, j, steps);
      stats.norm[i][j] = std::max(stats.norm[i][j], ref);
      stats.abs[i][j] = std::max(stats.abs[i][j], err);
      if (ref > 0.0) stats.rel[i][j] = std::max(stats.rel[i][j], err / ref);
      if (err > tol) {
        std::ostringstream blocks;  // the matrices only at a block's first failure
        if (!stats.fail[i][j])
          blocks << "\ntest:\n" << block_of(test, r, c) << "\nreference:\n" << block_of(reference, r, c);
        stats.fail[i][j] = true;
        ADD_FAILURE() << what << ": block " << pair_name(i, j) << ": |dF| = " << err << " > tol " << tol
                      << " (|F_ref| = " << ref << ", rel " << err / ref << ")" << blocks.str();
      }
    }
}

/// The analytic F of random states against the numerical Jacobian of the nonlinear model,
/// after checking that the numerical Jacobian is converged (steps s and s/4 agree).
static BlockStats check_against_nonlinear_model(unsigned seed, bool ideal_installation) {
  StateSampler sampler(seed);
  const StateVec steps = base_steps();
  BlockStats analytic, convergence;
  for (int k = 0; k < kStates; ++k) {
    const Truth t = sampler.truth(ideal_installation);
    const StateMat F_num = numerical_F(t, steps);
    const std::string where = "state " + std::to_string(k) + " (seed " + std::to_string(seed) + ")";
    compare_blocks(numerical_F(t, steps / 4.0), F_num, steps / 4.0, 1e-8, where + ", convergence s vs s/4", convergence);
    compare_blocks(analytic_F(t), F_num, steps, kRelTol, where + ", analytic F vs nonlinear model", analytic);
  }
  convergence.print("numerical Jacobian, steps s vs s/4");
  return analytic;
}

};  // struct Checks

// ---------------------------------------------------------------------------------------------

using Paper = Checks<filter::PaperLayout>;
using Full = Checks<filter::FullGyroScaleLayout>;
using FullScale = Checks<filter::FullScaleLayout>;

TEST(ErrorModel, NonlinearModelIsAtRestAtZeroError) {
  Paper::StateSampler sampler(7);
  for (int k = 0; k < 5; ++k) {
    const Full::StateVec d = Full::error_rate(sampler.truth(), Full::StateVec::Zero());
    EXPECT_LT(d.cwiseAbs().maxCoeff(), 1e-14) << d.transpose();
  }
}

TEST(ErrorModel, RadiiRatesMatchTheEarthModel) {
  for (double lat_deg : {-55.0, -20.0, 10.0, 34.0, 60.0}) {
    const double lat = lat_deg * units::kDegToRad, dl = 1e-4;
    const Paper::RadiiRates r = Paper::radii_rates(lat);
    const double drm = (models::earth::radius_meridian(lat + dl) - models::earth::radius_meridian(lat - dl)) / (2 * dl);
    const double drn = (models::earth::radius_transverse(lat + dl) - models::earth::radius_transverse(lat - dl)) / (2 * dl);
    EXPECT_NEAR(r.drm_dlat, drm, 1e-6 * std::abs(drm) + 1e-3);
    EXPECT_NEAR(r.drn_dlat, drn, 1e-6 * std::abs(drn) + 1e-3);
  }
}

TEST(ErrorModel, EveryBlockOfTheAnalyticFMatchesTheNonlinearModelAtRandomRotatingStates) {
  Paper::check_against_nonlinear_model(20150101u, false).print("analytic F vs nonlinear model");
}

// The full layout with K_g (all six installation angles, seven lever-arm components, K_g): every block of
// its F against the same nonlinear model, with a gyro scale/misalignment of 20–200 ppm in the truth.
TEST(ErrorModel, EveryBlockOfTheFullLayoutsFMatchesTheNonlinearModel) {
  Full::check_against_nonlinear_model(20150102u, false).print("full layout: analytic F vs nonlinear model");
}

// The full layout with K_g and the accelerometer scale factors k_i: every block of its F against the
// same nonlinear model, with 20–200 ppm of K_g and of k in the truth (and so in the compensation
// at δx = 0: the bias column carries 1/(1 + k̂_i)).
TEST(ErrorModel, EveryBlockOfTheFullScaleLayoutsFMatchesTheNonlinearModel) {
  FullScale::check_against_nonlinear_model(20150103u, false).print("full_scale layout: analytic F vs nonlinear model");
}

// Diagnostic companion of the test above (not a replacement): with all six installation angles
// and all lever arms zero in the truth (so the compensation's Ĉ_a_s = I and r̂_x = 0 at δx = 0),
// the terms continuous_F leaves out vanish, and every block must match. A failure above with a
// pass here localizes a discrepancy in the installation/lever-arm cross terms of the δv̇ row.
TEST(ErrorModel, EveryBlockMatchesWhenTheInstallationIsIdeal) {
  Paper::check_against_nonlinear_model(42u, true).print("analytic F vs nonlinear model, ideal installation");
  Full::check_against_nonlinear_model(43u, true).print("full layout, ideal installation");
  FullScale::check_against_nonlinear_model(44u, true).print("full_scale layout, ideal installation");
}

// ---------------------------------------------------------------------------------------------
// RotatingBlocks::accumulate

/// A short rotating trajectory: C(t) = C0 exp([n θ(t)]×), θ = ω0 t + ½ α t², with ω, ω̇ and the
/// specific force of a stationary base along it.
struct Trajectory {
  Matrix3d C0;
  Vector3d axis, w_other;
  double w0, alpha;
  Vector3d g_n;
  filter::ErrorModelPoint at(double t) const {
    filter::ErrorModelPoint p;
    p.C_s_n = C0 * rotation::rotvec_to_matrix(axis * (w0 * t + 0.5 * alpha * t * t));
    p.w_is_s = axis * (w0 + alpha * t) + w_other;
    p.dw_is_s = axis * alpha;
    p.f_s = p.C_s_n.transpose() * -g_n;
    return p;
  }
};

template <class L>
filter::RotatingBlocksT<L> rotating_blocks_of(const filter::StateMatrix<L>& F) {
  filter::RotatingBlocksT<L> b;
  b.f_n_cross = filter::blk<L::vel, L::att>(F);
  b.cal.template topRows<3>() = F.template block<3, L::kCal>(L::att.idx, L::kNav);
  b.cal.template bottomRows<3>() = F.template block<3, L::kCal>(L::vel.idx, L::kNav);
  return b;
}

template <class L>
filter::RotatingBlocksT<L> weighted_sum(const filter::RotatingBlocksT<L>& a, double wa, const filter::RotatingBlocksT<L>& b,
                                        double wb) {
  filter::RotatingBlocksT<L> s;
  s.f_n_cross = wa * a.f_n_cross + wb * b.f_n_cross;
  s.cal = wa * a.cal + wb * b.cal;
  return s;
}

template <class L>
double max_abs(const filter::RotatingBlocksT<L>& a) {
  return std::max(a.f_n_cross.cwiseAbs().maxCoeff(), a.cal.cwiseAbs().maxCoeff());
}

template <class L>
double max_abs_difference(const filter::RotatingBlocksT<L>& a, const filter::RotatingBlocksT<L>& b) {
  return max_abs(weighted_sum(a, 1.0, b, -1.0));
}

/// Composite Simpson of the rotating blocks of continuous_F over [0, T] with n (even) intervals.
template <class L>
filter::RotatingBlocksT<L> simpson_of_F(const Trajectory& tr, const models::earth::Local& e, const Vector3d& v,
                                        double T, int n) {
  filter::RotatingBlocksT<L> sum;
  sum.set_zero();
  const double h = T / n;
  for (int k = 0; k <= n; ++k) {
    const double w = (k == 0 || k == n) ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
    sum = weighted_sum(sum, 1.0, rotating_blocks_of<L>(filter::continuous_F<L>(tr.at(k * h), e, v)), w * h / 3.0);
  }
  return sum;
}

template <class L>
void check_accumulation() {
  using StateMat = filter::StateMatrix<L>;
  Paper::StateSampler sampler(3);
  const models::earth::Local e = models::earth::local(34.0 * units::kDegToRad, 50.0);
  const Vector3d v = Vector3d::Zero();
  const Trajectory tr{rotation::rotvec_to_matrix(sampler.vector(0.5, 3.0)), sampler.vector(1.0, 1.0),
                      sampler.vector(0.05, 0.05), 0.5, 0.4, e.g_n};
  const double T = 0.5;
  const int n = 50;
  const double dt = T / n;

  // sample-by-sample sums at the interval midpoints (the midpoint rule): second-order
  // convergence to the integral, here taken as Simpson's rule of continuous_F on a finer grid
  const filter::RotatingBlocksT<L> integral = simpson_of_F<L>(tr, e, v, T, 4 * n);
  const auto midpoint_error = [&](int intervals) {
    filter::RotatingBlocksT<L> acc;
    acc.set_zero();
    const double h = T / intervals;
    for (int k = 0; k < intervals; ++k) acc.accumulate(tr.at((k + 0.5) * h), h);
    return max_abs_difference(acc, integral);
  };
  const double err_n = midpoint_error(n), err_2n = midpoint_error(2 * n);
  std::printf("[measured] %s layout: accumulate (midpoint) vs Simpson of continuous_F over %.1f s: %.2e at dt %.3f s, "
              "%.2e at dt/2 (ratio %.2f)\n", std::string(L::name).c_str(), T, err_n, dt, err_2n, err_n / err_2n);
  EXPECT_NEAR(err_n / err_2n, 4.0, 0.2);
  EXPECT_LT(err_2n, 1e-5 * max_abs(integral));

  // weights dt/2, dt, …, dt/2 make the accumulation the trapezoid of continuous_F exactly
  filter::RotatingBlocksT<L> trap_acc, trap_F;
  trap_acc.set_zero();
  trap_F.set_zero();
  for (int k = 0; k <= n; ++k) {
    const double w = (k == 0 || k == n) ? 0.5 * dt : dt;
    trap_acc.accumulate(tr.at(k * dt), w);
    trap_F = weighted_sum(trap_F, 1.0, rotating_blocks_of<L>(filter::continuous_F<L>(tr.at(k * dt), e, v)), w);
  }
  EXPECT_LT(max_abs_difference(trap_acc, trap_F), 1e-13);

  // assemble(slow, ∫rot, T) is ∫F dt for a constant position and velocity
  filter::NavRowsT<L> A_top;
  filter::assemble<L>(filter::slow_blocks(e, v), trap_acc, T, A_top);
  StateMat A = StateMat::Zero();
  A.template topRows<L::kNav>() = A_top;
  StateMat F_trap = StateMat::Zero();
  for (int k = 0; k <= n; ++k)
    F_trap += ((k == 0 || k == n) ? 0.5 * dt : dt) * filter::continuous_F<L>(tr.at(k * dt), e, v);
  EXPECT_LT((A - F_trap).cwiseAbs().maxCoeff(), 1e-13);
}

TEST(ErrorModel, AccumulatedRotatingBlocksAreTheIntegralOfContinuousF) {
  check_accumulation<filter::PaperLayout>();
  check_accumulation<filter::FullLayout>();
  check_accumulation<filter::FullGyroScaleLayout>();
  check_accumulation<filter::FullScaleLayout>();
}

// ---------------------------------------------------------------------------------------------
// Measurement models

using L = filter::PaperLayout;
using StateVec = Paper::StateVec;
using Meas = Eigen::Matrix<double, 3, 1>;
using MeasJacobian = Eigen::Matrix<double, 3, L::kSize>;

MeasJacobian selector(Block b) {
  MeasJacobian H = MeasJacobian::Zero();
  H.block(0, b.idx, 3, b.dof).setIdentity();
  return H;
}

using MeasurementModel = std::function<Meas(const Truth&, const StateVec&)>;

/// The numerical Jacobian of z(δx) at random states (at rest when `at_rest`) is the selector of b.
/// `tol` covers the rounding of z itself amplified by 1/(2s).
void expect_jacobian_is_selector(const MeasurementModel& z, bool at_rest, Block b, double tol, const char* name) {
  Paper::StateSampler sampler(11);
  double worst = 0.0;
  for (int k = 0; k < 5; ++k) {
    Truth t = sampler.truth();
    if (at_rest) t.v_n.setZero();
    const MeasJacobian H = Paper::numerical_jacobian<3>([&](const StateVec& dx) { return z(t, dx); }, Paper::base_steps());
    const double err = (H - selector(b)).cwiseAbs().maxCoeff();
    worst = std::max(worst, err);
    EXPECT_LT(err, tol) << name << ", state " << k << ":\n" << H;
  }
  std::printf("[measured] %s: max |H_num - H| %.2e\n", name, worst);
}

// z = v̂, the computed velocity of O (the true one is zero at rest)
TEST(ErrorModel, ZuptMeasurementJacobianSelectsTheVelocityError) {
  expect_jacobian_is_selector([](const Truth& t, const StateVec& dx) -> Meas { return Paper::nominal_nav(t, dx).v_n; },
                              true, L::vel, 1e-12, "ZUPT");
}

// z = p̂ − p_site in ENU metres (exact local Cartesian at the site = the true position)
TEST(ErrorModel, KnownPositionMeasurementJacobianSelectsThePositionError) {
  const auto z = [](const Truth& t, const StateVec& dx) -> Meas {
    const GeographicLib::LocalCartesian site(t.pos.lat_rad / units::kDegToRad, t.pos.lon_rad / units::kDegToRad, t.pos.height_m);
    const models::Geodetic p = Paper::nominal_nav(t, dx).pos;
    Meas enu;
    site.Forward(p.lat_rad / units::kDegToRad, p.lon_rad / units::kDegToRad, p.height_m, enu.x(), enu.y(), enu.z());
    return enu;
  };
  // LocalCartesian works through geocentric coordinates: rounding ~ ε·R_earth per evaluation
  const double rounding = Paper::kRoundoffFactor * kEps * models::earth::equatorial_radius() / (2.0 * Paper::base_steps()[L::pos.idx]);
  expect_jacobian_is_selector(z, false, L::pos, 1e-9 + rounding, "known position (ENU of p-hat at the site)");
}

}  // namespace
}  // namespace rins::test
