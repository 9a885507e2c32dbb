#include "filter/offline/paper_fit.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <memory>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <utility>

#include <Eigen/Cholesky>

#include "models/earth.hpp"
#include "models/units.hpp"
#include "rotation/encoder.hpp"
#include "rotation/kinematics.hpp"

namespace rins::filter {

// ---- paper Table 1 and Eq 21 -----------------------------------------------------------------

std::array<Eq21Coefficients, 5> paper_table1() {
  return {{{-0.0047, -0.0109, -0.0112, 0.0047},
           {-0.0049, -0.0112, -0.0112, 0.0052},
           {-0.0046, -0.0114, -0.0112, 0.0051},
           {-0.0052, -0.0119, -0.0114, 0.0058},
           {-0.0045, -0.0116, -0.0099, 0.0052}}};
}

Eq21Dbeta dbeta_from_eq21(const Eq21Coefficients& c, double omega_r, double g) {
  const double k = omega_r / (2.0 * g);
  return {c.A_x * k, -c.B_y * k, -c.B_x * k, -c.A_y * k};
}

Eq21Coefficients eq21_from_bias_step(const Eigen::Vector2d& nx, const Eigen::Vector2d& ny, double omega_r) {
  return {nx.x() / omega_r, nx.y() / omega_r, ny.y() / omega_r, -ny.x() / omega_r};
}

FitFeed::FitFeed(const models::Geodetic& site) : f_up_(-models::earth::gravity_n(site.lat_rad, site.height_m).z()) {}

const FitInput& FitFeed::start(const nav::Navigator& navigator, const models::ImuSample& first,
                               const Eigen::Vector3d& v_true) {
  in_ = FitInput{};
  in_.t = first.t;
  in_.dv_n = navigator.state().v_n - v_true;
  in_.dv_up_free = 0.0;
  in_.gimbal.theta_x = first.enc_x;
  in_.gimbal.theta_z = first.enc_z;
  return in_;
}

const FitInput& FitFeed::next(nav::Navigator& navigator, const Eigen::Vector3d& v_true) {
  const double t = navigator.state().t;
  in_.dv_up_free += (navigator.strapdown().f_n().z() - f_up_) * (t - in_.t);
  in_.t = t;
  in_.dv_n = navigator.state().v_n - v_true;
  in_.gimbal = navigator.last_encoder().at_end;
  return in_;
}

FitOptions fit_options_for(const models::Site& site) {
  FitOptions o;
  o.site = site;
  o.g = models::earth::gravity_n(site.position.lat_rad, site.position.height_m).norm();
  return o;
}

models::ImuParameters FitResult::corrected(const models::ImuParameters& prior) const {
  models::ImuParameters p = prior;
  if (dbeta_valid) {
    p.install.beta_ax += dbeta_ax;
    p.install.beta_ay += dbeta_ay;
  }
  if (lever_valid) {
    p.lever_arm[1].tail<2>() += lever.head<2>();
    p.lever_arm[2].tail<2>() += lever.tail<2>();
  }
  return p;
}

std::vector<CalibrationRow> fit_table(const FitResult& r, const models::ImuParameters& prior,
                                      const std::optional<CalibrationTruth>& truth) {
  using L = DefaultLayout;  // the fit's quantities are states of the paper layout, found by descriptor
  std::optional<CalibrationVector> tru;
  if (truth) tru = true_residual(*truth, prior);
  std::vector<CalibrationRow> rows;
  const auto add = [&](std::string name, const char* unit, double value, double sigma, double scale,
                       std::optional<double> t, bool angle = false) {
    rows.push_back({std::move(name), unit, t ? std::optional<double>(*t / scale) : std::nullopt, value / scale,
                    sigma / scale, angle, std::nullopt});
  };
  const auto true_at = [&](int k) { return tru ? std::optional<double>((*tru)[k]) : std::nullopt; };
  const auto name = [](int k) { return std::string(L::state_names[static_cast<std::size_t>(L::kNav + k)]); };
  const int kbx = cal_index<L>(Quantity::InstallAngle, 0), kby = cal_index<L>(Quantity::InstallAngle, 1);
  // FitResult::lever: (r_y·e_y, r_y·e_z, r_z·e_y, r_z·e_z)
  const std::array<int, 4> kl{cal_index<L>(Quantity::LeverArm, 1, 1), cal_index<L>(Quantity::LeverArm, 1, 2),
                              cal_index<L>(Quantity::LeverArm, 2, 1), cal_index<L>(Quantity::LeverArm, 2, 2)};
  const int kbz = cal_index<L>(Quantity::AccelBias, 2);
  add(name(kbx), "arcsec", r.dbeta_ax, r.sigma_dbeta_ax, units::kArcsecToRad, true_at(kbx));
  add(name(kby), "arcsec", r.dbeta_ay, r.sigma_dbeta_ay, units::kArcsecToRad, true_at(kby));
  for (std::size_t i = 0; i < 4; ++i)
    add(name(kl[i]), "mm", r.lever[static_cast<Eigen::Index>(i)], r.sigma_lever()[static_cast<Eigen::Index>(i)],
        units::kMmToM, true_at(kl[i]));
  for (const LeverArm which : {LeverArm::Y, LeverArm::Z}) {
    const bool y = which == LeverArm::Y;
    const PolarLeverArm& e = y ? r.polar_y : r.polar_z;
    std::optional<PolarLeverArm> t;
    if (tru) t = to_polar(which, Eigen::Vector2d((*tru)[kl[y ? 0 : 2]], (*tru)[kl[y ? 1 : 3]]));
    add(y ? "R_ay" : "R_az", "mm", e.R, e.sigma_R, units::kMmToM, t ? std::optional(t->R) : std::nullopt);
    add(y ? "theta_ay" : "theta_az", "deg", e.theta, e.sigma_theta, units::kDegToRad, t ? std::optional(t->theta) : std::nullopt,
        true);
  }
  add(name(kbz), "ug", r.bias_z, r.sigma_bias_z, units::kMicroGToMPerS2, true_at(kbz));
  return rows;
}

// ---- streaming accumulation ------------------------------------------------------------------

namespace {

constexpr double kTauS = 100.0;                        // time unit of the trend polynomials
constexpr double kRestRate = 1e-4;                     // |θ̇x| below this (rad/s): X at rest
constexpr double kLevelCos = 0.99;                     // |(C_s^n)_Uz| above this: Z up or down
constexpr double kBlockTurn = 2.0 * std::numbers::pi;  // blocks of the sandwich covariance: one Z turn
constexpr int kStageCols = 12;                         // 1, τ, Cx, Cy, Cfx, Cfy, Cz, L0..L3, v
constexpr int kStageLocals = 2, kStageGlobal = 7;      // locals 1, τ; known Cx..Cz; globals L0..L3

/// Regressor integrals over an interval or a window (rows E, N, U).
struct Increment {
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();                           // ∫ C_s^n dt (columns: s axes)
  Eigen::Matrix<double, 3, 2> Cf = Eigen::Matrix<double, 3, 2>::Zero();  // ∫ C_s^n e_{x,y} · f_z^s/g dt
  Eigen::Matrix<double, 3, 4> L = Eigen::Matrix<double, 3, 4>::Zero();  // per unit r_y·e_y, r_y·e_z, r_z·e_y, r_z·e_z
  Increment& operator+=(const Increment& o) {
    C += o.C;
    Cf += o.Cf;
    L += o.L;
    return *this;
  }
};

struct Step {
  double t = 0.0;
  Eigen::Vector3d v = Eigen::Vector3d::Zero();  // E, N velocity error, free vertical velocity error at t
  Increment inc;                                // over the interval ending at t
  double turn_z = 0.0, rate_z = 0.0;            // |Δθz| and |mean θ̇z| of the interval
};

/// The sandwich covariance of a period's (b_x, b_y) as a function of the lever arms held fixed:
/// with z = [lever; 1], the score of block b on the bias rows of A⁻¹ is B_b z (B_b: 2 × 5, linear
/// in z because the measured column and the locals are), and Σ_b (B_b z)(B_b z)ᵀ has the entries
/// zᵀ q[0] z, zᵀ q[1] z (off-diagonal), zᵀ q[2] z with q[0] = Σ_b β_b0 β_b0ᵀ, q[1] = Σ_b β_b0 β_b1ᵀ,
/// q[2] = Σ_b β_b1 β_b1ᵀ (β_bi: row i of B_b, as a column).
struct BiasScores {
  std::array<Eigen::Matrix<double, 5, 5>, 3> q{Eigen::Matrix<double, 5, 5>::Zero(), Eigen::Matrix<double, 5, 5>::Zero(),
                                               Eigen::Matrix<double, 5, 5>::Zero()};
};

/// Lower triangle of the symmetric m × m matrix `g`, column by column, into out[0, m(m+1)/2).
template <class Out>
void pack_lower(const Eigen::MatrixXd& g, Out& out) {
  Eigen::Index i = 0;
  for (Eigen::Index c = 0; c < g.rows(); ++c)
    for (Eigen::Index r = c; r < g.rows(); ++r) out[i++] = g(r, c);
}
/// The symmetric m × m matrix whose lower triangle pack_lower wrote to `in`.
template <class M = Eigen::MatrixXd>
M unpack_lower(const double* in, Eigen::Index m) {
  M g(m, m);
  for (Eigen::Index c = 0; c < m; ++c)
    for (Eigen::Index r = c; r < m; ++r) g(r, c) = g(c, r) = *in++;
  return g;
}

/// One fit window (a period or a stage) while it is open: running regressors and the Gram
/// matrix of [regressors, v] per axis (lower triangle): E and N, and for a stage also U (the free
/// vertical velocity error, whose step at an X turn carries r_z·e_y: DESIGN.md §3.3).
struct Window {
  bool stage = false, z_down = false;
  int trend = 1;
  double t0 = 0.0, t1 = 0.0, last_move = 0.0;
  std::size_t n = 0;
  double turn_z = 0.0, rate_z = 0.0;
  Eigen::Vector3d v0 = Eigen::Vector3d::Zero();
  Increment sum;
  std::array<Eigen::MatrixXd, 3> gram;  // a stage's, E, N, U (lower triangles)
  std::vector<std::array<Eigen::MatrixXd, 2>> blocks;  // open period: the Gram matrices per full Z turn
  std::vector<Eigen::Matrix3d> blocks_up;  // and of [1, τ, free vertical velocity error]
  Eigen::VectorXd x;

