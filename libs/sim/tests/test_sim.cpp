// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <hmcl/sim/OdometryDrift.h>
#include <hmcl/sim/Simulator.h>
#include <hmcl/sim/TerrainCourse.h>
#include <hmcl/sim/TouchdownSynthesizer.h>
#include <mrpt/config/CConfigFile.h>
#include <mrpt/math/wrap2pi.h>
#include <mrpt/system/filesystem.h>

#include <cmath>
#include <fstream>
#include <sstream>

using hmcl::sim::TerrainCourse;

TEST(TerrainCourse, PrimitivesComposeInOrder)
{
  const auto c = TerrainCourse::parse(
      "bounds -1 5 -2 2\n"
      "ramp 0 1 -1 1 0 0.2     # rises 0.2 m over 1 m\n"
      "box 1 2 -1 1 0.2\n"
      "addbox 1.5 2 0 1 0.05\n"
      "addpolygon 0.1 1.1 -0.5 1.3 -0.5 1.2 -0.3\n",
      "test");
  EXPECT_DOUBLE_EQ(c.height(-0.5, 0), 0.0);
  EXPECT_NEAR(c.height(0.5, 0), 0.1, 1e-12);
  EXPECT_NEAR(c.height(1.2, 0.5), 0.2, 1e-12);
  EXPECT_NEAR(c.height(1.7, 0.5), 0.25, 1e-12);
  EXPECT_NEAR(c.height(1.2, -0.45), 0.3, 1e-12);  // inside the triangle
  EXPECT_NEAR(c.height(1.2, -0.2), 0.2, 1e-12);   // outside it
  EXPECT_DOUBLE_EQ(c.height(0.5, 1.5), 0.0);      // beside the ramp
}

TEST(TerrainCourse, ErrorsNameTheLine)
{
  for (const auto& [text, where] :
       std::vector<std::pair<std::string, std::string>>{{"bounds 0 1 0 1\nramp 0 1 0 1 0\n", "c:2"},
                                                        {"bounds 0 1 0 1\nhill 0 1\n", "c:2"},
                                                        {"bounds 0 1 1 0\n", "c:1"},
                                                        {"ramp 0 1 0 1 0 1\n", "missing 'bounds'"}})
  {
    try
    {
      TerrainCourse::parse(text, "c");
      FAIL() << text;
    }
    catch (const std::exception& e)
    {
      EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << e.what();
    }
  }
}

TEST(TerrainCourse, Exp1CourseMatchesThePaper)
{
  const auto c = TerrainCourse::load(std::string(HMCL_SOURCE_DIR) + "/maps/exp1/course.txt");
  const double top = std::tan(12 * M_PI / 180) * 0.9;
  EXPECT_NEAR(c.height(0.45, 0) / 0.45, std::tan(12 * M_PI / 180), 1e-3);  // 12 deg ramp
  EXPECT_NEAR(c.height(2.1, 0.0) - top, 0.13, 1e-3);  // on the third chevron ridge
  EXPECT_NEAR(c.height(2.0, 0.0) - top, 0.0, 1e-3);   // in front of it
  ASSERT_TRUE(c.region("course"));
  EXPECT_NEAR(c.region("course")->x_max - c.region("course")->x_min, 4.6, 1e-9);
}

TEST(OdometryDrift, DeterministicPartsAreExact)
{
  hmcl::sim::TOdometryDriftOptions o;
  o.gyro_bias_deg_s = 0.02;
  o.gyro_bias_rw_deg_s = o.yaw_rw_deg = o.xy_rw = o.z_rw = o.rollpitch_std_deg = 0;
  o.xy_scale_error = 0;
  o.z_drift_per_m = 0.02;
  hmcl::sim::OdometryDrift d(o, 1);
  d.reset(mrpt::poses::CPose3D());
  for (int k = 1; k <= 100; ++k) d.step(mrpt::poses::CPose3D(0.1 * k, 0, 0, 0, 0, 0), 0.5);
  // 10 m walked: 20 cm up; 50 s of a 0.02 deg/s bias: 1 deg of yaw error
  EXPECT_NEAR(d.pose().z(), 0.2, 1e-9);
  EXPECT_NEAR(d.pose().yaw() * 180 / M_PI, 1.0, 1e-9);
  EXPECT_GT(std::abs(d.pose().y()), 0.05);  // the yaw error bends the path
}

