// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <hmcl/eval/trajectory.h>
#include <mrpt/system/filesystem.h>

#include <fstream>

using namespace hmcl::eval;

TEST(Eval, AteIsMeanTranslationErrorWithoutAlignment)
{
  Trajectory gt, est;
  for (int i = 0; i < 4; ++i)
  {
    gt.push_back({double(i), mrpt::poses::CPose3D(i, 0, 0, 0, 0, 0)});
    // errors 0, 1, 2, 3 m along y; a constant offset would be removed by alignment
    est.push_back({double(i), mrpt::poses::CPose3D(i, i, 0, 0.1, 0, 0)});
  }
  const auto a = compute_ate(gt, est);
  EXPECT_EQ(a.matched, 4u);
  EXPECT_NEAR(a.ate, 1.5, 1e-12);
  EXPECT_NEAR(a.ate_y, 1.5, 1e-12);
  EXPECT_NEAR(a.ate_x, 0.0, 1e-12);
  EXPECT_NEAR(a.yaw_deg, 0.1 * 180 / M_PI, 1e-9);
  EXPECT_NEAR(a.max, 3.0, 1e-12);
  const auto b =
      compute_ate(gt, est, 0.05, [](const mrpt::poses::CPose3D& p) { return p.x() >= 2; });
  EXPECT_EQ(b.matched, 2u);
  EXPECT_NEAR(b.ate, 2.5, 1e-12);
}

TEST(Eval, TumRoundTripAndBadLines)
{
  const std::string f = mrpt::system::getTempFileName() + ".tum";
  Trajectory t = {{1.5, mrpt::poses::CPose3D(1, 2, 3, 0.3, -0.2, 0.1)}};
  save_tum(f, t);
  const auto b = load_tum(f);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_NEAR(b[0].t, 1.5, 1e-9);
  EXPECT_NEAR(b[0].pose.distanceTo(t[0].pose), 0, 1e-6);
  EXPECT_NEAR(b[0].pose.yaw(), 0.3, 1e-6);
  std::ofstream(f, std::ios::app) << "2.0 1 2 3 0 0\n";
  try
  {
    load_tum(f);
    FAIL();
  }
  catch (const std::exception& e)
  {
    EXPECT_NE(std::string(e.what()).find(":3:"), std::string::npos) << e.what();
  }
}

TEST(Eval, ParseBox)
{
  const auto b = parse_box("-0.2,4.4,-0.9,0.9");
  EXPECT_TRUE(b.contains(0, 0));
  EXPECT_FALSE(b.contains(5, 0));
  EXPECT_THROW(parse_box("1,2,3"), std::runtime_error);
}
