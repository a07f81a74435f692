// SPDX-License-Identifier: BSD-3-Clause
// Target: a binary map file (.hmap: a CElevationGridMap or CTerrainClassGridMap in MRPT's
// serialization, dense or tiled, doc/maps.md) through loadFromHmap, then the layout
// conversions and lookups a loaded map serves.
#include <hmcl/maps/CElevationGridMap.h>
#include <hmcl/maps/CTerrainClassGridMap.h>
#include <hmcl/maps/registration.h>

#include "fuzz_common.h"
#include "map_seeds.h"

namespace
{
using hmcl::maps::CElevationGridMap;
using hmcl::maps::CTerrainClassGridMap;

/** Heights (and classes) at a few points inside and around the grid. */
void lookUp(const CElevationGridMap& m)
{
  const auto* c = dynamic_cast<const CTerrainClassGridMap*>(&m);
  for (double fx : {-0.5, 0.0, 0.37, 1.0})
    for (double fy : {0.0, 0.61, 1.5})
    {
      const double x = m.xMin() + fx * (m.xMax() - m.xMin());
      const double y = m.yMin() + fy * (m.yMax() - m.yMin());
      double z;
      m.height(x, y, z);
      if (!c) continue;
      c->classAt(x, y);
      for (std::size_t k = 0; k < c->classes().size() && k < 3; ++k) c->distanceToClass(x, y, k);
    }
}

template <class M>
void load(const std::string& path)
{
  M m;
  try
  {
    m.loadFromHmap(path);
  }
  catch (const std::exception& e)
  {
    hmcl::fuzz::expectNamed(e, path);
    return;
  }
  hmcl::fuzz::note(std::string("loaded a ") + m.GetRuntimeClass()->className);
  lookUp(m);
  // the other layout, as a [MAPS] layout key asks (a dense copy of a sparse site-size tiled
  // grid is as large as the user asks: only small ones here)
  if (double(m.sizeX()) * double(m.sizeY()) > double(1 << 22)) return;
  try
  {
    if (m.isTiled())
      m.makeDense();
    else
      m.makeTiled();
  }
  catch (const std::exception& e)
  {
    hmcl::fuzz::note(std::string("layout change refused: ") + e.what());
    return;
  }
  lookUp(m);
}
}  // namespace

std::vector<hmcl::fuzz::Seed> hmcl::fuzz::seeds()
{
  hmcl::maps::registerAllClasses();
  std::vector<Seed> s;
  const auto elev = smallElevationMap();
  const auto cls = smallClassMap();
  const auto saved = [&](const CElevationGridMap& m, bool tiled)
  {
    clearScratch();
    const std::string f = scratchDir() + "/m.hmap";
    tiled ? m.saveTiledHmap(f) : m.saveToHmap(f);
    return scratchBundle("m.hmap").first;
  };
  s.emplace_back("elevation_dense.hmap", saved(elev, false));
  s.emplace_back("elevation_tiled.hmap", saved(elev, true));
  s.emplace_back("class_dense.hmap", saved(cls, false));
  s.emplace_back("class_tiled.hmap", saved(cls, true));
  return s;
}

int hmcl::fuzz::testOneInput(const uint8_t* data, std::size_t size)
{
  hmcl::maps::registerAllClasses();
  hmcl::fuzz::clearScratch();
  const std::string path =
      hmcl::fuzz::writeScratch("in.hmap", std::string(reinterpret_cast<const char*>(data), size));
  load<CElevationGridMap>(path);
  load<CTerrainClassGridMap>(path);
  return 0;
}
