// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/maps/CElevationGridMap.h>
#include <hmcl/maps/CTerrainClassGridMap.h>

#include <string>
#include <vector>

#include "fuzz_common.h"

namespace hmcl::fuzz
{
/** Small windows of the committed maps: an elevation grid of maps/exp1/survey (with a few
 *  unknown cells) and a class map of maps/exp3, about 24 x 20 cells each. */
hmcl::maps::CElevationGridMap smallElevationMap();
hmcl::maps::CTerrainClassGridMap smallClassMap();

/** Point clouds in every format loadCloud reads (a few hundred points of the Experiment 2
 *  room's walls, maps/exp2/map_room.txt): text (.txt, .xyz), PLY (ascii, binary little and
 *  big endian, with a face list) and MRPT's serialized CSimplePointsMap (.bin). File name
 *  and bytes. */
std::vector<Seed> cloudFiles();

/** The files scratchDir() holds, as a bundle: `ini` first, then the others; then empties
 *  it. */
Bundle scratchBundle(const std::string& ini);

/** The files `m.saveWithIni(.., name, format)` writes, as a bundle: the ini first. */
template <class M>
Bundle savedBundle(const M& m, const std::string& name,
                   hmcl::maps::CElevationGridMap::MapFormat format)
{
  clearScratch();
  m.saveWithIni(scratchDir(), name, format);
  return scratchBundle(name + ".ini");
}
}  // namespace hmcl::fuzz
