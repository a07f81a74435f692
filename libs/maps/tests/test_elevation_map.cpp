// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <hmcl/maps/CElevationGridMap.h>
#include <hmcl/maps/load_maps.h>
#include <hmcl/maps/registration.h>
#include <mrpt/config/CConfigFile.h>
#include <mrpt/config/CConfigFileMemory.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/obs/CObservationRobotPose.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/filesystem.h>

#include <cmath>
#include <fstream>

using hmcl::maps::CElevationGridMap;
using hmcl::obs::CObservationFootContacts;

namespace
{
/** z = 0.1 x + 0.2 y on a 1 cm grid over [0, 1] x [0, 1]. */
CElevationGridMap planeMap()
{
  CElevationGridMap m(0.0, 0.0, 0.01, 101, 101);
  for (std::size_t iy = 0; iy < 101; ++iy)
    for (std::size_t ix = 0; ix < 101; ++ix)
      m.cell(ix, iy) = float(0.1 * 0.01 * ix + 0.2 * 0.01 * iy);
  return m;
}

std::string tmpDir()
{
  const std::string d = mrpt::system::getTempFileName() + "_maps";
  mrpt::system::createDirectory(d);
  return d;
}
}  // namespace

TEST(CElevationGridMap, BilinearLookupIsExactOnAPlane)
{
  const auto m = planeMap();
  double z;
  ASSERT_TRUE(m.height(0.333, 0.777, z));
  EXPECT_NEAR(z, 0.1 * 0.333 + 0.2 * 0.777, 1e-6);
  ASSERT_TRUE(m.height(1.0, 1.0, z));
  EXPECT_NEAR(z, 0.3, 1e-6);
  EXPECT_FALSE(m.height(-0.001, 0.5, z));
  EXPECT_FALSE(m.height(0.5, 1.001, z));
}

TEST(CElevationGridMap, BilinearMidCell)
{
  CElevationGridMap m(0.0, 0.0, 1.0, 2, 2);
  m.cell(0, 0) = 0;
  m.cell(1, 0) = 1;
  m.cell(0, 1) = 2;
  m.cell(1, 1) = 4;
  double z;
  ASSERT_TRUE(m.height(0.5, 0.5, z));
  EXPECT_NEAR(z, (0 + 1 + 2 + 4) / 4.0, 1e-12);
  ASSERT_TRUE(m.height(0.25, 0.0, z));
  EXPECT_NEAR(z, 0.25, 1e-12);
}

TEST(CElevationGridMap, FootLikelihoodAgainstHandComputedValues)
{
  hmcl::maps::TElevationLikelihoodOptions o;             // sigma 1 cm, rho = N(3 sigma)
  EXPECT_NEAR(o.footLikelihood(0.0), 39.894228, 1e-5);   // 1/(0.01 sqrt(2 pi))
  EXPECT_NEAR(o.footLikelihood(0.01), 24.197072, 1e-5);  // peak * exp(-1/2)
  EXPECT_NEAR(o.footLikelihood(-0.02), 5.399097, 1e-5);  // peak * exp(-2)
  EXPECT_NEAR(o.footLikelihood(0.05), o.rho, 1e-12);     // the floor (max, not min)
  EXPECT_GT(o.footLikelihood(0.029), o.rho);
}

TEST(CElevationGridMap, ContactsLogLikelihoodSumsSelectedFeet)
{
  auto m = planeMap();
  CObservationFootContacts obs;
  // Robot at (0.5, 0.5, 0.5); feet 0.5 m below, one outside the map, one not in contact.
  const double dx[4] = {0.1, 0.1, -0.1, 0.7};
  for (int f = 0; f < 4; ++f)
  {
    obs.feet[f].position = {float(dx[f]), 0.0f, -0.5f};
    obs.feet[f].contact = f != 1;
  }
  const mrpt::poses::CPose3D pose(0.5, 0.5, 0.5 + 0.1 * 0.5 + 0.2 * 0.5, 0, 0, 0);
  const auto& lo = m.likelihoodOptions;
  // foot 0 at x=0.6: residual 0.15 - 0.16 = -0.01; foot 2 at x=0.4: +0.01; foot 3 outside.
  const double expected = std::log(lo.footLikelihood(-0.01)) + std::log(lo.footLikelihood(0.01)) +
                          std::log(lo.outside_likelihood);
  EXPECT_NEAR(m.footContactsLogLikelihood(obs, pose), expected, 1e-4);
  EXPECT_NEAR(m.computeObservationLikelihood(obs, pose), expected, 1e-4);
}

