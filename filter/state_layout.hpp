#pragma once
// Error-state layouts (docs/DESIGN.md §3.2): named blocks {idx, dof}, size derived, checked at
// compile time to be contiguous, and one descriptor per calibration state saying which sensor
// parameter it is. No raw offsets anywhere else: code addresses a block through seg<B>(x) and
// blk<B1, B2>(P), and a calibration state through Layout::cal_states (layout_ops.hpp maps it to
// models::ImuParameters, to its σ, its noise and its column of F). Two layouts exist:
//   PaperLayout  (21 states, `filter.layout: paper`): Δβ_ax, Δβ_ay and the y, z lever arms of the
//                y and z accelerometers, the paper's calibration;
//   FullLayout   (28 states, `filter.layout: full`): all six installation angles and the
//                lever-arm components the gimbal rotations about X and Z can excite (x
//                accelerometer: x, y; y: x, y, z; z: y, z);
//   FullGyroScaleLayout (37 states, `filter.layout: full_gyro_scale`): the full layout and the
//                gyro scale-factor/misalignment matrix K_g, a switchable sub-block;
//   FullScaleLayout (40 states, `filter.layout: full_scale`): full_gyro_scale and the three
//                accelerometer scale-factor errors k_i, a second sub-block.
// The navigation and sensor-bias blocks are common to all, at the same offsets.

#include <array>
#include <cstdint>
#include <string_view>

#include <Eigen/Core>

namespace rins::filter {

struct Block {
  int idx;
  int dof;
  constexpr int end() const { return idx + dof; }
};

/// The sensor parameter a calibration state stands for (a residual true − compensated of it).
enum class Quantity : std::uint8_t {
  GyroBias,      ///< ε_i, rad/s (i = axis)
  AccelBias,     ///< ∇_i, m/s^2 (i = accelerometer)
  InstallAngle,  ///< installation angle i in models::InstallationAngles order (β_ax, β_ay, α_ax,
                 ///< α_ay, δ_azX, δ_azY), rad
  LeverArm,      ///< component j of the lever arm r_i of accelerometer i, m
  GyroScale,     ///< entry (i, j) of K_g (ω̃ = (I + K_g) ω), dimensionless
  AccelScale,    ///< scale-factor error k_i of accelerometer i (f̃_i = (1 + k_i) u_i·f_i + ∇_i), dimensionless
};
struct CalState {
  Quantity q;
  int i = 0;
  int j = 0;
};

/// The selectable layouts (scenario key filter.layout).
enum class LayoutKind : std::uint8_t { Paper, Full, FullGyroScale, FullScale };

/// The blocks every layout starts with, at these offsets: the navigation errors, then the biases.
struct NavigationAndBiasBlocks {
  static constexpr Block att{0, 3};         ///< attitude error φ (E, N, U), rad
  static constexpr Block vel{3, 3};         ///< velocity error of O (E, N, U), m/s
  static constexpr Block pos{6, 3};         ///< position error (E, N, U), m
  static constexpr Block gyro_bias{9, 3};   ///< residual gyro drift ε in s, rad/s
  static constexpr Block accel_bias{12, 3}; ///< residual accelerometer bias ∇ in s, m/s^2
};

/// The paper's layout, in this order. The navigation blocks come first (kNav states), the
/// calibration blocks after them.
struct PaperLayout : NavigationAndBiasBlocks {
  static constexpr LayoutKind kind = LayoutKind::Paper;
  static constexpr std::string_view name = "paper";
  static constexpr Block dbeta{15, 2};      ///< Δβ_ax, Δβ_ay, rad
  static constexpr Block lever_y{17, 2};    ///< lever arm of the y accelerometer about X: (r_y·e_y, r_y·e_z), m
  static constexpr Block lever_z{19, 2};    ///< lever arm of the z accelerometer about X: (r_z·e_y, r_z·e_z), m

  static constexpr std::array<Block, 8> blocks{att, vel, pos, gyro_bias, accel_bias, dbeta, lever_y, lever_z};
  static constexpr std::array<std::string_view, 8> block_names{
      "attitude", "velocity", "position", "gyro_bias", "accel_bias", "dbeta", "lever_arm_y", "lever_arm_z"};
  static constexpr int kSize = lever_z.end();
  static constexpr int kNav = pos.end();
  static constexpr int kCal = kSize - kNav;
  /// Name of every scalar state, for CSV headers (the calibration ones after the truth keys).
  static constexpr std::array<std::string_view, kSize> state_names{
      "phi_e", "phi_n", "phi_u", "dv_e", "dv_n", "dv_u", "dp_e", "dp_n", "dp_u",
      "gyro_bias_x", "gyro_bias_y", "gyro_bias_z", "accel_bias_x", "accel_bias_y", "accel_bias_z",
      "dbeta_ax", "dbeta_ay", "lever_y_y", "lever_y_z", "lever_z_y", "lever_z_z"};
  static constexpr std::array<CalState, kCal> cal_states{{
      {Quantity::GyroBias, 0}, {Quantity::GyroBias, 1}, {Quantity::GyroBias, 2},
      {Quantity::AccelBias, 0}, {Quantity::AccelBias, 1}, {Quantity::AccelBias, 2},
      {Quantity::InstallAngle, 0}, {Quantity::InstallAngle, 1},
      {Quantity::LeverArm, 1, 1}, {Quantity::LeverArm, 1, 2}, {Quantity::LeverArm, 2, 1}, {Quantity::LeverArm, 2, 2}}};
};

/// The full systematic layout: the paper's plus every installation angle and every lever-arm
/// component the rotations about X and Z excite.
struct FullLayout : NavigationAndBiasBlocks {
  static constexpr LayoutKind kind = LayoutKind::Full;
  static constexpr std::string_view name = "full";
  static constexpr Block install{15, 6};     ///< β_ax, β_ay, α_ax, α_ay, δ_azX, δ_azY, rad
  static constexpr Block lever_x{21, 2};     ///< r_x·e_x, r_x·e_y, m
  static constexpr Block lever_y{23, 3};     ///< r_y·e_x, r_y·e_y, r_y·e_z, m
  static constexpr Block lever_z{26, 2};     ///< r_z·e_y, r_z·e_z, m