TEST(Simulator, SameSeedSameRawlog)
{
  mrpt::config::CConfigFile ini(std::string(HMCL_SOURCE_DIR) + "/config_ini/exp1_sim.ini");
  hmcl::sim::TSimulationOptions o;
  o.loadFromConfigFile(ini, 3);
  o.trial.distance = 2.0;
  o.trial.duration = 20.0;
  auto bytes = [&](uint32_t seed)
  {
    const std::string d = mrpt::system::getTempFileName() + "_sim" + std::to_string(seed);
    hmcl::sim::Simulator(o, seed).run(d, nullptr);
    std::ifstream f(d + "/odometry.tum");
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  };
  const auto a = bytes(5), b = bytes(5), c = bytes(6);
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(Simulator, KidnappingCarriesTheRobotUnseenByTheOdometry)
{
  mrpt::config::CConfigFile ini(std::string(HMCL_SOURCE_DIR) + "/config_ini/exp3_sim.ini");
  hmcl::sim::TSimulationOptions o;
  o.loadFromConfigFile(ini, 1);
  o.trial.duration *= 6.0 / o.trial.distance;
  o.trial.distance = 6.0;
  o.materials_file.clear();  // no touchdown signals: faster, the same walk
  o.kidnap = hmcl::sim::TSimulationOptions::TKidnap{40, 1.0, 0.5, 30};
  const std::string d = mrpt::system::getTempFileName() + "_kidnap";
  const auto sum = hmcl::sim::Simulator(o, 3).run(d, nullptr);
  const auto read = [](const std::string& f)
  {
    std::vector<mrpt::poses::CPose3D> v;
    std::ifstream in(f);
    std::string line;
    while (std::getline(in, line))
    {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream l(line);
      double t, x, y, z, qx, qy, qz, qw;
      l >> t >> x >> y >> z >> qx >> qy >> qz >> qw;
      v.emplace_back(mrpt::math::CQuaternionDouble(qw, qx, qy, qz), x, y, z);
    }
    return v;
  };
  const auto gt = read(d + "/ground_truth.tum"), odo = read(d + "/odometry.tum");
  ASSERT_GT(gt.size(), 60u);
  // the truth jumps by (1.0, 0.5) m and 30 degrees at step 40, and only there
  // (the recorded truth has the motion capture's millimetres of noise)
  EXPECT_NEAR(gt[40].x() - gt[39].x(), 1.0, 0.01);
  EXPECT_NEAR(gt[40].y() - gt[39].y(), 0.5, 0.01);
  EXPECT_NEAR(mrpt::math::wrapToPi(gt[40].yaw() - gt[39].yaw()) * 180 / M_PI, 30, 0.5);
  for (std::size_t k = 1; k < gt.size(); ++k)
    if (k != 40)
    {
      ASSERT_LT(gt[k].distanceTo(gt[k - 1]), 0.1) << "step " << k;
    }
  // the odometry does not see it: no jump, and the distance walked leaves the carry out
  EXPECT_LT(std::hypot(odo[40].x() - odo[39].x(), odo[40].y() - odo[39].y()), 0.02);
  EXPECT_NEAR(mrpt::math::wrapToPi(odo[40].yaw() - odo[39].yaw()) * 180 / M_PI, 0, 1.0);
  EXPECT_NEAR(sum.distance, 6.0, 0.07);
  // before the carry the feet planned no foothold past it: the steps are a normal stride
  EXPECT_LT(gt[39].distanceTo(gt[38]), 0.1);
  // a step outside the run is an error naming it
  o.kidnap->step = 100000;
  EXPECT_THROW(hmcl::sim::Simulator(o, 3).run(d + "2", nullptr), std::runtime_error);
}

TEST(Simulator, MissingTrialSectionIsAnError)
{
  mrpt::config::CConfigFile ini(std::string(HMCL_SOURCE_DIR) + "/config_ini/exp1_sim.ini");
  hmcl::sim::TSimulationOptions o;
  try
  {
    o.loadFromConfigFile(ini, 9);
    FAIL();
  }
  catch (const std::exception& e)
  {
    EXPECT_NE(std::string(e.what()).find("[Trial9]"), std::string::npos) << e.what();
  }
}

TEST(TerrainCourse, MaterialLayer)
{
  const auto c = TerrainCourse::parse(
      "bounds 0 2 0 1\nresolution 0.5\nclasses gum sand gravel\nmaterial gum\n"
      "material sand 1 2 0 1\nmaterial gravel 1.5 2 0.5 1\n",
      "test");
  ASSERT_EQ(c.classes().size(), 3u);
  EXPECT_EQ(c.materialAt(0.5, 0.5), 0);
  EXPECT_EQ(c.materialAt(1.2, 0.2), 1);
  EXPECT_EQ(c.materialAt(1.7, 0.7), 2);  // later lines win
  // the class layer on the survey grid (5 x 3 cell centres)
  const auto g = c.classSurvey();
  ASSERT_EQ(g.size(), 15u);
  EXPECT_EQ(g[0], 0);          // (0, 0)
  EXPECT_EQ(g[2], 1);          // (1, 0)
  EXPECT_EQ(g[2 * 5 + 4], 0);  // (2, 1): boxes are half-open, the ground's class at the edge
  EXPECT_EQ(g[1 * 5 + 3], 2);  // (1.5, 0.5)
  // no material layer: -1 everywhere
  EXPECT_EQ(TerrainCourse::parse("bounds 0 1 0 1\n", "t").materialAt(0.5, 0.5), -1);
}

TEST(TerrainCourse, MaterialErrorsNameTheLine)
{
  auto expectError = [](const std::string& text, const std::string& what)
  {
    try
    {
      TerrainCourse::parse(text, "course.txt");
      FAIL() << text;
    }
    catch (const std::exception& e)
    {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expectError("bounds 0 1 0 1\nmaterial gum\n", "course.txt:2: material 'gum' is not in");
  expectError("bounds 0 1 0 1\nclasses a b\nmaterial c\n", "course.txt:3: material 'c'");
  expectError("bounds 0 1 0 1\nclasses a a\n", "listed twice");
  expectError("bounds 0 1 0 1\nclasses a b\nmaterial a 0 1 0\n", "course.txt:3:");
  expectError("bounds 0 1 0 1\nclasses a b\n", "no 'material' line");
}

TEST(Simulator, ClassCourseRecordsTouchdownSignals)
{
  mrpt::config::CConfigFile ini(std::string(HMCL_SOURCE_DIR) + "/config_ini/exp3_sim.ini");
  hmcl::sim::TSimulationOptions o;
  o.loadFromConfigFile(ini, 9);
  o.trial.distance = 1.0;
  o.trial.duration = 10.0;
  const std::string d = mrpt::system::getTempFileName() + "_sim3";
  hmcl::sim::Simulator(o, 4).run(d, nullptr);
  EXPECT_TRUE(mrpt::system::fileExists(d + "/map_class.ini"));
  EXPECT_TRUE(mrpt::system::fileExists(d + "/map_class_classes.png"));
  // signals are large: the rawlog is much bigger than the same walk without them
  const auto withSignals = mrpt::system::getFileSize(d + "/run.rawlog");
  o.materials_file.clear();
  const std::string d2 = d + "_nosig";
  hmcl::sim::Simulator(o, 4).run(d2, nullptr);
  EXPECT_GT(withSignals, 5 * mrpt::system::getFileSize(d2 + "/run.rawlog"));
}

TEST(SurveyErrors, NoneGiveTheExactSurveyEachItsOwnError)
{
  // a 20 cm box on flat ground, two materials split at x = 1
  const auto c = TerrainCourse::parse(
      "bounds 0 2 0 1\nresolution 0.02\nbox 0.5 1.5 0.3 0.7 0.2\nclasses gum sand\n"
      "material gum\nmaterial sand 1 2 0 1\n",
      "test");
  const auto exact = c.survey(0.0, 3);
  const auto exactClasses = c.classSurvey();
  auto differing = [&](const hmcl::maps::CElevationGridMap& m, double tol)
  {
    std::size_t n = 0;
    for (std::size_t iy = 0; iy < m.sizeY(); ++iy)
      for (std::size_t ix = 0; ix < m.sizeX(); ++ix)
        n += std::abs(m.cell(ix, iy) - exact.cell(ix, iy)) > tol;
    return n;
  };
  // all zero: the same cells exactly
  EXPECT_EQ(differing(c.survey(0.0, 3, hmcl::sim::TSurveyErrors{}), 0.0), 0u);
  EXPECT_EQ(c.classSurvey(hmcl::sim::TSurveyErrors{}, 3), exactClasses);
  const std::size_t cells = exact.sizeX() * exact.sizeY();
  {
    // a registration error moves the box's edges: a band of cells along its 2.4 m outline
    hmcl::sim::TSurveyErrors e;
    e.registration_xy = 0.03;
    const auto m = c.survey(0.0, 3, e);
    const auto n = differing(m, 0.1);
    EXPECT_GT(n, 10u);
    EXPECT_LT(n, 2.4 * 0.12 / (0.02 * 0.02));  // within 12 cm of the outline
    const auto again = c.survey(0.0, 3, e);    // same seed, same map
    for (std::size_t iy = 0; iy < m.sizeY(); ++iy)
      for (std::size_t ix = 0; ix < m.sizeX(); ++ix) ASSERT_EQ(again.cell(ix, iy), m.cell(ix, iy));
    // the class layer moves with it
    EXPECT_NE(c.classSurvey(e, 3), exactClasses);
  }
  {
    // edge smoothing: the cells beside an edge lie between the levels, the rest are exact
    hmcl::sim::TSurveyErrors e;
    e.edge_smoothing = 1;
    const auto m = c.survey(0.0, 3, e);
    std::size_t between = 0;
    for (std::size_t iy = 0; iy < m.sizeY(); ++iy)
      for (std::size_t ix = 0; ix < m.sizeX(); ++ix)
        between += m.cell(ix, iy) > 0.01f && m.cell(ix, iy) < 0.19f;
    EXPECT_GT(between, 200u);                // two cells wide along 2.4 m of edge: ~240
    EXPECT_EQ(differing(m, 1e-6), between);  // and only those changed
  }
  {
    hmcl::sim::TSurveyErrors e;
    e.outlier_share = 0.05;
    const double share = double(differing(c.survey(0.0, 3, e), 1e-6)) / double(cells);
    EXPECT_NEAR(share, 0.05, 0.01);
  }
  {
    hmcl::sim::TSurveyErrors e;
    e.class_mislabel_share = 0.1;
    const auto g = c.classSurvey(e, 3);
    std::size_t wrong = 0;
    for (std::size_t i = 0; i < g.size(); ++i) wrong += g[i] != exactClasses[i];
    EXPECT_NEAR(double(wrong) / double(g.size()), 0.1, 0.015);
  }
}

TEST(TMaterial, StaticSinkageSolvesTheContactModel)
{
  hmcl::sim::TMaterial hard;
  hard.stiffness = 30000;
  EXPECT_NEAR(hard.staticSinkage(75), 0.0025, 1e-12);  // linear: F / k
  hmcl::sim::TMaterial foam;
  foam.stiffness = 4000;
  foam.hardening = 90;
  const double d = foam.staticSinkage(75);
  EXPECT_NEAR(foam.stiffness * d * (1 + foam.hardening * d), 75, 1e-9);
  EXPECT_GT(d, 0.009);
  EXPECT_LT(d, 0.011);
  EXPECT_EQ(foam.staticSinkage(0), 0);
}