  int cols() const { return stage ? kStageCols : trend + 8; }  // τ^0..τ^P, Jx, Jy, L0..L3, v

  void start(double t, const Eigen::Vector3d& v, bool is_stage, bool down, int trend_order) {
    stage = is_stage;
    z_down = down;
    trend = trend_order;
    t0 = last_move = t;
    v0 = v;
    x.setZero(cols());
    for (auto& g : gram) g.setZero(stage ? cols() : 0, stage ? cols() : 0);  // a period sums its blocks
    point(t, v);
  }
  void add(const Step& s) {
    sum += s.inc;
    turn_z += s.turn_z;
    rate_z = std::max(rate_z, s.rate_z);
    point(s.t, s.v);
  }
  void point(double t, const Eigen::Vector3d& v) {
    t1 = t;
    ++n;
    const double tau = (t - t0) / kTauS;
    const auto block = static_cast<std::size_t>(turn_z / kBlockTurn);
    if (!stage && blocks.size() <= block) {
      const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(cols(), cols());
      blocks.resize(block + 1, {zero, zero});
      blocks_up.resize(block + 1, Eigen::Matrix3d::Zero());
    }
    for (int k = 0; k < (stage ? 3 : 2); ++k) {
      int i = 0;
      if (stage) {
        x[i++] = 1.0;
        x[i++] = tau;
        x.segment<2>(i) = sum.C.row(k).head<2>().transpose();
        x.segment<2>(i + 2) = sum.Cf.row(k).transpose();
        x[i + 4] = sum.C(k, 2);
        x.segment<4>(i + 5) = sum.L.row(k).transpose();
        i += 9;
      } else {
        double p = 1.0;
        for (int j = 0; j <= trend; ++j, p *= tau) x[i++] = p;
        x.segment<2>(i) = sum.C.row(k).head<2>().transpose();
        x.segment<4>(i + 2) = sum.L.row(k).transpose();
        i += 6;
      }
      x[i] = v[k] - v0[k];
      // a period's Gram matrix is the sum of its blocks' (full()): one update per point
      (stage ? gram[static_cast<std::size_t>(k)] : blocks[block][static_cast<std::size_t>(k)])
          .selfadjointView<Eigen::Lower>()
          .rankUpdate(x);
    }
    if (!stage) blocks_up[block].selfadjointView<Eigen::Lower>().rankUpdate(Eigen::Vector3d(1.0, tau, v.z() - v0.z()));
  }
  /// The Gram matrix of axis k (E, N; U for a stage), both triangles.
  Eigen::MatrixXd full(int k) const {
    if (stage) return gram[static_cast<std::size_t>(k)].selfadjointView<Eigen::Lower>();
    Eigen::MatrixXd g = Eigen::MatrixXd::Zero(cols(), cols());
    for (const auto& b : blocks) g += b[static_cast<std::size_t>(k)];
    return g.selfadjointView<Eigen::Lower>();
  }
  /// A period's vertical Gram matrix, lower triangle.
  Eigen::Matrix3d up() const {
    Eigen::Matrix3d g = Eigen::Matrix3d::Zero();
    for (const Eigen::Matrix3d& b : blocks_up) g += b;
    return g;
  }
};

/// What the solve needs of a stage that closed: its window and, per axis (E, N, U), its Gram
/// matrix with the locals (1, τ) eliminated: G_rr − G_rl G_ll⁻¹ G_lr over the other columns
/// (Cx, Cy, Cfx, Cfy, Cz, L0..L3, v). The locals' weights in the stage equation are always 0,
/// so the reduced equations of any iteration follow from it alone (stage_system). Lower
/// triangles packed in place (a fixed size: no allocation of their own).
struct ClosedStage {
  static constexpr int kRest = kStageCols - kStageLocals;
  static constexpr int kPacked = kRest * (kRest + 1) / 2;
  double t0 = 0.0, t1 = 0.0;
  std::size_t n = 0;
  std::array<bool, 3> ok{};  // G_ll was invertible
  std::array<std::array<double, kPacked>, 3> reduced{};

