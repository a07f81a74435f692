// SPDX-License-Identifier: BSD-3-Clause
// Maps from point clouds (haptic-mapgen's core): hand-made clouds with hand-computed cells.
#include <gtest/gtest.h>
#include <hmcl/maps/CElevationGridMap.h>
#include <hmcl/maps/mapgen.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/filesystem.h>

#include <cmath>
#include <fstream>

using hmcl::maps::CElevationGridMap;
using hmcl::maps::TElevationFromCloudOptions;
using mrpt::maps::CSimplePointsMap;

namespace
{
/** 3 x 3 points per cell of 10 cm on [0, 1] x [0, 1] (cell centres on multiples of 0.1),
 *  height h(x, y). */
template <class F>
CSimplePointsMap grid(F h, double res = 0.1)
{
  CSimplePointsMap c;
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 10; ++j)
      for (int a = -1; a <= 1; ++a)
        for (int b = -1; b <= 1; ++b)
        {
          const double x = i * res + a * res / 4, y = j * res + b * res / 4;
          c.insertPointFast(float(x), float(y), float(h(x, y)));
        }
  return c;
}

TElevationFromCloudOptions opts()
{
  TElevationFromCloudOptions o;
  o.resolution = 0.1;
  return o;
}

std::string tmpFile(const std::string& name, const std::string& text)
{
  const std::string d = mrpt::system::getTempFileName() + "_mapgen";
  mrpt::system::createDirectory(d);
  std::ofstream(d + "/" + name) << text;
  return d + "/" + name;
}
}  // namespace

TEST(Mapgen, PlaneCellsAreTheirPointsMedian)
{
  // z = 0.1 x + 0.2 y: the 9 points of a cell are symmetric about its centre, so their
  // median is the plane at the centre
  const auto m = hmcl::maps::elevationFromCloud(
      grid([](double x, double y) { return 0.1 * x + 0.2 * y; }), opts());
  ASSERT_EQ(m.sizeX(), 11u);
  ASSERT_EQ(m.sizeY(), 11u);
  EXPECT_NEAR(m.xMin(), 0.0, 1e-9);
  for (std::size_t iy = 0; iy < 11; ++iy)
    for (std::size_t ix = 0; ix < 11; ++ix)
      EXPECT_NEAR(m.cell(ix, iy), 0.1 * 0.1 * double(ix) + 0.2 * 0.1 * double(iy), 1e-6);
  EXPECT_EQ(m.unknownCells(), 0u);
}

TEST(Mapgen, StepKeepsItsEdgeAndAnOutlierIsRejected)
{
  // a 20 cm step at x = 0.5 (between the cells of x = 0.4 and 0.5); one point of cell
  // (2, 2) is 30 cm off
  auto c = grid([](double x, double) { return x >= 0.45 ? 0.2 : 0.0; });
  c.insertPointFast(0.2f, 0.2f, 0.3f);
  hmcl::maps::TMapgenStats st;
  const auto m = hmcl::maps::elevationFromCloud(c, opts(), &st);
  for (std::size_t iy = 0; iy < 11; ++iy)
  {
    EXPECT_NEAR(m.cell(4, iy), 0.0, 1e-6) << iy;
    EXPECT_NEAR(m.cell(5, iy), 0.2, 1e-6) << iy;
  }
  EXPECT_NEAR(m.cell(2, 2), 0.0, 1e-6);
  // 30 cm above its cell's 9 points: a layer of one point (an isolated return)
  EXPECT_EQ(st.overhang_cells, 0u);
}

TEST(Mapgen, OverhangGivesTheGroundBeneath)
{
  // a pipe 0.5 m above the floor over x in [0.3, 0.5], seen more densely than the floor
  auto c = grid([](double, double) { return 0.05; });
  for (int i = 0; i < 200; ++i)
    c.insertPointFast(float(0.3 + 0.001 * i), float(0.5 + 0.0002 * i), 0.55f);
  hmcl::maps::TMapgenStats st;
  const auto m = hmcl::maps::elevationFromCloud(c, opts(), &st);
  for (std::size_t ix = 3; ix <= 5; ++ix) EXPECT_NEAR(m.cell(ix, 5), 0.05, 1e-6) << ix;
  EXPECT_GE(st.overhang_cells, 3u);
}

