// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <hmcl/maps/CTerrainClassGridMap.h>
#include <hmcl/maps/load_maps.h>
#include <hmcl/maps/registration.h>
#include <mrpt/config/CConfigFile.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/obs/CObservationRobotPose.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/filesystem.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>

using hmcl::maps::CElevationGridMap;
using hmcl::maps::ClassVariant;
using hmcl::maps::CTerrainClassGridMap;
using hmcl::maps::HapticMode;
using hmcl::obs::CObservationTerrainClass;

namespace
{
constexpr double kInvSqrt2Pi = 0.39894228040143267794;

/** 2 cm grid over [0, 2] x [0, 1]: class a for x < 1, class b for x >= 1, plus a small
 *  island of class c at (1.5, 0.5). */
CTerrainClassGridMap tileMap()
{
  CTerrainClassGridMap m(0.0, 0.0, 0.02, 101, 51, {"a", "b", "c"});
  std::vector<uint8_t> cls(101 * 51);
  for (std::size_t iy = 0; iy < 51; ++iy)
    for (std::size_t ix = 0; ix < 101; ++ix) cls[iy * 101 + ix] = ix < 50 ? 0 : 1;
  cls[25 * 101 + 75] = 2;
  m.setClassLayer(cls);
  return m;
}

std::string tmpDir()
{
  const std::string d = mrpt::system::getTempFileName() + "_cmap";
  mrpt::system::createDirectory(d);
  return d;
}

CObservationTerrainClass::Ptr oneFoot(std::vector<float> p, float x, float y)
{
  auto o = CObservationTerrainClass::Create();
  o->classNames = {"a", "b", "c"};
  o->probabilities[0] = std::move(p);
  o->footPositions[0] = {x, y, 0};
  return o;
}
}  // namespace

TEST(CTerrainClassGridMap, DistanceTransformMatchesBruteForce)
{
  // random classes on an irregular grid: every lookup against the exact nearest cell
  CTerrainClassGridMap m(-1.0, 0.5, 0.05, 37, 23, {"a", "b", "c", "d"});
  mrpt::random::CRandomGenerator rng(3);
  std::vector<uint8_t> cls(37 * 23);
  for (auto& c : cls) c = uint8_t(rng.drawUniform32bit() % 3);  // class d is absent
  m.setClassLayer(cls);
  for (int t = 0; t < 300; ++t)
  {
    const double x = rng.drawUniform(-1.0, -1.0 + 36 * 0.05),
                 y = rng.drawUniform(0.5, 0.5 + 22 * 0.05);
    const long ix = std::lround((x + 1.0) / 0.05), iy = std::lround((y - 0.5) / 0.05);
    for (std::size_t c = 0; c < 4; ++c)
    {
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t jy = 0; jy < 23; ++jy)
        for (std::size_t jx = 0; jx < 37; ++jx)
          if (cls[jy * 37 + jx] == c)
            best =
                std::min(best, 0.05 * std::hypot(double(jx) - double(ix), double(jy) - double(iy)));
      const double d = m.distanceToClass(x, y, c);
      if (std::isinf(best))
        EXPECT_TRUE(std::isinf(d));
      else
        EXPECT_NEAR(d, best, 1e-4) << "class " << c << " at (" << x << ", " << y << ")";
    }
  }
  EXPECT_TRUE(std::isinf(m.distanceToClass(5.0, 5.0, 0)));  // outside
}