TEST(CElevationGridMap, OtherObservationTypesContributeNothing)
{
  auto m = planeMap();
  mrpt::obs::CObservationRobotPose rp;
  EXPECT_DOUBLE_EQ(m.computeObservationLikelihood(rp, mrpt::poses::CPose3D()), 0.0);
  EXPECT_FALSE(m.canComputeObservationLikelihood(rp));
}

TEST(CElevationGridMap, PngRoundTripKeepsHeightsToPngResolution)
{
  auto m = planeMap();
  m.likelihoodOptions.foot_radius = 0;  // raw cells: no sole smoothing at load
  const auto dir = tmpDir();
  m.saveWithIni(dir, "plane");
  mrpt::config::CConfigFile ini(dir + "/plane.ini");
  auto mm = hmcl::maps::load_maps(ini);
  auto back = mm->mapByClass<CElevationGridMap>();
  ASSERT_TRUE(back);
  ASSERT_EQ(back->sizeX(), 101u);
  ASSERT_EQ(back->sizeY(), 101u);
  for (std::size_t i = 0; i < m.data().size(); ++i) EXPECT_NEAR(back->data()[i], m.data()[i], 1e-4);
}

TEST(CElevationGridMap, SerializationRoundTrip)
{
  hmcl::maps::registerAllClasses();
  auto m = planeMap();
  m.likelihoodOptions.sigma_z = 0.02;
  mrpt::io::CMemoryStream buf;
  auto arch = mrpt::serialization::archiveFrom(buf);
  arch << m;
  buf.Seek(0);
  auto b = std::dynamic_pointer_cast<CElevationGridMap>(arch.ReadObject());
  ASSERT_TRUE(b);
  EXPECT_EQ(b->data(), m.data());
  EXPECT_DOUBLE_EQ(b->likelihoodOptions.sigma_z, 0.02);
}

TEST(CElevationGridMap, MissingMapFileIsNamed)
{
  mrpt::config::CConfigFileMemory ini(
      "[MAPS]\nelevationGridMap_count=1\n[MAPS_elevationGridMap_00_creationOpts]\n"
      "file=/nonexistent/heights.png\n");
  try
  {
    hmcl::maps::load_maps(ini);
    FAIL();
  }
  catch (const std::exception& e)
  {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/heights.png"), std::string::npos)
        << e.what();
  }
}

TEST(CElevationGridMap, MisspeltKeysAreErrors)
{
  mrpt::config::CConfigFileMemory ini1("[MAPS]\nelevatonGridMap_count=1\n");
  EXPECT_THROW(hmcl::maps::load_maps(ini1), std::runtime_error);
  mrpt::config::CConfigFileMemory ini2(
      "[MAPS]\nelevationGridMap_count=1\n[MAPS_elevationGridMap_00_creationOpts]\n"
      "file=x.png\n[MAPS_elevationGridMap_00_likelihoodOpts]\nsigmaz=0.01\n");
  try
  {
    hmcl::maps::load_maps(ini2);
    FAIL();
  }
  catch (const std::exception& e)
  {
    EXPECT_NE(std::string(e.what()).find("'sigmaz'"), std::string::npos) << e.what();
  }
}

TEST(CElevationGridMap, DiscSmoothingAveragesNoise)
{
  CElevationGridMap m(0.0, 0.0, 0.01, 50, 50);
  for (std::size_t i = 0; i < 50; ++i)
    for (std::size_t j = 0; j < 50; ++j) m.cell(i, j) = ((i + j) % 2) ? 0.003f : -0.003f;
  m.smoothDisc(0.03);
  EXPECT_LT(std::abs(m.cell(25, 25)), 0.001);
}
