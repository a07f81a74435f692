// SPDX-License-Identifier: BSD-3-Clause
// The sparse tiled layout of the grid maps against the dense one.
#include <gtest/gtest.h>
#include <hmcl/maps/CTerrainClassGridMap.h>
#include <hmcl/maps/load_maps.h>
#include <mrpt/config/CConfigFile.h>
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/system/filesystem.h>

#include <cmath>
#include <fstream>
#include <limits>

using hmcl::maps::CElevationGridMap;
using hmcl::maps::ClassVariant;
using hmcl::maps::CTerrainClassGridMap;
using hmcl::maps::GridTiles;
using hmcl::maps::HapticMode;
using hmcl::obs::CObservationFootContacts;
using hmcl::obs::CObservationTerrainClass;

namespace
{
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/** 150 x 90 cells at 2 cm (partial tiles at the far edges): a bumpy slope with a 4 cm step,
 *  classes a | b with a disc of c and a strip of unclassified cells; a hole of unknown
 *  heights inside one tile, and a region of whole tiles never surveyed (no height, no
 *  class). */
CTerrainClassGridMap site()
{
  const std::size_t nx = 150, ny = 90;
  CTerrainClassGridMap m(-0.5, 0.2, 0.02, nx, ny, {"a", "b", "c"});
  std::vector<uint8_t> cls(nx * ny);
  for (std::size_t iy = 0; iy < ny; ++iy)
    for (std::size_t ix = 0; ix < nx; ++ix)
    {
      const double x = double(ix), y = double(iy);
      float z = float(0.002 * x + 0.03 * std::sin(0.3 * x) * std::cos(0.2 * y) + 0.3);
      if (ix > 100) z += 0.04f;
      uint8_t c = ix < 70 ? 0 : 1;
      if ((x - 110) * (x - 110) + (y - 60) * (y - 60) < 100) c = 2;
      if (iy >= 5 && iy < 8) c = CTerrainClassGridMap::kNoClass;
      if (ix >= 40 && ix < 45 && iy >= 20 && iy < 26) z = kNaN;  // a hole in a tile
      if (ix >= 16 && ix < 48 && iy >= 48 && iy < 80)            // tiles (1..2, 3..4): unsurveyed
        z = kNaN, c = CTerrainClassGridMap::kNoClass;
      m.cell(ix, iy) = z;
      cls[iy * nx + ix] = c;
    }
  m.setClassLayer(cls);
  return m;
}

struct Poses
{
  std::vector<mrpt::poses::CPose3D> p;
  std::vector<double> x, y, z, qw, qx, qy, qz;
  hmcl::maps::TPoseBatch batch() const
  {
    hmcl::maps::TPoseBatch b;
    b.n = p.size(), b.x = x.data(), b.y = y.data(), b.z = z.data();
    b.qw = qw.data(), b.qx = qx.data(), b.qy = qy.data(), b.qz = qz.data();
    return b;
  }
};

/** Poses over the map and beyond its edges, standing about 0.45 m above it. */
Poses randomPoses(std::size_t n, uint32_t seed)
{
  mrpt::random::CRandomGenerator rng(seed);
  Poses P;
  for (std::size_t i = 0; i < n; ++i)
  {
    const mrpt::poses::CPose3D p(rng.drawUniform(-0.8, 2.8), rng.drawUniform(-0.1, 2.2),
                                 rng.drawUniform(0.7, 0.9), rng.drawUniform(-3.1, 3.1),
                                 rng.drawUniform(-0.1, 0.1), rng.drawUniform(-0.1, 0.1));
    P.p.push_back(p);
    mrpt::math::CQuaternionDouble q;
    p.getAsQuaternion(q);
    P.x.push_back(p.x()), P.y.push_back(p.y()), P.z.push_back(p.z());
    P.qw.push_back(q.r()), P.qx.push_back(q.x()), P.qy.push_back(q.y()), P.qz.push_back(q.z());
  }
  return P;
}

CObservationFootContacts contacts()
{
  CObservationFootContacts fc;
  const float sx[4] = {1, 1, -1, -1}, sy[4] = {1, -1, 1, -1};
  for (int f = 0; f < 4; ++f)
  {
    fc.feet[f].position = {0.3f * sx[f], 0.2f * sy[f], -0.45f};
    fc.feet[f].contact = true;
  }
  return fc;
}

CObservationTerrainClass::Ptr classes()
{
  auto o = CObservationTerrainClass::Create();
  o->classNames = {"a", "b", "c"};
  o->probabilities[0] = {0.1f, 0.6f, 0.3f};
  o->footPositions[0] = {0.3f, 0.2f, -0.45f};
  o->probabilities[3] = {0.5f, 0.2f, 0.1f};  // sums to 0.8: a floor term
  o->footPositions[3] = {-0.3f, -0.2f, -0.45f};
  return o;
}

/** Both paths' log-likelihoods of `o` at the poses: per pose, then batch. */
std::pair<std::vector<double>, std::vector<double>> weigh(const CTerrainClassGridMap& m,
                                                          const mrpt::obs::CObservation& o,
                                                          const Poses& P)
{
  std::vector<double> perPose, batch(P.p.size(), 0.0);
  for (const auto& p : P.p) perPose.push_back(m.computeObservationLikelihood(o, p));
  EXPECT_TRUE(m.addLogLikelihoodBatch(o, P.batch(), batch.data()));
  return {perPose, batch};
}

mrpt::maps::CMultiMetricMap::Ptr loadIni(const std::string& file)
{
  mrpt::config::CConfigFile cfg(file);
  return hmcl::maps::load_maps(cfg);
}

std::string tmpDir()
{
  const std::string d = mrpt::system::getTempFileName() + "_tiled";
  mrpt::system::createDirectory(d);
  return d;
}
}  // namespace