  static constexpr std::array<Block, 9> blocks{att, vel, pos, gyro_bias, accel_bias, install, lever_x, lever_y, lever_z};
  static constexpr std::array<std::string_view, 9> block_names{
      "attitude", "velocity", "position", "gyro_bias", "accel_bias", "installation", "lever_arm_x", "lever_arm_y",
      "lever_arm_z"};
  static constexpr int kSize = lever_z.end();
  static constexpr int kNav = pos.end();
  static constexpr int kCal = kSize - kNav;
  static constexpr std::array<std::string_view, kSize> state_names{
      "phi_e", "phi_n", "phi_u", "dv_e", "dv_n", "dv_u", "dp_e", "dp_n", "dp_u",
      "gyro_bias_x", "gyro_bias_y", "gyro_bias_z", "accel_bias_x", "accel_bias_y", "accel_bias_z",
      "dbeta_ax", "dbeta_ay", "alpha_ax", "alpha_ay", "delta_azx", "delta_azy",
      "lever_x_x", "lever_x_y", "lever_y_x", "lever_y_y", "lever_y_z", "lever_z_y", "lever_z_z"};
  static constexpr std::array<CalState, kCal> cal_states{{
      {Quantity::GyroBias, 0}, {Quantity::GyroBias, 1}, {Quantity::GyroBias, 2},
      {Quantity::AccelBias, 0}, {Quantity::AccelBias, 1}, {Quantity::AccelBias, 2},
      {Quantity::InstallAngle, 0}, {Quantity::InstallAngle, 1}, {Quantity::InstallAngle, 2},
      {Quantity::InstallAngle, 3}, {Quantity::InstallAngle, 4}, {Quantity::InstallAngle, 5},
      {Quantity::LeverArm, 0, 0}, {Quantity::LeverArm, 0, 1},
      {Quantity::LeverArm, 1, 0}, {Quantity::LeverArm, 1, 1}, {Quantity::LeverArm, 1, 2},
      {Quantity::LeverArm, 2, 1}, {Quantity::LeverArm, 2, 2}}};
};

/// `base` followed by `extra`: the state names and calibration states of a layout that appends a
/// sub-block to another.
template <class T, std::size_t N, std::size_t M>
constexpr std::array<T, N + M> appended(const std::array<T, N>& base, const std::array<T, M>& extra) {
  std::array<T, N + M> out{};
  for (std::size_t k = 0; k < N; ++k) out[k] = base[k];
  for (std::size_t k = 0; k < M; ++k) out[N + k] = extra[k];
  return out;
}

/// The full layout with the gyro scale-factor/misalignment sub-block K_g added after it (the
/// blocks of FullLayout are inherited, at the same offsets).
struct FullGyroScaleLayout : FullLayout {
  static constexpr LayoutKind kind = LayoutKind::FullGyroScale;
  static constexpr std::string_view name = "full_gyro_scale";
  static constexpr Block gyro_scale{28, 9};  ///< K_g row by row (xx, xy, xz, yx, …), dimensionless

  static constexpr std::array<Block, 10> blocks{att, vel, pos, gyro_bias, accel_bias, install, lever_x, lever_y, lever_z, gyro_scale};
  static constexpr std::array<std::string_view, 10> block_names{
      "attitude", "velocity", "position", "gyro_bias", "accel_bias", "installation", "lever_arm_x", "lever_arm_y",
      "lever_arm_z", "gyro_scale"};
  static constexpr int kSize = gyro_scale.end();
  static constexpr int kNav = pos.end();
  static constexpr int kCal = kSize - kNav;
  static constexpr std::array<std::string_view, kSize> state_names = appended(
      FullLayout::state_names, std::array<std::string_view, 9>{"gyro_scale_xx", "gyro_scale_xy", "gyro_scale_xz",
                                                               "gyro_scale_yx", "gyro_scale_yy", "gyro_scale_yz",
                                                               "gyro_scale_zx", "gyro_scale_zy", "gyro_scale_zz"});
  static constexpr std::array<CalState, kCal> cal_states = appended(FullLayout::cal_states, [] {
    std::array<CalState, 9> c{};
    for (int k = 0; k < 9; ++k) c[static_cast<std::size_t>(k)] = {Quantity::GyroScale, k / 3, k % 3};
    return c;
  }());
};

/// full_gyro_scale with the accelerometer scale-factor sub-block k = (k_x, k_y, k_z) added after it
/// (the blocks of FullGyroScaleLayout are inherited, at the same offsets).
struct FullScaleLayout : FullGyroScaleLayout {
  static constexpr LayoutKind kind = LayoutKind::FullScale;
  static constexpr std::string_view name = "full_scale";
  static constexpr Block accel_scale{37, 3};  ///< k_x, k_y, k_z, dimensionless

