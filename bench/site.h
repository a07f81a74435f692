// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Synthetic sites at the scale robots inspect, for the map benchmarks: a grid of surveyed
// corridors over a large area (or a fully surveyed square), gentle terrain with
// millimetre texture, a material per 5 m patch, and optionally a real course embedded at
// its own coordinates (so that a run recorded on the course localizes in the site).
#include <hmcl/maps/CTerrainClassGridMap.h>

#include <cstdint>
#include <memory>
#include <string>

namespace hmcl::bench
{
struct TSiteOptions
{
  double size = 200;         ///< side [m]
  double resolution = 0.02;  ///< [m]
  /** Share of the area surveyed: corridors every 40 m in x and y of the width that gives
   *  it; 1 = everything. */
  double coverage = 0.1;
  double patch = 5;  ///< side of a material patch [m]
  uint32_t seed = 1;
  /** Embedded at its own coordinates, the site centred on it (dense, raw heights). */
  const hmcl::maps::CTerrainClassGridMap* embed = nullptr;
};

/** The site as a tiled class map (8 classes, or the embedded map's). */
std::unique_ptr<hmcl::maps::CTerrainClassGridMap> makeSite(const TSiteOptions& o);

/** Resident and peak resident memory of this process [bytes]; resetPeak() restarts the
 *  peak at the current resident size (Linux: /proc/self/clear_refs). */
std::size_t residentBytes();
std::size_t peakResidentBytes();
void resetPeak();
}  // namespace hmcl::bench
