// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/kernels/kernels.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

namespace mrpt::serialization
{
class CArchive;
}

namespace hmcl::maps
{
/** The sparse tiled layout of a grid map (hmcl::kernels::TTiles): only the tiles of
 *  kTile x kTile cells that a survey covers are stored, each as 16-bit heights over a
 *  per-tile offset (2.26 bytes a cell with the one-cell apron that keeps a bilinear
 *  lookup inside one tile), and, for class maps, a 1-byte index per cell into its tile's
 *  list of class-palette entries.
 *  An unsurveyed tile costs 4 bytes (its slot number); its cells are unknown.
 *
 *  Heights are quantized to a power of two of metres, 2^-13 m (0.12 mm, well under the
 *  survey's noise) unless a tile spans more than 8 m, and stored exactly: a cell's height
 *  is the same float in every lookup, which is why a tiled map and a dense one holding the
 *  dequantized heights give identical likelihoods. */
class GridTiles
{
 public:
  static constexpr int kTile = hmcl::kernels::kTile;
  static constexpr int kShift = hmcl::kernels::kTileShift;
  static constexpr int kStride = hmcl::kernels::kTileStride;
  static constexpr int kHeights = hmcl::kernels::kTileHeights;
  static constexpr int kCells = kTile * kTile;
  static constexpr uint16_t kUnknown = hmcl::kernels::kUnknownHeight;
  /** Bytes after the last cell's palette index (the kernels load 4 bytes at a time). */
  static constexpr std::size_t kLocalPadding = 4;

  /** Whether tile (tx, ty) is stored. */
  using TileFn = std::function<bool(long tx, long ty)>;
  /** The height of cell (ix, iy) of a stored tile, NaN if unknown. Called from several
   *  threads at once. */
  using HeightFn = std::function<float(long ix, long iy)>;

  /** All kHeights values of stored tile (tx, ty), apron included: out[ly kStride + lx] is
   *  cell (tx kTile + lx, ty kTile + ly) (NaN: unknown; cells beyond the grid or in tiles
   *  not stored are set unknown whatever it gives). Called from several threads at once;
   *  must not throw. */
  using FillFn = std::function<void(long tx, long ty, float* out)>;

  GridTiles() { refresh(); }
  GridTiles(const GridTiles& o);
  GridTiles(GridTiles&& o) noexcept;
  GridTiles& operator=(const GridTiles& o);
  GridTiles& operator=(GridTiles&& o) noexcept;
  /** Tiles over nx x ny cells: those `stored` says, with the heights `height` gives. */
  static GridTiles build(long nx, long ny, const TileFn& stored, const HeightFn& height);
  /** As build, a whole tile at a time. */
  static GridTiles buildTiles(long nx, long ny, const TileFn& stored, const FillFn& fill);
  /** The tiles of a dense row-major grid that hold a known (non-NaN) cell. */
  static GridTiles fromDense(const std::vector<float>& z, long nx, long ny);

  long nx() const { return m_nx; }
  long ny() const { return m_ny; }
  long ntx() const { return m_ntx; }
  long nty() const { return m_nty; }
  /** Stored tiles (the empty slot 0 not counted). */
  std::size_t storedTiles() const { return m_off.size() - 1; }
  /** Slot of tile (tx, ty), 0 when it is not stored. */
  int32_t slotOf(long tx, long ty) const { return m_slot[std::size_t(ty * m_ntx + tx)]; }
  bool stored(long tx, long ty) const { return slotOf(tx, ty) != 0; }
  float scale() const { return m_scale; }
  /** Changes whenever the tiles do (a process-wide counter): caches of their values key
   *  on it. */
  uint64_t version() const { return m_version; }

  /** Height of cell (ix, iy) (inside the grid), NaN if unknown. */
  float height(long ix, long iy) const
  {
    const int32_t s = slotOf(ix >> kShift, iy >> kShift);
    const uint16_t q = m_q[std::size_t(s) * kHeights +
                           std::size_t((iy & (kTile - 1)) * kStride + (ix & (kTile - 1)))];
    return q == kUnknown ? std::numeric_limits<float>::quiet_NaN()
                         : m_off[std::size_t(s)] + m_scale * float(q);
  }
  /** The four heights around cell (ix, iy) .. (ix + 1, iy + 1), ix < nx - 1, iy < ny - 1:
   *  z[0] = (ix, iy), z[1] = (ix + 1, iy), z[2] = (ix, iy + 1), z[3] = (ix + 1, iy + 1). */
  void corners(long ix, long iy, float z[4]) const;

  /** Number of known cells, and their lowest and highest height (0, 0 if none). */
  std::size_t knownCells() const;
  std::pair<float, float> knownHeightRange() const;
  /** Every height replaced by the mean of the known cells of a disc of `r` cells around it
   *  (grid edges replicate), as CElevationGridMap::smoothDisc on a dense grid. */
  void smoothDisc(int r);

  /** Class maps: per cell, an entry of a palette of class neighbourhoods (see
   *  CTerrainClassGridMap), in two levels: each stored tile lists the entries its cells
   *  use (`entries` from `base[slot]`), and each cell holds its 1-byte index in that list.
   *  Slot 0 lists entry 0 ("no class"). */
  struct TPaletteIndex
  {
    std::vector<uint8_t> local;     ///< per slot kCells, then kLocalPadding bytes
    std::vector<uint32_t> base;     ///< per slot
    std::vector<uint32_t> entries;  ///< the tiles' lists, one after the other
  };
  const TPaletteIndex& palette() const { return m_pal; }
  /** Sets the palette index (sizes as above; call refresh-free: the view follows). */
  void setPalette(TPaletteIndex p);
  uint32_t paletteEntry(long ix, long iy) const
  {
    const int32_t s = slotOf(ix >> kShift, iy >> kShift);
    return m_pal.entries[m_pal.base[std::size_t(s)] +
                         m_pal.local[std::size_t(s) * kCells +
                                     std::size_t((iy & (kTile - 1)) * kTile + (ix & (kTile - 1)))]];
  }

  /** Bytes held (heights, offsets, slot table, palette). */
  std::size_t bytes() const;
  /** The kernels' view (valid while this object is unchanged). */
  const hmcl::kernels::TTiles& view() const { return m_view; }

  void write(mrpt::serialization::CArchive& out) const;
  /** Throws std::runtime_error on inconsistent data (sizes, slots, offsets). */
  void read(mrpt::serialization::CArchive& in);

 private:
  long m_nx = 0, m_ny = 0, m_ntx = 0, m_nty = 0;
  std::vector<int32_t> m_slot;  ///< per tile, row-major
  std::vector<uint16_t> m_q;    ///< per slot kHeights values
  std::vector<float> m_off;     ///< per slot
  float m_scale = 1.0f / 8192;
  TPaletteIndex m_pal;          ///< class maps, or empty
  std::vector<uint64_t> m_rec;  ///< the kernels' per-tile records (TTiles::rec)
  hmcl::kernels::TTiles m_view;
  uint64_t m_version = 0;
  void refresh();
};

}  // namespace hmcl::maps