  static constexpr std::array<Block, 11> blocks{att,     vel,     pos,     gyro_bias,  accel_bias, install,
                                                lever_x, lever_y, lever_z, gyro_scale, accel_scale};
  static constexpr std::array<std::string_view, 11> block_names{
      "attitude", "velocity", "position", "gyro_bias", "accel_bias", "installation", "lever_arm_x", "lever_arm_y",
      "lever_arm_z", "gyro_scale", "accel_scale"};
  static constexpr int kSize = accel_scale.end();
  static constexpr int kNav = pos.end();
  static constexpr int kCal = kSize - kNav;
  static constexpr std::array<std::string_view, kSize> state_names = appended(
      FullGyroScaleLayout::state_names, std::array<std::string_view, 3>{"accel_scale_x", "accel_scale_y", "accel_scale_z"});
  static constexpr std::array<CalState, kCal> cal_states = appended(
      FullGyroScaleLayout::cal_states,
      std::array<CalState, 3>{{{Quantity::AccelScale, 0}, {Quantity::AccelScale, 1}, {Quantity::AccelScale, 2}}});
};

/// The layout of the shipped default scenario and of the code that has not been made
/// layout-generic (the offline smoothers, the paper fit, consistency and tuning).
using DefaultLayout = PaperLayout;

template <class Layout>
constexpr bool contiguous() {
  int next = 0;
  for (const Block& b : Layout::blocks) {
    if (b.idx != next || b.dof <= 0) return false;
    next = b.end();
  }
  return next == Layout::kSize;
}
/// The navigation and bias blocks at the same offsets in every layout; the calibration states'
/// descriptors start with the six biases.
template <class Layout>
constexpr bool common_head() {
  if (Layout::att.idx != 0 || Layout::vel.idx != 3 || Layout::pos.idx != 6 || Layout::kNav != 9) return false;
  if (Layout::gyro_bias.idx != 9 || Layout::accel_bias.idx != 12) return false;
  for (int k = 0; k < 3; ++k) {
    const CalState& g = Layout::cal_states[static_cast<std::size_t>(k)];
    const CalState& a = Layout::cal_states[static_cast<std::size_t>(k + 3)];
    if (g.q != Quantity::GyroBias || g.i != k || a.q != Quantity::AccelBias || a.i != k) return false;
  }
  return true;
}
static_assert(contiguous<PaperLayout>() && common_head<PaperLayout>(), "PaperLayout blocks must tile the state");
static_assert(contiguous<FullLayout>() && common_head<FullLayout>(), "FullLayout blocks must tile the state");
static_assert(contiguous<FullGyroScaleLayout>() && common_head<FullGyroScaleLayout>(), "FullGyroScaleLayout blocks must tile the state");
static_assert(contiguous<FullScaleLayout>() && common_head<FullScaleLayout>(), "FullScaleLayout blocks must tile the state");
static_assert(PaperLayout::kSize == 21 && FullLayout::kSize == 28 && FullGyroScaleLayout::kSize == 37 &&
              FullScaleLayout::kSize == 40);

template <class Layout>
using StateVector = Eigen::Matrix<double, Layout::kSize, 1>;
template <class Layout>
using StateMatrix = Eigen::Matrix<double, Layout::kSize, Layout::kSize>;

/// The segment of block B of a state vector.
template <Block B, class V>
auto seg(V& x) {
  return x.template segment<B.dof>(B.idx);
}
/// The (B1, B2) block of a state matrix.
template <Block B1, Block B2, class M>
auto blk(M& m) {
  return m.template block<B1.dof, B2.dof>(B1.idx, B2.idx);
}

/// Calls f(Layout{}) with the layout of `kind`: the one runtime switch between layouts.
template <class F>
decltype(auto) with_layout(LayoutKind kind, F&& f) {
  switch (kind) {
    case LayoutKind::Full: return f(FullLayout{});
    case LayoutKind::FullGyroScale: return f(FullGyroScaleLayout{});
    case LayoutKind::FullScale: return f(FullScaleLayout{});
    case LayoutKind::Paper: break;
  }
  return f(PaperLayout{});
}

/// The scenario name of a layout ("paper", "full", "full_gyro_scale", "full_scale").
inline std::string_view layout_name(LayoutKind kind) {
  return with_layout(kind, []<class L>(L) { return L::name; });
}

}  // namespace rins::filter