TEST(GridTiles, StoresOnlySurveyedTilesAndKeepsEveryHeightExactly)
{
  const auto dense = site();
  auto tm = dense;
  tm.makeTiled();
  const auto& t = tm;
  ASSERT_TRUE(t.isTiled());
  EXPECT_TRUE(t.data().empty());
  const GridTiles& g = *t.tiles();
  // 10 x 6 tiles, 4 of them (the unsurveyed region) not stored
  EXPECT_EQ(g.ntx(), 10);
  EXPECT_EQ(g.nty(), 6);
  EXPECT_EQ(g.storedTiles(), 56u);
  EXPECT_FALSE(g.stored(1, 3));
  EXPECT_TRUE(g.stored(0, 3));
  EXPECT_EQ(t.unknownCells(), dense.unknownCells());
  const double q = double(g.scale());
  EXPECT_EQ(q, 1.0 / 8192);
  for (std::size_t iy = 0; iy < dense.sizeY(); ++iy)
    for (std::size_t ix = 0; ix < dense.sizeX(); ++ix)
    {
      const float a = dense.cell(ix, iy), b = t.cell(ix, iy);
      ASSERT_EQ(a != a, b != b) << ix << "," << iy;
      if (a == a)
      {
        ASSERT_NEAR(b, a, 0.5 * q + 1e-7) << ix << "," << iy;  // quantized to 2^-13 m
        ASSERT_EQ(double(b) / q, std::round(double(b) / q));   // exactly on the quantum
      }
      ASSERT_EQ(t.classCell(ix, iy), dense.classCell(ix, iy)) << ix << "," << iy;
    }
  // back to dense: the same heights, bit for bit
  auto dm = t;
  dm.makeDense();
  const auto& d = dm;
  for (std::size_t iy = 0; iy < d.sizeY(); ++iy)
    for (std::size_t ix = 0; ix < d.sizeX(); ++ix)
    {
      const float a = d.cell(ix, iy), b = t.cell(ix, iy);
      ASSERT_TRUE((a != a && b != b) || a == b);
    }
  // heights spanning more than 8 m in a tile take a coarser power of two
  CElevationGridMap cliff(0, 0, 0.02, 20, 20, 0.0f);
  cliff.cell(3, 3) = 20.0f;
  cliff.makeTiled();
  EXPECT_EQ(cliff.tiles()->scale(), 1.0f / 2048);
  EXPECT_EQ(static_cast<const CElevationGridMap&>(cliff).cell(3, 3), 20.0f);
  // cells of a tiled map are read-only
  EXPECT_THROW(cliff.cell(1, 1) = 1.0f, std::logic_error);
}