  explicit ClosedStage(const Window& w);  // (with the solve: it needs inverse_spd)
  Eigen::MatrixXd reduced_gram(int k) const {
    return unpack_lower(reduced[static_cast<std::size_t>(k)].data(), kRest);
  }
};

/// BiasScores packed: q[0] and q[2] are symmetric (sums of outer products of a vector with itself:
/// their lower triangles), q[1] is not.
struct PackedScores {
  std::array<double, 15> q0, q2;
  std::array<double, 25> q1;
  explicit PackedScores(const BiasScores& s) {
    pack_lower(s.q[0], q0);
    pack_lower(s.q[2], q2);
    std::copy(s.q[1].data(), s.q[1].data() + 25, q1.begin());
  }
  BiasScores scores() const {
    using M5 = Eigen::Matrix<double, 5, 5>;
    return {{unpack_lower<M5>(q0.data(), 5), Eigen::Map<const M5>(q1.data()), unpack_lower<M5>(q2.data(), 5)}};
  }
};

/// What the solve needs of a period that closed (compress): its window, the Gram matrices of the
/// E and N fits (lower triangles), their per-turn blocks reduced to the sandwich covariance's
/// PackedScores and the vertical fit's slope and variance (exact: nothing of them depends on the
/// iteration but the lever arms, which enter linearly). A fixed amount however many turns it had.
struct ClosedPeriod {
  bool z_down = false;
  int trend = 1;
  double t0 = 0.0, t1 = 0.0, turn_z = 0.0, rate_z = 0.0;
  std::size_t n = 0, n_blocks = 0;
  Eigen::Vector2d v0 = Eigen::Vector2d::Zero();  // E, N
  std::array<Eigen::VectorXd, 2> gram;           // E, N: lower triangles
  std::array<std::optional<PackedScores>, 2> scores;
  bool up_ok = false;                            // the vertical fit's locals (1, τ) were determined
  double up_slope = 0.0, up_var_slope = 0.0;     // τ coefficient (m/s per kTauS) and its variance

  int cols() const { return trend + 8; }
  Eigen::MatrixXd full(int k) const {
    return unpack_lower(gram[static_cast<std::size_t>(k)].data(), cols());
  }
};

/// A period that closes: its ClosedPeriod (the per-turn blocks reduced to PackedScores and the
/// vertical covariance).
ClosedPeriod compress(const Window& w);

}  // namespace

struct PaperFit::Impl {
  FitOptions opt;
  Eigen::Matrix3d C_b_n;
  bool primed = false;
  double t_prev = 0.0;
  Eigen::Vector3d v_prev = Eigen::Vector3d::Zero();
  bool vertical = true;  // every epoch had the free vertical velocity error
  rotation::GimbalState g_prev;
  Eigen::Matrix3d C_prev;
  std::deque<Step> ring;  // the last flip_margin_s of steps, the oldest one a window start
  std::optional<Window> period, stage;
  // (deques: no copies of the store as it grows, no spare capacity)
  std::deque<ClosedPeriod> periods;
  std::deque<ClosedStage> stages;

  Eigen::Matrix3d C_s_n(double theta_x, double theta_z) const { return C_b_n * rotation::C_s_to_b(theta_x, theta_z); }

  Step step(const FitInput& in) {
    Step s;
    s.t = in.t;
    s.v << in.dv_n.head<2>(), vertical ? in.dv_up_free : 0.0;
    const double dt = in.t - t_prev;
    const double dx = rotation::wrap_pi(in.gimbal.theta_x - g_prev.theta_x);
    const double dz = rotation::wrap_pi(in.gimbal.theta_z - g_prev.theta_z);
    s.turn_z = std::abs(dz);
    s.rate_z = std::abs(dz) / dt;
    rotation::GimbalState mid = g_prev;
    mid.theta_x += 0.5 * dx;
    mid.theta_z += 0.5 * dz;
    mid.rate_x = dx / dt;
    mid.rate_z = dz / dt;
    const Eigen::Matrix3d C1 = C_s_n(in.gimbal.theta_x, in.gimbal.theta_z), Cm = C_s_n(mid.theta_x, mid.theta_z);
    Increment& inc = s.inc;
    inc.C = dt / 6.0 * (C_prev + 4.0 * Cm + C1);  // Simpson
    inc.Cf = dt / 6.0 *
             (C_prev.leftCols<2>() * C_prev(2, 2) + 4.0 * Cm.leftCols<2>() * Cm(2, 2) + C1.leftCols<2>() * C1(2, 2));
    // ∫ K(ω, ω̇) dt over the interval, as the sensor compensation models it (Earth rate left out)
    const Eigen::Vector3d w_mean = rotation::w_bs_s(mid);
    const Eigen::Matrix3d W = rotation::skew(w_mean);
    const Eigen::Matrix3d K = rotation::skew(rotation::w_bs_s(in.gimbal) - rotation::w_bs_s(g_prev)) + dt * W * W;
    inc.L << Cm.col(1) * K(1, 1), Cm.col(1) * K(1, 2), Cm.col(2) * K(2, 1), Cm.col(2) * K(2, 2);
    C_prev = C1;
    return s;
  }

