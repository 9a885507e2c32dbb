#pragma once
// The figures of a navigation pass (tools::NavigateSummary) compared between two runs.

#include <gtest/gtest.h>

#include "tools/pipeline.hpp"

namespace rins::test {

/// Every figure of `b` (maximum speed; with a truth, the maximum and final errors) is bit for bit `a`'s.
inline void expect_same_figures(const tools::NavigateSummary& a, const tools::NavigateSummary& b) {
  EXPECT_EQ(b.max_horizontal_velocity_error_m_s, a.max_horizontal_velocity_error_m_s);
  EXPECT_EQ(b.final_horizontal_velocity_error_m_s, a.final_horizontal_velocity_error_m_s);
  EXPECT_EQ(b.final_horizontal_position_error_m, a.final_horizontal_position_error_m);
  EXPECT_EQ(b.max_abs_attitude_error_rad, a.max_abs_attitude_error_rad);
  EXPECT_EQ(b.final_attitude_error_rad, a.final_attitude_error_rad);
  EXPECT_EQ(b.max_horizontal_speed_m_s, a.max_horizontal_speed_m_s);
}

}  // namespace rins::test