TEST(CTerrainClassGridMap, ClassLikelihoodValues)
{
  auto m = tileMap();
  m.classOptions.variant = ClassVariant::Argmax;
  m.classOptions.rho_c = 0;  // values without the floor
  m.classOptions.outside_likelihood = 1e-3;
  const double sc = 0.05, peak = kInvSqrt2Pi / sc;
  const mrpt::poses::CPose3D id;
  // detected a, foot on a: the constant
  EXPECT_NEAR(m.terrainClassLogLikelihood(*oneFoot({0.9f, 0.1f, 0.f}, 0.5f, 0.5f), id),
              std::log(peak), 1e-9);
  // detected b, foot on a 10 cm (5 cells) from the first b column: N(0.10; 0, sigma_c)
  const double d = 0.10;
  EXPECT_NEAR(m.terrainClassLogLikelihood(*oneFoot({0.2f, 0.7f, 0.1f}, 0.9f, 0.5f), id),
              std::log(peak) - 0.5 * (d / sc) * (d / sc), 1e-6);
  // the robot pose moves the foot: at x + 0.4 the same foot stands on b
  EXPECT_NEAR(m.terrainClassLogLikelihood(*oneFoot({0.2f, 0.7f, 0.1f}, 0.9f, 0.5f),
                                          mrpt::poses::CPose3D(0.4, 0, 0, 0, 0, 0)),
              std::log(peak), 1e-9);
  // soft: sum over classes of p(c) L_c
  m.classOptions.variant = ClassVariant::Soft;
  const double la = peak, lb = peak * std::exp(-0.5 * 4.0),
               lc = peak * std::exp(-0.5 * std::pow(std::hypot(0.6, 0.0) / sc, 2));
  EXPECT_NEAR(m.terrainClassLogLikelihood(*oneFoot({0.2f, 0.7f, 0.1f}, 0.9f, 0.5f), id),
              std::log(0.2 * la + 0.7 * lb + 0.1 * lc), 1e-6);
  // outside the grid
  EXPECT_NEAR(m.terrainClassLogLikelihood(*oneFoot({1.f, 0.f, 0.f}, 5.f, 5.f), id), std::log(1e-3),
              1e-12);
  // floor
  m.classOptions.variant = ClassVariant::Argmax;
  m.classOptions.rho_c = 0.5;
  EXPECT_NEAR(m.terrainClassLogLikelihood(*oneFoot({0.f, 0.f, 1.f}, 0.1f, 0.1f), id), std::log(0.5),
              1e-12);
  // HL-G ignores the class; HL-C ignores the heights
  m.classOptions.mode = HapticMode::Geometry;
  EXPECT_EQ(m.terrainClassLogLikelihood(*oneFoot({0.f, 0.f, 1.f}, 0.1f, 0.1f), id), 0.0);
  EXPECT_TRUE(m.providesGeometry());
  m.classOptions.mode = HapticMode::Class;
  EXPECT_FALSE(m.providesGeometry());
  hmcl::obs::CObservationFootContacts fc;
  fc.feet[0].contact = true;
  fc.feet[0].position = {0.5f, 0.5f, 3.0f};
  EXPECT_EQ(m.computeObservationLikelihood(fc, id), 0.0);
}

TEST(CTerrainClassGridMap, ClassesAreMatchedByName)
{
  auto m = tileMap();
  m.classOptions.variant = ClassVariant::Argmax;
  m.classOptions.rho_c = 0;
  // the observation lists the classes in another order
  auto o = CObservationTerrainClass::Create();
  o->classNames = {"c", "b", "a"};
  o->probabilities[2] = {0.1f, 0.1f, 0.8f};  // "a"
  o->footPositions[2] = {0.5f, 0.5f, 0.0f};
  EXPECT_NEAR(m.terrainClassLogLikelihood(*o, mrpt::poses::CPose3D()), std::log(kInvSqrt2Pi / 0.05),
              1e-9);
}

TEST(CTerrainClassGridMap, IniRoundTripThroughPngs)
{
  const auto dir = tmpDir();
  auto m = tileMap();
  for (std::size_t iy = 0; iy < m.sizeY(); ++iy)
    for (std::size_t ix = 0; ix < m.sizeX(); ++ix) m.cell(ix, iy) = ix > 60 ? 0.2f : 0.0f;
  m.likelihoodOptions.foot_radius = 0;
  m.saveWithIni(dir, "cm");
  hmcl::maps::registerAllClasses();
  mrpt::config::CConfigFile ini(dir + "/cm.ini");
  auto maps = hmcl::maps::load_maps(ini, "MAPS");
  auto l = maps->mapByClass<CTerrainClassGridMap>();
  ASSERT_TRUE(l);
  ASSERT_EQ(l->classes(), m.classes());
  for (std::size_t iy = 0; iy < m.sizeY(); ++iy)
    for (std::size_t ix = 0; ix < m.sizeX(); ++ix)
    {
      ASSERT_EQ(l->classCell(ix, iy), m.classCell(ix, iy));
      ASSERT_NEAR(l->cell(ix, iy), m.cell(ix, iy), 1e-4);
    }
  EXPECT_EQ(l->classOptions.mode, HapticMode::GeometryClass);
}