TEST(Mapgen, SmallHoleFilledLargeHoleUnknownAndWeighedAsOutside)
{
  // a plane z = 0.1 x with no points in cell (7, 3) (small hole) and in x, y in
  // [0.1, 0.4] x [0.6, 0.9] (4 x 4 cells: wider than max_hole 0.2 m)
  CSimplePointsMap c;
  const auto full = grid([](double x, double) { return 0.1 * x; });
  for (std::size_t i = 0; i < full.size(); ++i)
  {
    float x, y, z;
    full.getPoint(i, x, y, z);
    const long ix = std::lround(x / 0.1), iy = std::lround(y / 0.1);
    if (ix == 7 && iy == 3) continue;
    if (ix >= 1 && ix <= 4 && iy >= 6 && iy <= 9) continue;
    c.insertPointFast(x, y, z);
  }
  auto o = opts();
  o.max_hole = 0.2;
  hmcl::maps::TMapgenStats st;
  auto m = hmcl::maps::elevationFromCloud(c, o, &st);
  // the 4 x 4 hole fills along its rim (one cell: max_hole / 2), its 2 x 2 inside stays
  EXPECT_EQ(st.filled, 1u + 12u);
  EXPECT_EQ(st.unknown, 4u);
  EXPECT_NEAR(m.cell(7, 3), 0.06, 1e-6);  // the lowest cell of its rim
  EXPECT_TRUE(CElevationGridMap::isUnknown(m.cell(2, 7)));
  double h = 0;
  EXPECT_TRUE(m.height(0.72, 0.31, h));
  EXPECT_FALSE(m.height(0.25, 0.75, h));  // in the unknown hole
  // a foot in the hole weighs as outside the map, in the per-pose and the batch path
  hmcl::obs::CObservationFootContacts fc;
  fc.feet[0].contact = true;
  fc.feet[0].position = {0.25, 0.75, 0.0};
  m.likelihoodOptions.foot_radius = 0;
  const double lOut = std::log(m.likelihoodOptions.outside_likelihood);
  EXPECT_NEAR(m.footContactsLogLikelihood(fc, mrpt::poses::CPose3D()), lOut, 1e-9);
  const auto batch = m.prepareBatch(fc);
  ASSERT_TRUE(batch);
  double x = 0, y = 0, z = 0, qw = 1, qx = 0, qy = 0, qz = 0, out = 0;
  hmcl::kernels::TPoseBatch b;
  b.n = 1, b.x = &x, b.y = &y, b.z = &z, b.qw = &qw, b.qx = &qx, b.qy = &qy, b.qz = &qz;
  batch->addLogLikelihood(b, &out);
  EXPECT_NEAR(out, lOut, 1e-6);
  // unknown cells survive the PNG round trip and the sole's smoothing
  const std::string d = mrpt::system::getTempFileName() + "_mapgen_png";
  mrpt::system::createDirectory(d);
  m.saveWithIni(d, "m");
  CElevationGridMap back;
  const auto p = m.saveToPNG(d + "/m.png");
  EXPECT_EQ(p.unknown_value, 0);
  back.loadFromPNG(d + "/m.png", 0.1, 0.0, 0.0, p);
  EXPECT_EQ(back.unknownCells(), 4u);
  EXPECT_NEAR(back.cell(9, 1), m.cell(9, 1), 1e-4);
  back.smoothDisc(0.1);
  EXPECT_EQ(back.unknownCells(), 4u);
  EXPECT_TRUE(std::isfinite(back.cell(1, 7)));  // beside the inside: known cells only
}

TEST(Mapgen, ShadowBehindARidgeIsFilledWithTheGroundNotTheRidge)
{
  // a 13 cm ridge at x = 0.3 and, behind it, a strip one cell wide and 7 long that the
  // scanner did not see: narrow enough to fill (its length does not matter), from below
  CSimplePointsMap c;
  const auto full = grid([](double x, double) { return std::abs(x - 0.3) < 0.05 ? 0.13 : 0.0; });
  for (std::size_t i = 0; i < full.size(); ++i)
  {
    float x, y, z;
    full.getPoint(i, x, y, z);
    if (std::lround(x / 0.1) == 4 && std::lround(y / 0.1) >= 2 && std::lround(y / 0.1) <= 8)
      continue;
    c.insertPointFast(x, y, z);
  }
  hmcl::maps::TMapgenStats st;
  const auto m = hmcl::maps::elevationFromCloud(c, opts(), &st);
  EXPECT_EQ(st.filled, 7u);
  EXPECT_EQ(st.unknown, 0u);
  for (std::size_t iy = 2; iy <= 8; ++iy) EXPECT_NEAR(m.cell(4, iy), 0.0, 1e-6) << iy;
}