TEST(GridTiles, TiledAndDenseGiveIdenticalLikelihoodsOnTheSamePoses)
{
  // the dense map holds the tiled map's heights (makeDense): every likelihood path gives
  // the same values on both layouts, for every mode and variant; against the original
  // dense heights they differ by the quantization only
  const auto original = site();
  auto tiled = original;
  tiled.makeTiled();
  auto dense = tiled;
  dense.makeDense();
  ASSERT_FALSE(dense.isTiled());
  const auto P = randomPoses(600, 5);
  const auto fc = contacts();
  const auto tc = classes();
  for (auto mode : {HapticMode::Geometry, HapticMode::GeometryClass, HapticMode::Class})
    for (auto variant : {ClassVariant::Argmax, ClassVariant::Soft})
    {
      for (auto* m : {&tiled, &dense, const_cast<CTerrainClassGridMap*>(&original)})
        m->classOptions.mode = mode, m->classOptions.variant = variant;
      for (const mrpt::obs::CObservation* o :
           {static_cast<const mrpt::obs::CObservation*>(&fc),
            static_cast<const mrpt::obs::CObservation*>(tc.get())})
      {
        const auto [tp, tb] = weigh(tiled, *o, P);
        const auto [dp, db] = weigh(dense, *o, P);
        const auto [op, ob] = weigh(original, *o, P);
        for (std::size_t i = 0; i < P.p.size(); ++i)
        {
          ASSERT_EQ(tp[i], dp[i]) << "per pose, pose " << i << ", mode " << int(mode);
          // the vectorized kernels may fuse multiply-adds differently per layout: 1e-12
          ASSERT_NEAR(tb[i], db[i], 1e-12 * std::max(1.0, std::abs(db[i])))
              << "batch, pose " << i << ", mode " << int(mode);
          ASSERT_NEAR(tb[i], tp[i], 1e-6) << "batch vs per pose, pose " << i;
          // 0.06 mm of quantization, 4 feet, sigma 1 cm: |d log L| < 4 * 0.1 * 6e-5 / 1e-4
          ASSERT_NEAR(tp[i], op[i], 0.25) << "vs the original heights, pose " << i;
        }
      }
    }
  // the vertical update (the filter's z, roll, pitch) reads the same heights
  hmcl::kernels::TVerticalParams vp;
  for (const auto& f : fc.feet)
  {
    auto& p = vp.feet.p[vp.feet.n++];
    p[0] = f.position.x, p[1] = f.position.y, p[2] = f.position.z;
  }
  vp.sigma2 = 1e-4, vp.rho = 0.4432, vp.logRho = std::log(0.4432), vp.logOutside = vp.logRho;
  vp.Q[0] = 1e-5, vp.Q[1] = vp.Q[2] = 2e-6;
  std::vector<std::vector<double>> out;
  for (const auto* m : {&tiled, &dense})
  {
    vp.grid = m->kernelGrid();
    auto Q = P;
    const std::size_t n = Q.p.size();
    std::vector<std::vector<float>> Pk(6, std::vector<float>(n, 0.0f));
    for (int k : {0, 3, 5}) Pk[std::size_t(k)].assign(n, 1e-4f);
    float* const Pm[6] = {Pk[0].data(), Pk[1].data(), Pk[2].data(),
                          Pk[3].data(), Pk[4].data(), Pk[5].data()};
    std::vector<double> logw(n, 0.0);
    const hmcl::kernels::TPoseSoA s{Q.x.data(),  Q.y.data(),  Q.z.data(), Q.qw.data(),
                                    Q.qx.data(), Q.qy.data(), Q.qz.data()};
    hmcl::kernels::verticalUpdate(vp, n, s, Pm, logw.data());
    logw.insert(logw.end(), Q.z.begin(), Q.z.end());
    out.push_back(logw);
  }
  // in single precision, where fused multiply-adds move the last bits (a height 1 mm off
  // would move a log-weight by about 0.3)
  for (std::size_t i = 0; i < out[0].size(); ++i)
    ASSERT_NEAR(out[0][i], out[1][i], 1e-4 * std::max(1.0, std::abs(out[1][i]))) << i;
  // the dense window a filter's compact cloud works in holds the same heights, so the
  // same poses weigh the same in it (poses whose feet all fall inside the region)
  {
    const auto view = tiled.kernelGridOver(0.2, 1.4, 0.5, 1.6);
    ASSERT_EQ(view.grid.tiles, nullptr);
    ASSERT_TRUE(view.hold);
    const auto& g = view.grid;
    EXPECT_LE(g.xMin, 0.2 - 0.02);
    EXPECT_GE(g.xMin + double(g.nx - 1) * 0.02, 1.4 + 0.02);
    for (long iy = 0; iy < g.ny; ++iy)
      for (long ix = 0; ix < g.nx; ++ix)
      {
        const float a = g.z[iy * g.nx + ix];
        const float b = static_cast<const CElevationGridMap&>(tiled).cell(
            std::size_t(std::lround((g.xMin - tiled.xMin()) / 0.02) + ix),
            std::size_t(std::lround((g.yMin - tiled.yMin()) / 0.02) + iy));
        ASSERT_TRUE((a != a && b != b) || a == b) << ix << "," << iy;
      }
    // a region within the last one reuses it; one beyond the 16 MB cap gets the tiles
    EXPECT_EQ(tiled.kernelGridOver(0.3, 1.3, 0.6, 1.5).hold, view.hold);
    CElevationGridMap big(0, 0, 0.02, 3000, 3000);
    big.makeTiled();
    EXPECT_NE(big.kernelGridOver(0, 59, 0, 59).grid.tiles, nullptr);
  }
  // the class distances up to the floor radius (3 sigma_c), +inf beyond
  const double R = tiled.classOptions.floorRadius();
  EXPECT_NEAR(R, 0.15, 1e-4);
  for (std::size_t i = 0; i < P.p.size(); ++i)
    for (std::size_t c = 0; c < 3; ++c)
    {
      const double x = P.p[i].x(), y = P.p[i].y();
      if (dense.classAt(x, y) < 0) continue;
      const double dd = dense.distanceToClass(x, y, c), dt = tiled.distanceToClass(x, y, c);
      if (dd <= R)
        ASSERT_EQ(dt, dd);
      else
        ASSERT_EQ(dt, std::numeric_limits<double>::infinity());
    }
}