  void close_period() {
    if (period) periods.push_back(compress(*period));
    period.reset();
  }

  void push(const FitInput& in) {
    if (!std::isfinite(in.t) || !in.dv_n.allFinite() || !std::isfinite(in.gimbal.theta_x) ||
        !std::isfinite(in.gimbal.theta_z) || !std::isfinite(in.gimbal.rate_x) || !std::isfinite(in.gimbal.rate_z))
      throw std::invalid_argument("paper fit: non-finite input");
    vertical = vertical && std::isfinite(in.dv_up_free);
    if (!primed) {
      primed = true;
      C_prev = C_s_n(in.gimbal.theta_x, in.gimbal.theta_z);
    } else {
      if (!(in.t > t_prev)) throw std::invalid_argument("paper fit: time does not increase");
      const Step s = step(in);
      const bool moving = std::abs(rotation::wrap_pi(in.gimbal.theta_x - g_prev.theta_x)) > kRestRate * (in.t - t_prev);
      // Z up or down from the data: the vertical component of the IMU z axis, C_s^n = C_b^n(site)
      // R_x(θx) R_z(θz) (a base with roll 180°, or an FRD IMU, starts with Z down at θx = 0)
      const double c = C_s_n(in.gimbal.theta_x, in.gimbal.theta_z)(2, 2);
      // periods: X at rest, Z up or down
      if (moving || std::abs(c) < kLevelCos || (period && period->z_down != (c < 0.0))) close_period();
      if (!moving && std::abs(c) >= kLevelCos) {
        if (!period) period.emplace().start(t_prev, v_prev, false, c < 0.0, opt.trend_order);
        period->add(s);
      }
      // stages: each X turn with flip_margin_s of rest on either side
      ring.push_back(s);
      while (ring.size() > 2 && ring[1].t <= in.t - opt.flip_margin_s) ring.pop_front();
      if (stage) {
        stage->add(s);
        if (moving) stage->last_move = in.t;
        if (!moving && in.t >= stage->last_move + opt.flip_margin_s) {
          stages.emplace_back(*stage);
          stage.reset();
        }
      } else if (moving) {
        stage.emplace().start(ring.front().t, ring.front().v, true, false, 1);
        for (std::size_t i = 1; i < ring.size(); ++i) stage->add(ring[i]);
        stage->last_move = in.t;
      }
    }
    t_prev = in.t;
    v_prev << in.dv_n.head<2>(), vertical ? in.dv_up_free : 0.0;
    g_prev = in.gimbal;
  }
};

PaperFit::PaperFit(const FitOptions& options) : opt_(options), impl_(std::make_unique<Impl>()) {
  if (opt_.trend_order < 0 || opt_.trend_order > 5) throw std::invalid_argument("paper fit: trend order must be 0..5");
  if (!(opt_.g > 0.0) || !(opt_.flip_margin_s > 0.0))
    throw std::invalid_argument("paper fit: g and margin must be > 0");
  impl_->opt = opt_;
  impl_->C_b_n = models::C_b_to_n(opt_.site);
}

PaperFit::~PaperFit() = default;

void PaperFit::push(const FitInput& in) { impl_->push(in); }

// ---- solving ---------------------------------------------------------------------------------

namespace {

/// Inverse of a symmetric positive definite matrix, after Jacobi scaling; empty when it is
/// (numerically) singular.
std::optional<Eigen::MatrixXd> inverse_spd(const Eigen::MatrixXd& A) {
  const Eigen::VectorXd d = A.diagonal();
  if (A.rows() == 0 || (d.array() <= 0.0).any()) return std::nullopt;
  const Eigen::VectorXd s = d.cwiseSqrt().cwiseInverse();
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(s.asDiagonal() * A * s.asDiagonal());
  const Eigen::VectorXd D = ldlt.vectorD();
  if (ldlt.info() != Eigen::Success || D.minCoeff() <= 1e-13 * D.maxCoeff()) return std::nullopt;
  return Eigen::MatrixXd(s.asDiagonal() * ldlt.solve(Eigen::MatrixXd::Identity(A.rows(), A.cols())) * s.asDiagonal());
}

/// y' = G-columns combined by w (the measured column minus known terms) ≈ X_l c_l + X_g c_g,
/// locals [0, nl), globals [gb, gb + ng): the locals eliminated. RSS(c_g) = q − 2 sᵀc_g + c_gᵀ S c_g.
struct Reduced {
  bool ok = false;
  Eigen::MatrixXd S, Ainv;
  Eigen::VectorXd s, c;  // c = A_ll⁻¹ b_l (the locals for c_g = 0)
  double q = 0.0;
  double s2 = 0.0;  // local_fit: residual variance q / (n − nl)
};

Reduced reduce(const Eigen::MatrixXd& G, int nl, const Eigen::VectorXd& w, int gb, int ng) {
  Reduced r;
  const auto inv = inverse_spd(G.topLeftCorner(nl, nl));
  if (!inv) return r;
  r.ok = true;
  r.Ainv = *inv;
  const Eigen::VectorXd Gw = G * w;
  const Eigen::MatrixXd Alg = G.block(0, gb, nl, ng);
  r.c = r.Ainv * Gw.head(nl);
  r.S = G.block(gb, gb, ng, ng) - Alg.transpose() * r.Ainv * Alg;
  r.s = Gw.segment(gb, ng) - Alg.transpose() * r.c;
  r.q = w.dot(Gw) - Gw.head(nl).dot(r.c);
  return r;
}

ClosedStage::ClosedStage(const Window& w) : t0(w.t0), t1(w.t1), n(w.n) {
  for (std::size_t k = 0; k < reduced.size(); ++k) {
    const Eigen::MatrixXd G = w.full(static_cast<int>(k));
    const auto Ainv = inverse_spd(G.topLeftCorner(kStageLocals, kStageLocals));
    ok[k] = Ainv.has_value();
    if (!ok[k]) continue;
    const Eigen::MatrixXd Grl = G.bottomLeftCorner(kRest, kStageLocals);
    pack_lower(Eigen::MatrixXd(G.bottomRightCorner(kRest, kRest) - Grl * *Ainv * Grl.transpose()), reduced[k]);
  }
}

double rss(const Reduced& r, const Eigen::VectorXd& c) {
  return std::max(0.0, r.q - 2.0 * r.s.dot(c) + c.dot(r.S * c));
}

/// Local least squares of w-combined columns of G on the first nl ones (no globals).
Reduced local_fit(const Eigen::MatrixXd& G, int nl, const Eigen::VectorXd& w, std::size_t n) {
  Reduced r = reduce(G, nl, w, static_cast<int>(G.cols()) - 1, 0);
  r.s2 = std::max(r.q, 1e-30) / static_cast<double>(n - static_cast<std::size_t>(nl));
  return r;
}

/// Covariance of the locals of a local_fit: the sandwich A⁻¹(Σ_b s_b s_bᵀ)A⁻¹ with the scores s_b
/// of the blocks (`block(b)`: the Gram matrix of block b, lower triangle) when there are at least
/// three, else σ² A⁻¹ (white residuals).
template <class Block>
Eigen::MatrixXd local_cov(const Reduced& r, const Eigen::VectorXd& w, std::size_t blocks, Block block) {
  if (blocks < 3) return r.s2 * r.Ainv;
  const auto nl = r.c.size();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(nl, nl);
  for (std::size_t b = 0; b < blocks; ++b) {
    const Eigen::MatrixXd G = block(b).template selfadjointView<Eigen::Lower>();
    const Eigen::VectorXd score = G.topRows(nl) * w - G.topLeftCorner(nl, nl) * r.c;
    M += score * score.transpose();
  }
  const double nb = static_cast<double>(blocks);
  return nb / (nb - 1.0) * r.Ainv * M * r.Ainv;
}

ClosedPeriod compress(const Window& w) {
  const int nl = w.trend + 3, cols = w.cols();
  ClosedPeriod out;
  out.z_down = w.z_down;
  out.trend = w.trend;
  out.t0 = w.t0;
  out.t1 = w.t1;
  out.turn_z = w.turn_z;
  out.rate_z = w.rate_z;
  out.n = w.n;
  out.n_blocks = w.blocks.size();
  out.v0 = w.v0.head<2>();
  // w = W z: the measured column minus the lever-arm terms; the locals c = A⁻¹ G_l w; the block
  // scores G_b,l (w − [c; 0]) = G_b,l U z, U = W − [A⁻¹ G_l W; 0]; on the bias rows R of A⁻¹
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(cols, 5);
  for (int i = 0; i < 4; ++i) W(nl + i, i) = -1.0;
  W(cols - 1, 4) = 1.0;
  for (int k = 0; k < 2; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    const Eigen::MatrixXd G = w.full(k);
    out.gram[kk].resize(cols * (cols + 1) / 2);
    pack_lower(G, out.gram[kk]);
    const auto Ainv = inverse_spd(G.topLeftCorner(nl, nl));
    if (!Ainv) continue;
    Eigen::MatrixXd U = W;
    U.topRows(nl) -= *Ainv * (G.topRows(nl) * W);
    const Eigen::MatrixXd R = Ainv->middleRows(w.trend + 1, 2);
    BiasScores s;
    for (const auto& block : w.blocks) {
      const Eigen::MatrixXd Gb = block[kk].selfadjointView<Eigen::Lower>();
      const Eigen::Matrix<double, 2, 5> B = R * (Gb.topRows(nl) * U);
      s.q[0] += B.row(0).transpose() * B.row(0);
      s.q[1] += B.row(0).transpose() * B.row(1);
      s.q[2] += B.row(1).transpose() * B.row(1);
    }
    out.scores[kk].emplace(s);
  }
  const Reduced up = local_fit(Eigen::Matrix3d(w.up().selfadjointView<Eigen::Lower>()), 2, Eigen::Vector3d::UnitZ(), w.n);
  out.up_ok = up.ok;
  if (up.ok) {
    out.up_slope = up.c[1];
    out.up_var_slope =
        local_cov(up, Eigen::Vector3d::UnitZ(), w.blocks_up.size(), [&](std::size_t b) { return w.blocks_up[b]; })(1, 1);
  }
  return out;
}

/// The bias block of the period's local covariance at `lever` (local_cov of the blocks, from BiasScores).
Eigen::Matrix2d bias_cov(const Reduced& r, const BiasScores& s, std::size_t blocks, const Eigen::Vector4d& lever,
                         int trend) {
  if (blocks < 3) return (r.s2 * r.Ainv).block<2, 2>(trend + 1, trend + 1);
  Eigen::Matrix<double, 5, 1> z;
  z << lever, 1.0;
  Eigen::Matrix2d M;
  M(0, 0) = z.dot(s.q[0] * z);
  M(0, 1) = M(1, 0) = z.dot(s.q[1] * z);
  M(1, 1) = z.dot(s.q[2] * z);
  const double nb = static_cast<double>(blocks);
  return nb / (nb - 1.0) * M;
}

PeriodFit fit_period(const ClosedPeriod& w, int index, const Eigen::Vector4d& lever, const FitOptions& o, bool vertical) {
  PeriodFit p;
  p.index = index;
  p.z_down = w.z_down;
  p.t_start = w.t0;
  p.t_end = w.t1;
  p.samples = w.n;
  p.omega_r = w.rate_z;
  const int nl = w.trend + 3, cols = w.cols();
  if (w.turn_z < o.min_turn_rad || w.n < static_cast<std::size_t>(nl + 20)) return p;
  Eigen::VectorXd wv = Eigen::VectorXd::Zero(cols);
  wv[cols - 1] = 1.0;
  wv.segment<4>(nl) = -lever;  // the lever-arm terms of the Z turns, known from the stages
  Eigen::Matrix2d info = Eigen::Matrix2d::Zero();
  Eigen::Vector2d acc = Eigen::Vector2d::Zero();
  for (int k = 0; k < 2; ++k) {
    const Reduced r = local_fit(w.full(k), nl, wv, w.n);
    if (!r.ok) return p;
    AxisFit& a = k == 0 ? p.east : p.north;
    a.trend = r.c.head(w.trend + 1);
    for (int j = 0; j <= w.trend; ++j) a.trend[j] /= std::pow(kTauS, j);
    a.trend[0] += w.v0[k];
    a.bias = r.c.segment<2>(w.trend + 1);
    const auto kk = static_cast<std::size_t>(k);
    if (!w.scores[kk]) return p;  // (not reached: A as in r, which was invertible)
    a.bias_cov = bias_cov(r, w.scores[kk]->scores(), w.n_blocks, lever, w.trend);
    a.rms = std::sqrt(std::max(0.0, r.q) / static_cast<double>(w.n));
    const Eigen::Matrix2d I = a.bias_cov.inverse();
    info += I;
    acc += I * a.bias;
  }
  p.bias_cov = info.inverse();
  p.bias = p.bias_cov * acc;
  p.has_vertical = vertical && w.up_ok;
  if (p.has_vertical) {
    p.slope_up = w.up_slope / kTauS;
    p.var_slope_up = w.up_var_slope / (kTauS * kTauS);
  }
  p.fitted = true;
  return p;
}

/// Weights of the fitted periods of one orientation interpolated to time t: linear between the
/// nearest ones before and after t, else the nearest one; empty if there is none.
std::vector<std::pair<std::size_t, double>> interpolation(const std::vector<PeriodFit>& ps, bool z_down, double t) {
  std::optional<std::size_t> before, after;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (!ps[i].fitted || ps[i].z_down != z_down) continue;
    if (ps[i].t_mid() <= t) before = i;
    if (ps[i].t_mid() > t && !after) after = i;
  }
  if (!before || !after) {
    if (before || after) return {{before ? *before : *after, 1.0}};
    return {};
  }
  const double f = (t - ps[*before].t_mid()) / (ps[*after].t_mid() - ps[*before].t_mid());
  return {{*before, 1.0 - f}, {*after, f}};
}

template <class Get, class R = std::invoke_result_t<Get, const PeriodFit&>>
std::optional<R> bias_at(const std::vector<PeriodFit>& ps, bool z_down, double t, Get get) {
  const auto w = interpolation(ps, z_down, t);
  if (w.empty()) return std::nullopt;
  R v = w[0].second * get(ps[w[0].first]);
  if (w.size() > 1) v += w[1].second * get(ps[w[1].first]);
  return v;
}

Eigen::Vector2d combined(const PeriodFit& p) { return p.bias; }
/// The z accelerometer's equivalent bias of a period from its vertical slope (no vertical error that does not flip).
double z_bias(const PeriodFit& p) { return p.has_vertical ? (p.z_down ? -p.slope_up : p.slope_up) : 0.0; }

/// The reduced stage equations per axis (E, N and, with vertical data, U) with their degrees of
/// freedom; S, s the sum weighted per axis (`weight`: 1/σ² of that axis's residuals).
struct StageSystem {
  Eigen::Matrix4d S = Eigen::Matrix4d::Zero();
  Eigen::Vector4d s = Eigen::Vector4d::Zero();
  std::array<Reduced, 3> axes;
  int n_axes = 2;
  std::array<double, 3> axis_dof{};
  double dof = 0.0;
  void weigh(const std::array<double, 3>& weight) {
    S.setZero();
    s.setZero();
    for (int k = 0; k < n_axes; ++k) {
      S += weight[static_cast<std::size_t>(k)] * axes[static_cast<std::size_t>(k)].S;
      s += weight[static_cast<std::size_t>(k)] * axes[static_cast<std::size_t>(k)].s;
    }
  }
};

std::optional<StageSystem> stage_system(const ClosedStage& w, const std::vector<PeriodFit>& periods, bool vertical) {
  const double tm = 0.5 * (w.t0 + w.t1);
  const auto bu = bias_at(periods, false, tm, combined), bd = bias_at(periods, true, tm, combined);
  if (!bu || !bd) return std::nullopt;
  Eigen::VectorXd wv = Eigen::VectorXd::Zero(kStageCols);
  wv[kStageCols - 1] = 1.0;
  wv.segment<2>(kStageLocals) = -0.5 * (*bu + *bd);      // ∫ C_s^n m dt
  wv.segment<2>(kStageLocals + 2) = -0.5 * (*bu - *bd);  // ∫ C_s^n d f_z^s/g dt
  wv[kStageLocals + 4] = -0.5 * (*bias_at(periods, false, tm, z_bias) + *bias_at(periods, true, tm, z_bias));
  StageSystem sys;
  sys.n_axes = vertical ? 3 : 2;
  const Eigen::VectorXd wr = wv.tail(ClosedStage::kRest);  // (the locals' weights are 0)
  constexpr int gb = kStageGlobal - kStageLocals;
  for (int k = 0; k < sys.n_axes; ++k) {
    if (!w.ok[static_cast<std::size_t>(k)]) return std::nullopt;
    // reduce() with the locals eliminated beforehand: S = G'_gg, s = G'_g· w, q = wᵀ G' w
    const Eigen::MatrixXd G = w.reduced_gram(k);
    const Eigen::VectorXd Gw = G * wr;
    Reduced& r = sys.axes[static_cast<std::size_t>(k)];
    r.ok = true;
    r.S = G.block(gb, gb, 4, 4);
    r.s = Gw.segment(gb, 4);
    r.q = wr.dot(Gw);
    sys.axis_dof[static_cast<std::size_t>(k)] = static_cast<double>(w.n) - kStageLocals;
    sys.dof += sys.axis_dof[static_cast<std::size_t>(k)];
  }
  sys.weigh({1.0, 1.0, 1.0});
  return sys;
}

/// Inflation max(1, √(mean over components of σ²_scatter/σ²_formal)) of the formal σ, from
/// estimates made one piece at a time (the ratio pooled over the four components: 4(N − 1)
/// degrees of freedom).
double scatter_inflation(const std::vector<Eigen::Vector4d>& pieces, const Eigen::Vector4d& var_formal) {
  const auto n = static_cast<double>(pieces.size());
  if (pieces.size() < 2) return 1.0;
  Eigen::Vector4d mean = Eigen::Vector4d::Zero(), var = mean;
  for (const auto& p : pieces) mean += p / n;
  for (const auto& p : pieces) var += (p - mean).cwiseAbs2() / (n - 1.0);
  return std::sqrt(std::max(1.0, (var / n).cwiseQuotient(var_formal).mean()));
}

/// The lever arms from all stages: one least squares over the E, N and U stage equations, each
/// axis weighted by the inverse of its residual variance (the U channel, free of the attitude
/// errors, is quieter than the horizontal ones), re-weighted `kWeightPasses` times.
void fit_stages(const std::deque<ClosedStage>& windows, const std::vector<PeriodFit>& periods, bool vertical,
                FitResult& out) {
  constexpr int kWeightPasses = 2;
  // a stage's system is built again where it is needed (cheap: three 12 × 12 reductions), not
  // kept: the solve's memory does not grow with the stages beyond the store and the result
  const auto system = [&](std::size_t i) { return stage_system(windows[i], periods, vertical); };
  out.stages.clear();
  for (std::size_t i = 0; i < windows.size(); ++i) {
    StageFit& f = out.stages.emplace_back();
    f.t_start = windows[i].t0;
    f.t_end = windows[i].t1;
    f.samples = windows[i].n;
    f.used = system(i).has_value();
  }
  std::array<double, 3> weight{1.0, 1.0, 1.0};
  Eigen::Vector4d c = Eigen::Vector4d::Zero();
  std::optional<Eigen::MatrixXd> inv;
  double dof = 0.0;
  for (int pass = 0;; ++pass) {
    Eigen::Matrix4d S = Eigen::Matrix4d::Zero();
    Eigen::Vector4d s = Eigen::Vector4d::Zero();
    dof = 0.0;
    for (std::size_t i = 0; i < windows.size(); ++i)
      if (auto sys = system(i)) {
        sys->weigh(weight);
        S += sys->S;
        s += sys->s;
        dof += sys->dof;
      }
    inv = inverse_spd(S);
    out.lever_valid = inv.has_value();
    if (!inv) return;
    c = *inv * s;
    if (pass == kWeightPasses) break;
    std::array<double, 3> rss_k{}, dof_k{};
    for (std::size_t i = 0; i < windows.size(); ++i)
      if (const auto sys = system(i))
        for (int k = 0; k < sys->n_axes; ++k) {
          const auto kk = static_cast<std::size_t>(k);
          rss_k[kk] += rss(sys->axes[kk], c);
          dof_k[kk] += sys->axis_dof[kk];
        }
    for (std::size_t k = 0; k < 3; ++k)
      if (dof_k[k] > 0.0) weight[k] = dof_k[k] / std::max(rss_k[k], 1e-30);
  }
  double sum_wrss = 0.0;
  std::vector<Eigen::Vector4d> pieces;
  for (std::size_t i = 0; i < windows.size(); ++i) {
    auto sys = system(i);
    if (!sys) continue;
    sys->weigh(weight);  // (as in the last pass: `solo` is the stage alone with the final weights)
    double r = 0.0, wr = 0.0;
    for (int k = 0; k < sys->n_axes; ++k) {
      const double rk = rss(sys->axes[static_cast<std::size_t>(k)], c);
      r += rk;
      wr += weight[static_cast<std::size_t>(k)] * rk;
    }
    sum_wrss += wr;
    out.stages[i].rms = std::sqrt(r / (sys->n_axes * static_cast<double>(windows[i].n)));
    if (const auto solo = inverse_spd(sys->S)) {
      out.stages[i].solo = true;
      out.stages[i].alone = *solo * sys->s;
      pieces.push_back(out.stages[i].alone);
    }
  }
  const Eigen::Matrix4d cov = std::max(sum_wrss / std::max(1.0, dof - 4.0), 1e-30) * *inv;
  const double k = scatter_inflation(pieces, cov.diagonal());
  out.lever = c;
  out.lever_cov = k * k * cov;
  out.lever_dof = pieces.size() >= 2 ? 4 * (static_cast<int>(pieces.size()) - 1) : 0;
  out.polar_y = to_polar(LeverArm::Y, out.lever.head<2>(), out.lever_cov.topLeftCorner<2, 2>());
  out.polar_z = to_polar(LeverArm::Z, out.lever.tail<2>(), out.lever_cov.bottomRightCorner<2, 2>());
}

/// The step ∇' = b_U − b_D of a period value (Eq 14–16) at every Z-down period (the Z-up value
/// interpolated to it; with `down_only` the prior cancels b_U: ∇' = −b_D; `at_up_too`: also at
/// the Z-up periods), their weighted mean, its variance from the periods' through the
/// interpolation, and the Birge ratio of the steps about the mean (pooled over the components).
struct Steps {
  bool ok = false;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero(), var = Eigen::Vector2d::Zero();
  double birge = 1.0;
  int dof = 0;
  std::vector<std::optional<Eigen::Vector2d>> at;  ///< per period
};

template <class Get>  // Get(period) -> {value, variance} per component
Steps steps(const std::vector<PeriodFit>& ps, bool down_only, int ncomp, Get get, bool at_up_too = false) {
  Steps out;
  out.at.resize(ps.size());
  // each step as a combination of the period values: its non-zero coefficients (at most three),
  // by increasing period (dense, the store would grow as the square of the periods)
  std::vector<std::vector<std::pair<Eigen::Index, double>>> lambda;
  std::vector<Eigen::Vector2d> value, var;
  for (std::size_t p = 0; p < ps.size(); ++p) {
    const bool down = ps[p].z_down;
    if (!ps[p].fitted || !(down || (at_up_too && !down_only)) || !std::isfinite(get(ps[p]).second.x())) continue;
    Eigen::VectorXd l = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(ps.size()));
    l[static_cast<Eigen::Index>(p)] = down ? -1.0 : 1.0;
    if (!down_only) {
      const auto w = interpolation(ps, !down, ps[p].t_mid());
      if (w.empty()) continue;
      for (const auto& [q, f] : w) l[static_cast<Eigen::Index>(q)] += down ? f : -f;
    }
    Eigen::Vector2d v = Eigen::Vector2d::Zero(), s2 = v;
    std::vector<std::pair<Eigen::Index, double>> nonzero;
    for (std::size_t q = 0; q < ps.size(); ++q) {
      const double c = l[static_cast<Eigen::Index>(q)];
      if (c == 0.0) continue;
      v += c * get(ps[q]).first;
      s2 += c * c * get(ps[q]).second;
      nonzero.emplace_back(static_cast<Eigen::Index>(q), c);
    }
    out.at[p] = v;
    lambda.push_back(std::move(nonzero));
    value.push_back(v);
    var.push_back(s2);
  }
  const auto n = static_cast<int>(value.size());
  if (n == 0) return out;
  out.ok = true;
  double chi2 = 0.0;
  for (int c = 0; c < ncomp; ++c) {
    double sw = 0.0;
    Eigen::VectorXd l = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(ps.size()));
    for (int i = 0; i < n; ++i) sw += 1.0 / var[static_cast<std::size_t>(i)][c];
    for (int i = 0; i < n; ++i) {
      const double w = 1.0 / var[static_cast<std::size_t>(i)][c] / sw;
      out.mean[c] += w * value[static_cast<std::size_t>(i)][c];
      for (const auto& [q, x] : lambda[static_cast<std::size_t>(i)]) l[q] += w * x;  // (the zeros add nothing)
    }
    for (int i = 0; i < n; ++i)
      chi2 += std::pow(value[static_cast<std::size_t>(i)][c] - out.mean[c], 2) / var[static_cast<std::size_t>(i)][c];
    for (std::size_t q = 0; q < ps.size(); ++q)
      if (l[static_cast<Eigen::Index>(q)] != 0.0)
        out.var[c] += std::pow(l[static_cast<Eigen::Index>(q)], 2) * get(ps[q]).second[c];
  }
  out.dof = ncomp * (n - 1);
  out.birge = out.dof > 0 ? std::sqrt(std::max(1.0, chi2 / out.dof)) : 1.0;
  return out;
}

