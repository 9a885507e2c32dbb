#pragma once
// Error-state layouts (docs/DESIGN.md §3.2): named blocks {idx, dof}, size derived, checked at
// compile time to be contiguous. No raw offsets anywhere else: code addresses a block through
// seg<B>(x) and blk<B1, B2>(P).

#include <array>
#include <string_view>

#include <Eigen/Core>

namespace rins::filter {

struct Block {
  int idx;
  int dof;
  constexpr int end() const { return idx + dof; }
};

/// The default calibration layout of docs/DESIGN.md §3.2, in this order. The navigation blocks come
/// first (kNav states), the calibration blocks after them.
struct DefaultLayout {
  static constexpr Block att{0, 3};         ///< attitude error φ (E, N, U), rad
  static constexpr Block vel{3, 3};         ///< velocity error of O (E, N, U), m/s
  static constexpr Block pos{6, 3};         ///< position error (E, N, U), m
  static constexpr Block gyro_bias{9, 3};   ///< residual gyro drift ε in s, rad/s
  static constexpr Block accel_bias{12, 3}; ///< residual accelerometer bias ∇ in s, m/s^2
  static constexpr Block dbeta{15, 2};      ///< Δβ_ax, Δβ_ay, rad
  static constexpr Block lever_y{17, 2};    ///< lever arm of the y accelerometer about X: (r_y·e_y, r_y·e_z), m
  static constexpr Block lever_z{19, 2};    ///< lever arm of the z accelerometer about X: (r_z·e_y, r_z·e_z), m

  static constexpr std::array<Block, 8> blocks{att, vel, pos, gyro_bias, accel_bias, dbeta, lever_y, lever_z};
  static constexpr std::array<std::string_view, 8> block_names{
      "attitude", "velocity", "position", "gyro_bias", "accel_bias", "dbeta", "lever_arm_y", "lever_arm_z"};
  static constexpr int kSize = lever_z.end();
  static constexpr int kNav = pos.end();
  static constexpr int kCal = kSize - kNav;
  /// Name of every scalar state, for CSV headers.
  static constexpr std::array<std::string_view, kSize> state_names{
      "phi_e", "phi_n", "phi_u", "dv_e", "dv_n", "dv_u", "dp_e", "dp_n", "dp_u",
      "gyro_bias_x", "gyro_bias_y", "gyro_bias_z", "accel_bias_x", "accel_bias_y", "accel_bias_z",
      "dbeta_ax", "dbeta_ay", "lever_y_y", "lever_y_z", "lever_z_y", "lever_z_z"};
};

template <class Layout>
constexpr bool contiguous() {
  int next = 0;
  for (const Block& b : Layout::blocks) {
    if (b.idx != next || b.dof <= 0) return false;
    next = b.end();
  }
  return next == Layout::kSize;
}
static_assert(contiguous<DefaultLayout>(), "DefaultLayout blocks must tile the state without gaps");
static_assert(DefaultLayout::kNav == 9 && DefaultLayout::kSize == 21);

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

}  // namespace rins::filter
