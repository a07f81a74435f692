// SPDX-License-Identifier: BSD-3-Clause
// Target: a point cloud file through loadCloud (libs/maps mapgen.h: PLY after checkPLY, text
// .txt / .xyz, MRPT's serialized CSimplePointsMap .bin), as haptic-mapgen and the probing
// map M3 read them, then both of M3's nearest-point structures over it. The first input
// byte picks the file's extension, the rest is the file.
#include <hmcl/maps/CContactPointCloudMap.h>
#include <hmcl/maps/mapgen.h>
#include <hmcl/maps/registration.h>

#include <algorithm>

#include "fuzz_common.h"
#include "map_seeds.h"

namespace
{
const char* const kExt[] = {"ply", "txt", "xyz", "bin"};
}

std::vector<hmcl::fuzz::Seed> hmcl::fuzz::seeds()
{
  std::vector<Seed> s;
  for (const auto& [name, bytes] : cloudFiles())
  {
    const std::string ext = name.substr(name.rfind('.') + 1);
    for (char k = 0; k < 4; ++k)
      if (ext == kExt[int(k)]) s.emplace_back(name, std::string(1, k) + bytes);
  }
  return s;
}

int hmcl::fuzz::testOneInput(const uint8_t* data, std::size_t size)
{
  if (size < 1) return 0;
  hmcl::maps::registerAllClasses();
  hmcl::fuzz::clearScratch();
  const std::string path =
      hmcl::fuzz::writeScratch(std::string("in.") + kExt[data[0] % 4],
                               std::string(reinterpret_cast<const char*>(data + 1), size - 1));
  mrpt::maps::CSimplePointsMap pts;
  try
  {
    pts = hmcl::maps::loadCloud(path);
  }
  catch (const std::exception& e)
  {
    hmcl::fuzz::expectNamed(e, path);
    return 0;
  }
  hmcl::fuzz::note("loaded " + std::to_string(pts.size()) + " points");
  // a distance field over a large box is as slow to build as the user asks: refused past
  // 2^26 voxels by the map, and only small ones built here
  const auto& xs = pts.getPointsBufferRef_x();
  const auto& ys = pts.getPointsBufferRef_y();
  const auto& zs = pts.getPointsBufferRef_z();
  double voxels = 1;
  for (const auto* v : {&xs, &ys, &zs})
  {
    const auto [lo, hi] = std::minmax_element(v->begin(), v->end());
    voxels *= (double(*hi) - *lo + 0.6) / 0.05 + 1;
  }
  using S = hmcl::maps::NearestPointStructure;
  for (S s : {S::KdTree, S::DistanceField})
  {
    if (s == S::DistanceField && voxels > double(1 << 22) && voxels <= double(1 << 26)) continue;
    hmcl::maps::CContactPointCloudMap m;
    try
    {
      m.setPoints(pts, s, 0.05, 0.3);
    }
    catch (const std::exception& e)
    {
      hmcl::fuzz::note(std::string("refused: ") + e.what());
      continue;
    }
    m.nearestDistance(0, 0, 0);
    m.nearestDistance(pts.getPointsBufferRef_x()[0], 1, -1);
  }
  return 0;
}