/// steps() at the Z-down periods, the variance scaled by the Birge ratio of the steps at every
/// period, Z up and Z down (more degrees of freedom than the Z-down steps alone).
template <class Get>
Steps step_fit(const std::vector<PeriodFit>& ps, bool down_only, int ncomp, Get get) {
  Steps s = steps(ps, down_only, ncomp, get);
  const Steps all = steps(ps, down_only, ncomp, get, true);
  s.birge = all.birge;
  s.dof = all.dof;
  s.var *= s.birge * s.birge;
  return s;
}

/// Δβ from the periods' equivalent biases, b_z from their vertical slopes, and each Z-down
/// period in Table 1's form.
void fit_dbeta(FitResult& out, const FitOptions& o) {
  // the E and N fits of a period have independent noise: their disagreement scales the σ
  double chi2 = 0.0;
  int dof = 0;
  for (const PeriodFit& p : out.periods)
    if (p.fitted) {
      const Eigen::Vector2d d = p.east.bias - p.north.bias;
      chi2 += d.dot((p.east.bias_cov + p.north.bias_cov).inverse() * d);
      dof += 2;
    }
  out.period_inflation = dof > 0 ? std::sqrt(std::max(1.0, chi2 / dof)) : 1.0;
  for (PeriodFit& p : out.periods)
    for (Eigen::Matrix2d* c : {&p.bias_cov, &p.east.bias_cov, &p.north.bias_cov})
      *c *= std::pow(out.period_inflation, 2);

  const Steps z = step_fit(out.periods, false, 1, [](const PeriodFit& p) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return std::pair(Eigen::Vector2d(p.slope_up, 0.0), Eigen::Vector2d(p.has_vertical ? p.var_slope_up : nan, 1.0));
  });
  if (z.ok) {  // slope = ±b_z + what does not flip: ∇' = 2 b_z
    out.bias_z = 0.5 * z.mean.x();
    out.sigma_bias_z = 0.5 * std::sqrt(z.var.x());
  }
  const auto diag = [](const Eigen::Matrix2d& c) { return Eigen::Vector2d(c.diagonal()); };
  const Steps a = step_fit(out.periods, o.bias_calibrated_z_up, 2,
                           [&](const PeriodFit& p) { return std::pair(p.bias, diag(p.bias_cov)); });
  out.dbeta_valid = a.ok;
  if (!a.ok) return;
  const Steps e = steps(out.periods, o.bias_calibrated_z_up, 2,
                        [&](const PeriodFit& p) { return std::pair(p.east.bias, diag(p.east.bias_cov)); });
  const Steps n = steps(out.periods, o.bias_calibrated_z_up, 2,
                        [&](const PeriodFit& p) { return std::pair(p.north.bias, diag(p.north.bias_cov)); });
  // ∇' = b_U − b_D = [2Δβ_ax g, −2Δβ_ay g]
  out.dbeta_dof = a.dof;
  out.dbeta_birge = a.birge;
  out.dbeta_ax = a.mean.x() / (2.0 * o.g);
  out.dbeta_ay = -a.mean.y() / (2.0 * o.g);
  out.sigma_dbeta_ax = std::sqrt(a.var.x()) / (2.0 * o.g);
  out.sigma_dbeta_ay = std::sqrt(a.var.y()) / (2.0 * o.g);
  // each Z-down period in Table 1's form, from its E and N fits
  for (std::size_t i = 0; i < out.periods.size(); ++i) {
    PeriodFit& p = out.periods[i];
    if (!a.at[i] || !e.at[i] || !n.at[i] || !(p.omega_r > 0.0)) continue;
    p.has_step = true;
    p.nabla = *a.at[i];
    p.eq21 = eq21_from_bias_step(*e.at[i], *n.at[i], p.omega_r);
    const Eq21Dbeta db = dbeta_from_eq21(p.eq21, p.omega_r, o.g);
    p.dbeta_ax = db.ax();
    p.dbeta_ay = db.ay();
  }
}

}  // namespace

FitResult PaperFit::solve() const {
  const Impl& work = *impl_;
  // the open period compressed as if it closed (the store is not copied: memory stays that of
  // the store); an unfinished stage (no rest after the turn yet) is left out
  std::optional<ClosedPeriod> open;
  if (work.period) open = compress(*work.period);
  std::vector<const ClosedPeriod*> periods;
  for (const ClosedPeriod& w : work.periods) periods.push_back(&w);
  if (open) periods.push_back(&*open);
  const FitOptions& o = opt_;
  FitResult out;
  Eigen::Vector4d lever = Eigen::Vector4d::Zero();
  for (int it = 0;; ++it) {
    out.periods.clear();
    for (std::size_t i = 0; i < periods.size(); ++i)
      out.periods.push_back(fit_period(*periods[i], static_cast<int>(i), lever, o, work.vertical));
    if (it == o.iterations) break;
    fit_stages(work.stages, out.periods, work.vertical, out);
    if (out.lever_valid) lever = out.lever;
  }
  fit_dbeta(out, o);
  return out;
}

}  // namespace rins::filter