TEST(GridTiles, FewBytesPerSurveyedCell)
{
  CTerrainClassGridMap m(0, 0, 0.02, 320, 320, {"a", "b"});
  std::vector<uint8_t> cls(320 * 320);
  for (std::size_t i = 0; i < cls.size(); ++i) cls[i] = (i % 320) < 150 ? 0 : 1;
  m.setClassLayer(cls);
  CElevationGridMap e = m;
  e.makeTiled();
  m.makeTiled();
  const double cells = 320.0 * 320.0;
  EXPECT_LE(double(e.gridBytes()) / cells, 2.4);  // 2 bytes + the apron + tile records
  EXPECT_LE(double(m.gridBytes()) / cells, 4.4);  // + 2 bytes of palette entry
  EXPECT_LE(m.paletteSize(), 40u);                // a straight boundary: few neighbourhoods
}

TEST(GridTiles, HmapFilesRoundTripAndLoadThroughIni)
{
  const std::string dir = tmpDir();
  auto t = site();
  t.classOptions.sigma_c = 0.08;  // built for one floor radius, loaded for another
  t.classOptions.rho_c = 0.08864 * 0.05 / 0.08;
  t.makeTiled();
  t.saveToHmap(dir + "/site.hmap");
  {
    std::ofstream f(dir + "/maps.ini");
    f << "[MAPS]\nterrainClassGridMap_count = 1\n"
      << "[MAPS_terrainClassGridMap_00_creationOpts]\nfile = site.hmap\n"
      << "[MAPS_terrainClassGridMap_00_likelihoodOpts]\nfoot_radius = 0\n"
      << "[MAPS_terrainClassGridMap_00_classLikelihoodOpts]\nsigma_c = 0.05\n";
  }
  const auto maps = loadIni(dir + "/maps.ini");
  ASSERT_EQ(maps->maps.size(), 1u);
  const auto* l = dynamic_cast<const CTerrainClassGridMap*>(maps->maps[0].get());
  ASSERT_TRUE(l);
  EXPECT_TRUE(l->isTiled());
  EXPECT_EQ(l->classes(), t.classes());
  t.classOptions = l->classOptions;
  const auto P = randomPoses(300, 9);
  const auto tc = classes();
  const auto fc = contacts();
  for (const mrpt::obs::CObservation* o : {static_cast<const mrpt::obs::CObservation*>(tc.get()),
                                           static_cast<const mrpt::obs::CObservation*>(&fc)})
  {
    const auto [a, ab] = weigh(*l, *o, P);
    const auto [b, bb] = weigh(t, *o, P);
    EXPECT_EQ(a, b);
    EXPECT_EQ(ab, bb);
  }
  // asked dense, and smoothed over the foot sole: as the PNG map smoothed while dense,
  // to the quantum
  {
    std::ofstream f(dir + "/dense.ini");
    f << "[MAPS]\nterrainClassGridMap_count = 1\n"
      << "[MAPS_terrainClassGridMap_00_creationOpts]\nfile = site.hmap\nlayout = dense\n";
  }
  const auto md = loadIni(dir + "/dense.ini");
  const auto* d = dynamic_cast<const CTerrainClassGridMap*>(md->maps[0].get());
  ASSERT_TRUE(d && !d->isTiled());
  auto ref = t;
  ref.makeDense();
  ref.smoothDisc(0.031);
  for (std::size_t iy = 0; iy < ref.sizeY(); ++iy)
    for (std::size_t ix = 0; ix < ref.sizeX(); ++ix)
    {
      const float a = ref.cell(ix, iy), b = d->cell(ix, iy);
      ASSERT_EQ(a != a, b != b);
      if (a == a)
      {
        ASSERT_NEAR(a, b, 1.0 / 8192) << ix << "," << iy;
      }
    }
}

