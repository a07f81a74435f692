// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/** Prior maps from a surveyed point cloud (haptic-mapgen): the elevation grid M, the
 *  voxel-downsampled cloud M3 and, given where each material is, the class layer of Mc. */

#include <hmcl/maps/CElevationGridMap.h>
#include <mrpt/maps/CSimplePointsMap.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

namespace hmcl::maps
{
/** Reads a registered point cloud (map frame, metres): PLY (ascii or binary, through MRPT's
 *  importer after checkPLY), text with `x y z` per line (.txt, .xyz; '#' comments; further
 *  columns ignored) or a serialized MRPT CSimplePointsMap (.bin). Throws naming the file (and
 *  the line of a text file) on a missing, malformed or empty file and on a non-finite
 *  coordinate. */
mrpt::maps::CSimplePointsMap loadCloud(const std::string& file);

/** How the elevation grid is made from the cloud. */
struct TElevationFromCloudOptions
{
  double resolution = 0.02;  ///< cell size [m]
  /** Bounds of the grid (cell centres) [m]; all zero: the cloud's x-y extent. */
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  /** A gap in z this large splits a cell's points into layers (an overhang, a pipe or a
   *  table above the floor): the ground a foot walks on is the lowest layer [m]. */
  double layer_gap = 0.10;
  /** A layer needs this many points; a cell whose layers are all smaller (isolated
   *  returns, mixed pixels) is left for the hole filling. */
  int min_layer_points = 2;
  /** Within the ground layer, the surface is the densest span of heights this tall; the
   *  cell is its points' median (a cell on a step edge takes the side most of its points
   *  lie on, not the face between) [m]. */
  double surface_window = 0.02;
  /** Points of the layer farther than k robust standard deviations (1.4826 MAD, at least
   *  `min_spread`) from the cell's height are counted as outliers. */
  double outlier_k = 3.0;
  double min_spread = 0.005;  ///< [m]
  /** Cells with no ground within half this distance of a surveyed cell are filled, from
   *  the rim inwards, each the lowest of its known neighbours (a hole beside surveyed ground
   *  is mostly the shadow of an occluder): holes up to this wide fill whole, wider ones only
   *  along their rim, and their inside stays unknown. */
  double max_hole = 0.10;  ///< [m]
  /** A cell with fewer points than this (far from every station, at a grazing angle)
   *  takes its height from the points of the 3 x 3 cells around it, or the 5 x 5 if those
   *  are still fewer: a few points' noise would otherwise become texture the filter fits. */
  int min_points = 4;
};

/** What a conversion did, for the program's summary. */
struct TMapgenStats
{
  std::size_t points = 0, points_in_grid = 0, outliers = 0;
  std::size_t cells = 0, surveyed = 0, overhang_cells = 0, filled = 0, unknown = 0;
};

/** The elevation grid: per cell the median of the densest heights of its lowest layer of
 *  points (see the options), small holes filled, large ones unknown (NaN). `progress`
 *  (optional) receives a progress line on big clouds. */
CElevationGridMap elevationFromCloud(const mrpt::maps::CSimplePointsMap& cloud,
                                     const TElevationFromCloudOptions& o,
                                     TMapgenStats* stats = nullptr,
                                     std::ostream* progress = nullptr);

/** The cloud downsampled to one point per occupied voxel of `voxel` metres (the centroid of
 *  its points), in a deterministic order (by voxel). */
mrpt::maps::CSimplePointsMap voxelDownsample(const mrpt::maps::CSimplePointsMap& cloud,
                                             double voxel);

/** The class of each cell of `grid` (row-major from the bottom row, as
 *  CTerrainClassGridMap stores it): classAt(x, y) at the cell centres, 255 where it
 *  returns a negative index (no material known there). */
std::vector<uint8_t> rasterizeClasses(const CElevationGridMap& grid,
                                      const std::function<int(double, double)>& classAt);

/** Writes DIR/maps.ini: the maps of DIR/`gridIni` (the ini a grid map's saveWithIni wrote;
 *  empty for none) and, when `cloudFile` is given, a contact point cloud map M3 in
 *  DIR/`cloudFile` weighing probing contacts (`comment` follows its file name), the grid's
 *  likelihood then set to standing feet. Throws naming the file it cannot read or write. */
void writeMapsIni(const std::string& dir, const std::string& gridIni,
                  const std::string& cloudFile = {}, const std::string& comment = {});

}  // namespace hmcl::maps