TEST(CTerrainClassGridMap, UnnamedColourIsAClearError)
{
  const auto dir = tmpDir();
  auto m = tileMap();
  m.saveWithIni(dir, "cm");
  // paint one pixel a colour the ini does not name
  cv::Mat img = cv::imread(dir + "/cm_classes.png", cv::IMREAD_COLOR);
  img.at<cv::Vec3b>(3, 7) = cv::Vec3b(1, 2, 3);
  cv::imwrite(dir + "/cm_classes.png", img);
  mrpt::config::CConfigFile ini(dir + "/cm.ini");
  try
  {
    hmcl::maps::load_maps(ini, "MAPS");
    FAIL() << "no error";
  }
  catch (const std::exception& e)
  {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cm_classes.png"), std::string::npos) << msg;
    EXPECT_NE(msg.find("column 7, row 3"), std::string::npos) << msg;
    EXPECT_NE(msg.find("030201"), std::string::npos) << msg;
  }
}

TEST(CTerrainClassGridMap, BadIniValuesAreNamed)
{
  const auto dir = tmpDir();
  tileMap().saveWithIni(dir, "cm");
  auto expectError = [&](const std::string& from, const std::string& to, const std::string& what)
  {
    std::ifstream in(dir + "/cm.ini");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto pos = text.find(from);
    ASSERT_NE(pos, std::string::npos) << from;
    text.replace(pos, from.size(), to);
    std::ofstream(dir + "/bad.ini") << text;
    mrpt::config::CConfigFile ini(dir + "/bad.ini");
    try
    {
      hmcl::maps::load_maps(ini, "MAPS");
      FAIL() << "no error for " << to;
    }
    catch (const std::exception& e)
    {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expectError("mode    = HL-GC", "mode    = HL-X", "'mode' must be HL-G, HL-GC or HL-C");
  expectError("variant = soft", "variant = best", "'variant' must be argmax or soft");
  expectError("classes       = a b c", "classes       = a b", "2 classes");
  expectError("class_file    = cm_classes.png", "class_file    = nope.png", "nope.png");
}

TEST(CTerrainClassGridMap, SerializationRoundTrip)
{
  auto m = tileMap();
  m.classOptions.variant = ClassVariant::Argmax;
  mrpt::io::CMemoryStream buf;
  auto a = mrpt::serialization::archiveFrom(buf);
  a << m;
  buf.Seek(0);
  CTerrainClassGridMap r;
  a >> r;
  EXPECT_EQ(r.classes(), m.classes());
  EXPECT_EQ(r.classOptions.variant, ClassVariant::Argmax);
  EXPECT_NEAR(r.distanceToClass(1.5, 0.3, 2), m.distanceToClass(1.5, 0.3, 2), 1e-9);
  EXPECT_EQ(r.classAt(1.5, 0.5), 2);
}

TEST(IBatchLikelihood, BatchAndPerPoseGiveTheSameLogLikelihoods)
{
  // class map with heights and an unclassified patch, 6-DoF poses spread over the map or
  // clustered (the batch class path then reads most cells from its memo), both observation
  // types, every mode/variant (each prepared estimate must not reuse the last one's memo)
  auto m = tileMap();
  for (std::size_t iy = 0; iy < m.sizeY(); ++iy)
    for (std::size_t ix = 0; ix < m.sizeX(); ++ix)
      m.cell(ix, iy) = float(0.05 * std::sin(0.2 * double(ix)) + 0.02 * double(iy) * 0.02);
  {
    std::vector<uint8_t> cls(m.sizeX() * m.sizeY());
    for (std::size_t iy = 0; iy < m.sizeY(); ++iy)
      for (std::size_t ix = 0; ix < m.sizeX(); ++ix) cls[iy * m.sizeX() + ix] = m.classCell(ix, iy);
    // unclassified where the clustered poses' foot 0 lands, class "c" near foot 3's cells
    for (std::size_t iy = 30; iy < 40; ++iy)
      for (std::size_t ix = 90; ix < 100; ++ix)
        cls[iy * m.sizeX() + ix] = CTerrainClassGridMap::kNoClass;
    for (std::size_t iy = 16; iy < 19; ++iy)
      for (std::size_t ix = 68; ix < 71; ++ix) cls[iy * m.sizeX() + ix] = 2;
    m.setClassLayer(cls);
  }
  for (const double spread : {1.0, 0.03})
  {
    hmcl::obs::CObservationFootContacts fc;
    const float sx[4] = {1, 1, -1, -1}, sy[4] = {1, -1, 1, -1};
    for (int f = 0; f < 4; ++f)
    {
      fc.feet[f].position = {0.3f * sx[f], 0.2f * sy[f], -0.45f};
      fc.feet[f].contact = f != 2;
    }
    auto tc = oneFoot({0.1f, 0.6f, 0.3f}, 0.3f, 0.2f);
    tc->footPositions[0].z = -0.45f;
    tc->probabilities[3] = {0.5f, 0.2f, 0.1f};  // sums to 0.8: the floor term w0 > 0
    tc->footPositions[3] = {-0.3f, -0.2f, -0.45f};
    mrpt::random::CRandomGenerator rng(11);
    const std::size_t n = 200;
    std::vector<double> x(n), y(n), z(n);
    std::vector<std::vector<double>> q(4, std::vector<double>(n));  // quaternions w x y z
    std::vector<mrpt::poses::CPose3D> poses;
    for (std::size_t i = 0; i < n; ++i)
    {
      const mrpt::poses::CPose3D p(
          spread == 1.0 ? rng.drawUniform(-0.2, 2.2) : 1.6 + rng.drawUniform(-spread, spread),
          spread == 1.0 ? rng.drawUniform(-0.2, 1.2) : 0.5 + rng.drawUniform(-spread, spread),
          rng.drawUniform(0.4, 0.5),
          spread == 1.0 ? rng.drawUniform(-3.1, 3.1) : rng.drawUniform(-spread, spread),
          rng.drawUniform(-0.1, 0.1), rng.drawUniform(-0.1, 0.1));
      poses.push_back(p);
      x[i] = p.x(), y[i] = p.y(), z[i] = p.z();
      mrpt::math::CQuaternionDouble qi;
      p.getAsQuaternion(qi);
      q[0][i] = qi.r(), q[1][i] = qi.x(), q[2][i] = qi.y(), q[3][i] = qi.z();
    }
    hmcl::maps::TPoseBatch batch;
    batch.n = n, batch.x = x.data(), batch.y = y.data(), batch.z = z.data();
    batch.qw = q[0].data(), batch.qx = q[1].data(), batch.qy = q[2].data(), batch.qz = q[3].data();
    for (auto mode : {HapticMode::Geometry, HapticMode::GeometryClass, HapticMode::Class})
      for (auto variant : {ClassVariant::Argmax, ClassVariant::Soft})
      {
        m.classOptions.mode = mode;
        m.classOptions.variant = variant;
        for (const mrpt::obs::CObservation* o :
             {static_cast<const mrpt::obs::CObservation*>(&fc),
              static_cast<const mrpt::obs::CObservation*>(tc.get())})
        {
          std::vector<double> out(n, 1.5);  // adds to what is there
          ASSERT_TRUE(m.addLogLikelihoodBatch(*o, batch, out.data()));
          for (std::size_t i = 0; i < n; ++i)
            // the batch path reads the class likelihood from a float table: 1e-7 relative
            ASSERT_NEAR(out[i] - 1.5, m.computeObservationLikelihood(*o, poses[i]), 1e-6)
                << "pose " << i << ", mode " << int(mode) << ", variant " << int(variant);
        }
      }
    // the plain elevation map too, and an observation it does not weigh
    const CElevationGridMap& e = m;
    std::vector<double> out(n, 0.0);
    const auto eb = e.CElevationGridMap::prepareBatch(fc);
    ASSERT_TRUE(eb);
    eb->addLogLikelihood(batch, out.data());
    for (std::size_t i = 0; i < n; ++i)
      ASSERT_NEAR(out[i], e.footContactsLogLikelihood(fc, poses[i]), 1e-9);
    mrpt::obs::CObservationRobotPose other;
    EXPECT_FALSE(m.addLogLikelihoodBatch(other, batch, out.data()));
  }
}