TEST(Mapgen, VoxelDownsampleKeepsOneCentroidPerVoxel)
{
  CSimplePointsMap c;
  c.insertPointFast(0.001f, 0.001f, 0.001f);
  c.insertPointFast(0.003f, 0.005f, 0.007f);
  c.insertPointFast(0.5f, 0.5f, 0.5f);
  const auto v = hmcl::maps::voxelDownsample(c, 0.01);
  ASSERT_EQ(v.size(), 2u);
  float x, y, z;
  v.getPoint(0, x, y, z);
  EXPECT_NEAR(x, 0.002, 1e-6);
  EXPECT_NEAR(y, 0.003, 1e-6);
  EXPECT_NEAR(z, 0.004, 1e-6);
}

TEST(Mapgen, ClassesRasterizedAtCellCentres)
{
  const auto m = hmcl::maps::elevationFromCloud(grid([](double, double) { return 0.0; }), opts());
  const auto cls = hmcl::maps::rasterizeClasses(
      m, [](double x, double y) { return x < 0.45 ? 0 : (y < 0.45 ? 1 : -1); });
  EXPECT_EQ(cls[0 * 11 + 4], 0);
  EXPECT_EQ(cls[2 * 11 + 5], 1);
  EXPECT_EQ(cls[8 * 11 + 7], 255);
}

TEST(Mapgen, MalformedCloudFilesAreNamed)
{
  const auto expectError = [](const std::string& file, const std::string& part)
  {
    try
    {
      hmcl::maps::loadCloud(file);
      ADD_FAILURE() << file << " accepted";
    }
    catch (const std::exception& e)
    {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  expectError("/nonexistent/cloud.ply", "not found");
  expectError(tmpFile("bad.txt", "0 0 0\n1 2\n"), "bad.txt:2");
  expectError(tmpFile("nan.xyz", "0 0 0\n1 nan 2\n"), "nan.xyz:2");
  expectError(tmpFile("empty.txt", "# nothing\n"), "no points");
  expectError(tmpFile("bad.ply",
                      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                      "property float y\nproperty float z\nend_header\n0 0 0\n1 1\n"),
              "bad.ply");
  expectError(tmpFile("garbage.ply", "not a ply file at all\n"), "garbage.ply");
  expectError(tmpFile("cloud.las", "x"), "extension");
  // a binary PLY as MRPT writes it reads back
  CSimplePointsMap c;
  c.insertPointFast(1, 2, 3);
  c.insertPointFast(4, 5, 6);
  const std::string f = tmpFile("ok.ply", "");
  ASSERT_TRUE(c.saveToPlyFile(f, true));
  const auto back = hmcl::maps::loadCloud(f);
  ASSERT_EQ(back.size(), 2u);
  float x, y, z;
  back.getPoint(1, x, y, z);
  EXPECT_EQ(z, 6.0f);
  // ... and every truncation of it, and a byte more, is refused (MRPT's importer alone
  // crashes or reads short on some)
  std::ifstream in(f, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto body = bytes.find("end_header\n") + 11;
  for (std::size_t cut = 1; cut <= bytes.size() - body; ++cut)
    expectError(tmpFile("cut.ply", bytes.substr(0, bytes.size() - cut)), "cut.ply");
  expectError(tmpFile("long.ply", bytes + "x"), "1 bytes after");
  expectError(tmpFile("noz.ply",
                      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                      "property float y\nend_header\n0 0\n"),
              "no scalar property 'z'");
  expectError(tmpFile("fmt.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n"),
              "unknown format");
  // a serialized MRPT cloud (.bin) reads back; anything else with that extension is named
  const std::string bin = tmpFile("ok.bin", "");
  {
    mrpt::io::CFileGZOutputStream o(bin);
    mrpt::serialization::archiveFrom(o) << c;
  }
  EXPECT_EQ(hmcl::maps::loadCloud(bin).size(), 2u);
  expectError(tmpFile("junk.bin", "not a points map"), "not a serialized MRPT CSimplePointsMap");
}