TEST(GridTiles, MalformedHmapFilesAreClearErrors)
{
  const std::string dir = tmpDir();
  auto t = site();
  t.makeTiled();
  t.saveToHmap(dir + "/good.hmap");
  const auto expectError = [&](const std::string& file, const std::string& what)
  {
    CTerrainClassGridMap m;
    try
    {
      m.loadFromHmap(file);
      ADD_FAILURE() << "no error for " << file;
    }
    catch (const std::runtime_error& e)
    {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(file), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
    }
  };
  expectError(dir + "/missing.hmap", "not found");
  std::ifstream in(dir + "/good.hmap", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto write = [&](const std::string& name, const std::string& b)
  {
    std::ofstream(dir + "/" + name, std::ios::binary) << b;
    return dir + "/" + name;
  };
  expectError(write("truncated.hmap", bytes.substr(0, bytes.size() / 2)), "truncated or corrupt");
  expectError(write("empty.hmap", ""), "truncated or corrupt");
  expectError(write("garbage.hmap", std::string(4000, 'x')), "truncated or corrupt");
  expectError(write("trailing.hmap", bytes + "junk"), "bytes after the map");
  // a corrupt byte in the tile table or offsets: some error, never a crash
  for (std::size_t at : {std::size_t(200), bytes.size() / 3, bytes.size() - 100})
  {
    std::string b = bytes;
    b[at] = char(b[at] ^ 0x5a);
    CTerrainClassGridMap m;
    try
    {
      m.loadFromHmap(write("flip.hmap", b));
    }
    catch (const std::runtime_error&)
    {
    }
  }
  // the wrong map class
  CElevationGridMap e(0, 0, 0.02, 10, 10);
  e.saveToHmap(dir + "/elev.hmap");
  expectError(dir + "/elev.hmap", "not a hmcl::maps::CTerrainClassGridMap");
  // a .hmap with grid keys in the ini
  {
    std::ofstream f(dir + "/keys.ini");
    f << "[MAPS]\nterrainClassGridMap_count = 1\n"
      << "[MAPS_terrainClassGridMap_00_creationOpts]\nfile = good.hmap\nresolution = 0.05\n";
  }
  try
  {
    loadIni(dir + "/keys.ini");
    ADD_FAILURE() << "no error for grid keys beside a .hmap";
  }
  catch (const std::exception& ex)
  {
    EXPECT_NE(std::string(ex.what()).find("'resolution' does not apply"), std::string::npos)
        << ex.what();
  }
  // a tiled class map needs a floor; the refusal leaves the map as it was
  auto f = site();
  f.classOptions.rho_c = 0;
  EXPECT_THROW(f.makeTiled(), std::runtime_error);
  EXPECT_FALSE(f.isTiled());
  EXPECT_EQ(f.classCell(110, 60), 2);
  // clear() empties a tiled map's classes with its heights
  auto c = site();
  c.makeTiled();
  c.clear();
  EXPECT_EQ(c.classAt(1.7, 1.4), -1);
  EXPECT_EQ(c.unknownCells(), c.sizeX() * c.sizeY());
}

TEST(GridTiles, AFragmentedClassLayerKeepsEveryNeighbourhood)
{
  // eight classes in 3 x 3-cell patches: most cells have their own neighbourhood, more than
  // 65536 palette entries; every cell's class and distances as the dense map has them
  const std::size_t n = 420;
  CTerrainClassGridMap d(0, 0, 0.02, n, n, {"a", "b", "c", "d", "e", "f", "g", "h"});
  std::vector<uint8_t> cls(n * n);
  mrpt::random::CRandomGenerator rng(3);
  std::vector<uint8_t> patch((n / 3 + 1) * (n / 3 + 1));
  for (auto& p : patch) p = uint8_t(rng.drawUniform32bit() % 8);
  for (std::size_t iy = 0; iy < n; ++iy)
    for (std::size_t ix = 0; ix < n; ++ix)
      cls[iy * n + ix] = patch[(iy / 3) * (n / 3 + 1) + ix / 3];
  d.setClassLayer(cls);
  auto t = d;
  t.makeTiled();
  EXPECT_GT(t.paletteSize(), 65536u);
  const double R = t.classOptions.floorRadius();
  for (std::size_t iy = 0; iy < n; iy += 1)
    for (std::size_t ix = 0; ix < n; ix += 1)
    {
      ASSERT_EQ(t.classCell(ix, iy), d.classCell(ix, iy)) << ix << "," << iy;
      const double x = 0.02 * double(ix), y = 0.02 * double(iy);
      for (std::size_t c = 0; c < 8; c += 3)
      {
        const double dd = d.distanceToClass(x, y, c), dt = t.distanceToClass(x, y, c);
        ASSERT_EQ(dt, dd <= R ? dd : std::numeric_limits<double>::infinity()) << ix << "," << iy;
      }
    }
}
