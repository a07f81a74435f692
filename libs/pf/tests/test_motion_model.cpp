// SPDX-License-Identifier: BSD-3-Clause
// stepMotion: the odometry increment and its tangent-space noise as the prediction kernel
// takes them, with and without the marginalized vertical state.
#include <gtest/gtest.h>
#include <hmcl/pf/MotionModel.h>
#include <mrpt/obs/CActionRobotMovement3D.h>

#include <cmath>

namespace
{
mrpt::obs::CActionCollection step(double dx, double varX)
{
  mrpt::obs::CActionRobotMovement3D a;
  a.poseChange.mean = mrpt::poses::CPose3D(dx, 0, 0, 0, 0, 0);
  a.poseChange.cov.setZero();
  for (int i = 0; i < 6; ++i) a.poseChange.cov(i, i) = i == 0 ? varX : 1e-6;
  mrpt::obs::CActionCollection c;
  c.insert(a);
  return c;
}
}  // namespace

TEST(MotionModel, TheIncrementAndItsNoiseAsTheKernelTakesThem)
{
  hmcl::pf::TMotionModelOptions m;
  m.cov_scale = 4, m.extra_std_xy = 0.01, m.extra_std_rollpitch_deg = 0;
  const auto acts = step(0.065, 1e-4);
  const auto full = hmcl::pf::stepMotion(&acts, m, false);
  EXPECT_DOUBLE_EQ(full.pp.td[0], 0.065);
  EXPECT_EQ(full.pp.ndims, 6);
  // x: sqrt(4 * 1e-4 + 0.01^2)
  EXPECT_NEAR(full.pp.L[0][0], std::sqrt(4e-4 + 1e-4), 1e-12);
  EXPECT_EQ(full.Q[0], 0.0);
  // marginalized: z, rx, ry leave the sampled dimensions for Q
  const auto marg = hmcl::pf::stepMotion(&acts, m, true);
  EXPECT_EQ(marg.pp.ndims, 3);
  EXPECT_EQ(marg.pp.dims[0], 0);
  EXPECT_EQ(marg.pp.dims[1], 1);
  EXPECT_EQ(marg.pp.dims[2], 5);
  EXPECT_NEAR(marg.Q[0], 4e-6, 1e-15);
  EXPECT_GT(marg.Q[1], 0.0);
  EXPECT_EQ(marg.Q[1], marg.Q[2]);
  // no odometry: no increment, only the extra noise (x and y here)
  const auto none = hmcl::pf::stepMotion(nullptr, m, true);
  EXPECT_EQ(none.pp.td[0], 0.0);
  EXPECT_EQ(none.pp.ndims, 2);
  EXPECT_NEAR(none.pp.L[1][1], 0.01, 1e-12);
}
