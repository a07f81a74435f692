// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <hmcl/maps/CContactPointCloudMap.h>
#include <hmcl/maps/load_maps.h>
#include <hmcl/maps/registration.h>
#include <mrpt/config/CConfigFileMemory.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/filesystem.h>

#include <cmath>
#include <fstream>

using hmcl::maps::CContactPointCloudMap;
using hmcl::maps::NearestPointStructure;

namespace
{
mrpt::maps::CSimplePointsMap randomCloud(std::size_t n, uint32_t seed)
{
  mrpt::random::CRandomGenerator g(seed);
  mrpt::maps::CSimplePointsMap m;
  for (std::size_t i = 0; i < n; ++i)
    m.insertPoint(float(g.drawUniform(-1.0, 1.0)), float(g.drawUniform(-1.0, 1.0)),
                  float(g.drawUniform(0.0, 1.0)));
  return m;
}

double bruteForce(const mrpt::maps::CSimplePointsMap& m, double x, double y, double z)
{
  double best = 1e18;
  for (std::size_t i = 0; i < m.size(); ++i)
  {
    float px, py, pz;
    m.getPoint(i, px, py, pz);
    best = std::min(best, std::pow(px - x, 2) + std::pow(py - y, 2) + std::pow(pz - z, 2));
  }
  return std::sqrt(best);
}

std::string tmpFile(const std::string& name, const std::string& content)
{
  const std::string f = mrpt::system::getTempFileName() + "_" + name;
  std::ofstream(f) << content;
  return f;
}
}  // namespace

TEST(CContactPointCloudMap, KdTreeMatchesBruteForce)
{
  const auto cloud = randomCloud(2000, 1);
  CContactPointCloudMap m;
  m.setPoints(cloud, NearestPointStructure::KdTree);
  mrpt::random::CRandomGenerator g(2);
  for (int q = 0; q < 200; ++q)
  {
    const double x = g.drawUniform(-1.2, 1.2), y = g.drawUniform(-1.2, 1.2),
                 z = g.drawUniform(-0.2, 1.2);
    EXPECT_NEAR(m.nearestDistance(x, y, z), bruteForce(cloud, x, y, z), 1e-5);
  }
}

TEST(CContactPointCloudMap, DistanceFieldMatchesBruteForceToTheVoxel)
{
  const auto cloud = randomCloud(2000, 3);
  CContactPointCloudMap m;
  const double res = 0.02;
  m.setPoints(cloud, NearestPointStructure::DistanceField, res, 0.2);
  mrpt::random::CRandomGenerator g(4);
  for (int q = 0; q < 200; ++q)
  {
    const double x = g.drawUniform(-1.0, 1.0), y = g.drawUniform(-1.0, 1.0),
                 z = g.drawUniform(0.0, 1.0);
    const double truth = bruteForce(cloud, x, y, z);
    // voxel centres on both ends: at most one voxel diagonal off
    EXPECT_NEAR(m.nearestDistance(x, y, z), std::min(truth, 0.2), res * std::sqrt(3.0) + 1e-6);
  }
}

TEST(CContactPointCloudMap, LikelihoodOfProbeContacts)
{
  mrpt::maps::CSimplePointsMap wall;  // the plane x = 1
  for (int i = -50; i <= 50; ++i)
    for (int j = 0; j <= 50; ++j) wall.insertPoint(1.0f, 0.01f * i, 0.01f * j);
  CContactPointCloudMap m;
  m.setPoints(wall);
  hmcl::obs::CObservationFootContacts o;
  o.feet[1].contact = o.feet[1].probe = true;  // RF probes 1 cm short of the wall
  o.feet[1].position = {0.99f, 0.0f, 0.25f};
  o.feet[0].contact = true;  // a standing foot: not weighed here
  o.feet[0].position = {0.0f, 0.0f, 0.0f};
  const auto& lo = m.likelihoodOptions;
  EXPECT_NEAR(m.computeObservationLikelihood(o, mrpt::poses::CPose3D()),
              std::log(lo.contactLikelihood(0.01)), 1e-4);
  EXPECT_NEAR(lo.contactLikelihood(0.01), 24.197072, 1e-5);
  EXPECT_NEAR(lo.contactLikelihood(0.2), lo.rho, 1e-12);
}

TEST(CContactPointCloudMap, LoadsPlyAndTextFromIni)
{
  const auto ply = tmpFile("c.ply",
                           "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty "
                           "float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n");
  mrpt::config::CConfigFileMemory ini(
      "[MAPS]\ncontactPointCloudMap_count=1\n"
      "[MAPS_contactPointCloudMap_00_creationOpts]\nfile=" +
      ply + "\n");
  auto mm = hmcl::maps::load_maps(ini);
  auto m = mm->mapByClass<CContactPointCloudMap>();
  ASSERT_TRUE(m);
  EXPECT_EQ(m->points().size(), 3u);
  EXPECT_NEAR(m->nearestDistance(1, 1, 0), 1.0, 1e-6);
  const auto txt = tmpFile("c.txt", "0 0 0\n0 0 2\n");
  CContactPointCloudMap t;
  t.loadFromFile(txt, NearestPointStructure::KdTree, 0.01, 0.5);
  EXPECT_EQ(t.points().size(), 2u);
}

TEST(CContactPointCloudMap, BadFilesAreNamed)
{
  CContactPointCloudMap m;
  const auto bad = tmpFile(
      "bad.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n");
  const auto empty = tmpFile("empty.txt", "");
  for (const auto& f : {bad, empty, std::string("/nonexistent/cloud.ply")})
  {
    try
    {
      m.loadFromFile(f, NearestPointStructure::KdTree, 0.01, 0.5);
      FAIL() << f;
    }
    catch (const std::exception& e)
    {
      EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(m.setPoints(mrpt::maps::CSimplePointsMap()), std::runtime_error);
}

TEST(CContactPointCloudMap, SerializationRoundTrip)
{
  hmcl::maps::registerAllClasses();
  CContactPointCloudMap m;
  m.setPoints(randomCloud(100, 5));
  mrpt::io::CMemoryStream buf;
  auto arch = mrpt::serialization::archiveFrom(buf);
  arch << m;
  buf.Seek(0);
  auto b = std::dynamic_pointer_cast<CContactPointCloudMap>(arch.ReadObject());
  ASSERT_TRUE(b);
  EXPECT_EQ(b->points().size(), 100u);
  EXPECT_NEAR(b->nearestDistance(0.1, 0.2, 0.3), m.nearestDistance(0.1, 0.2, 0.3), 1e-9);
}
