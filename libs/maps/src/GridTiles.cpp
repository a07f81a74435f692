// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/maps/GridTiles.h>
#include <mrpt/serialization/CArchive.h>

#include <algorithm>
#include <atomic>
#include <climits>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace hmcl::maps
{
GridTiles::GridTiles(const GridTiles& o)
    : m_nx(o.m_nx),
      m_ny(o.m_ny),
      m_ntx(o.m_ntx),
      m_nty(o.m_nty),
      m_slot(o.m_slot),
      m_q(o.m_q),
      m_off(o.m_off),
      m_scale(o.m_scale),
      m_pal(o.m_pal)
{
  refresh();
}

GridTiles::GridTiles(GridTiles&& o) noexcept
    : m_nx(o.m_nx),
      m_ny(o.m_ny),
      m_ntx(o.m_ntx),
      m_nty(o.m_nty),
      m_slot(std::move(o.m_slot)),
      m_q(std::move(o.m_q)),
      m_off(std::move(o.m_off)),
      m_scale(o.m_scale),
      m_pal(std::move(o.m_pal))
{
  refresh();
}

GridTiles& GridTiles::operator=(const GridTiles& o)
{
  if (this != &o) *this = GridTiles(o);
  return *this;
}

GridTiles& GridTiles::operator=(GridTiles&& o) noexcept
{
  m_nx = o.m_nx, m_ny = o.m_ny, m_ntx = o.m_ntx, m_nty = o.m_nty;
  m_slot = std::move(o.m_slot);
  m_q = std::move(o.m_q);
  m_off = std::move(o.m_off);
  m_scale = o.m_scale;
  m_pal = std::move(o.m_pal);
  refresh();
  return *this;
}

void GridTiles::refresh()
{
  static std::atomic<uint64_t> versions{0};
  m_version = ++versions;
  m_rec.resize(m_slot.size());
  for (std::size_t t = 0; t < m_slot.size(); ++t)
  {
    uint32_t off;
    std::memcpy(&off, &m_off[std::size_t(m_slot[t])], 4);
    m_rec[t] = uint64_t(uint32_t(m_slot[t])) | uint64_t(off) << 32;
  }
  m_view.rec = m_rec.data();
  m_view.slot = m_slot.data();
  m_view.ntx = m_ntx;
  m_view.q = m_q.data();
  m_view.off = m_off.data();
  m_view.scale = m_scale;
  m_view.local = m_pal.local.empty() ? nullptr : m_pal.local.data();
  m_view.base = m_pal.base.empty() ? nullptr : m_pal.base.data();
  m_view.entries = m_pal.entries.empty() ? nullptr : m_pal.entries.data();
}

void GridTiles::setPalette(TPaletteIndex p)
{
  if (p.local.size() != m_off.size() * kCells + kLocalPadding || p.base.size() != m_off.size())
    throw std::invalid_argument("GridTiles: palette index of the wrong size");
  m_pal = std::move(p);
  refresh();
}

namespace
{
void checkExtent(long nx, long ny)
{
  if (nx < 2 || ny < 2) throw std::invalid_argument("GridTiles: need at least 2x2 cells");
  const long ntx = (nx + GridTiles::kTile - 1) >> GridTiles::kShift;
  const long nty = (ny + GridTiles::kTile - 1) >> GridTiles::kShift;
  // the kernels index cells and tiles with 32 bits, and place cells in float lanes (exact
  // below 2^24); the slot table of a grid this size is at most 1 GB
  if (nx >= (1L << 24) || ny >= (1L << 24) || double(ntx) * double(nty) >= double(1L << 27))
    throw std::invalid_argument("GridTiles: grid of " + std::to_string(nx) + " x " +
                                std::to_string(ny) + " cells is too large");
}
}  // namespace

GridTiles GridTiles::build(long nx, long ny, const TileFn& stored, const HeightFn& height)
{
  return buildTiles(nx, ny, stored,
                    [&](long tx, long ty, float* out)
                    {
                      for (int ly = 0; ly < kStride; ++ly)
                        for (int lx = 0; lx < kStride; ++lx)
                        {
                          const long ix = tx * kTile + lx, iy = ty * kTile + ly;
                          out[ly * kStride + lx] = ix < nx && iy < ny
                                                       ? height(ix, iy)
                                                       : std::numeric_limits<float>::quiet_NaN();
                        }
                    });
}

GridTiles GridTiles::buildTiles(long nx, long ny, const TileFn& stored, const FillFn& fill)
{
  checkExtent(nx, ny);
  GridTiles g;
  g.m_nx = nx, g.m_ny = ny;
  g.m_ntx = (nx + kTile - 1) >> kShift;
  g.m_nty = (ny + kTile - 1) >> kShift;
  g.m_slot.assign(std::size_t(g.m_ntx * g.m_nty), 0);
  std::vector<long> tiles;  // stored tiles, row-major: slot i + 1
  for (long ty = 0; ty < g.m_nty; ++ty)
    for (long tx = 0; tx < g.m_ntx; ++tx)
      if (stored(tx, ty))
      {
        tiles.push_back(ty * g.m_ntx + tx);
        g.m_slot[std::size_t(tiles.back())] = int32_t(tiles.size());
      }
  if (double(tiles.size() + 1) * kHeights >= double(INT_MAX))
    throw std::invalid_argument("GridTiles: too many tiles");
  const std::size_t S = tiles.size() + 1;
  g.m_q.assign(S * kHeights, kUnknown);
  g.m_off.assign(S, 0.0f);
  // a cell's value is its own tile's: unknown beyond the grid and in tiles not stored
  const auto owned = [&](long ix, long iy)
  {
    return ix < nx && iy < ny &&
           g.m_slot[std::size_t((iy >> kShift) * g.m_ntx + (ix >> kShift))] != 0;
  };
  // the first pass at 2^-13 m; a tile spanning more takes the next power of two, and all
  // tiles again (one quantum for the whole grid keeps apron and owner values equal)
  std::vector<float> vals(S * kHeights);
  std::atomic<int> bad{0};  // 2: a height is infinite
#pragma omp parallel for schedule(dynamic, 16)
  for (long i = 0; i < long(tiles.size()); ++i)
  {
    const long tx = tiles[std::size_t(i)] % g.m_ntx, ty = tiles[std::size_t(i)] / g.m_ntx;
    float* v = vals.data() + (std::size_t(i) + 1) * kHeights;
    fill(tx, ty, v);
    for (int ly = 0; ly < kStride; ++ly)
      for (int lx = 0; lx < kStride; ++lx)
      {
        float& h = v[ly * kStride + lx];
        if (!owned(tx * kTile + lx, ty * kTile + ly)) h = std::numeric_limits<float>::quiet_NaN();
        if (h == h && !std::isfinite(h)) bad = 2;
      }
  }
  if (bad == 2) throw std::invalid_argument("GridTiles: a height is infinite");
  for (double scale = 1.0 / 8192;; scale *= 2)
  {
    bad = 0;
#pragma omp parallel for schedule(dynamic, 16)
    for (long i = 0; i < long(tiles.size()); ++i)
    {
      if (bad.load(std::memory_order_relaxed)) continue;
      const std::size_t s = std::size_t(i) + 1;
      const float* v = vals.data() + s * kHeights;
      long long k[kHeights];
      long long kmin = LLONG_MAX, kmax = LLONG_MIN;
      for (int j = 0; j < kHeights; ++j)
      {
        const double h = double(v[j]);
        k[j] = LLONG_MIN;  // unknown
        if (h != h) continue;
        if (std::abs(h) >= scale * double(1 << 23))
        {
          bad = 1;
          break;
        }
        k[j] = std::llround(h / scale);
        kmin = std::min(kmin, k[j]), kmax = std::max(kmax, k[j]);
      }
      if (bad.load(std::memory_order_relaxed)) continue;
      if (kmin > kmax) kmin = kmax = 0;  // no known cell
      if (kmax - kmin >= kUnknown)
      {
        bad = 1;
        continue;
      }
      g.m_off[s] = float(double(kmin) * scale);  // exact: |kmin| < 2^23
      uint16_t* q = g.m_q.data() + s * kHeights;
      for (int j = 0; j < kHeights; ++j)
        q[j] = k[j] == LLONG_MIN ? kUnknown : uint16_t(k[j] - kmin);
    }
    if (bad == 0)
    {
      g.m_scale = float(scale);
      break;
    }
    if (scale >= 1.0)
      throw std::invalid_argument("GridTiles: heights span more than 65 km within one tile");
  }
  g.refresh();
  return g;
}

GridTiles GridTiles::fromDense(const std::vector<float>& z, long nx, long ny)
{
  if (z.size() != std::size_t(nx * ny))
    throw std::invalid_argument("GridTiles: dense grid of the wrong size");
  return build(
      nx, ny,
      [&](long tx, long ty)
      {
        for (long iy = ty * kTile; iy < std::min(ny, (ty + 1) * kTile); ++iy)
          for (long ix = tx * kTile; ix < std::min(nx, (tx + 1) * kTile); ++ix)
            if (z[std::size_t(iy * nx + ix)] == z[std::size_t(iy * nx + ix)]) return true;
        return false;
      },
      [&](long ix, long iy) { return z[std::size_t(iy * nx + ix)]; });
}

void GridTiles::corners(long ix, long iy, float z[4]) const
{
  const int32_t s = slotOf(ix >> kShift, iy >> kShift);
  const std::size_t k =
      std::size_t(s) * kHeights + std::size_t((iy & (kTile - 1)) * kStride + (ix & (kTile - 1)));
  const uint16_t q[4] = {m_q[k], m_q[k + 1], m_q[k + kStride], m_q[k + kStride + 1]};
  const float o = m_off[std::size_t(s)];
  for (int i = 0; i < 4; ++i)
    z[i] = q[i] == kUnknown ? std::numeric_limits<float>::quiet_NaN() : o + m_scale * float(q[i]);
}

std::size_t GridTiles::knownCells() const
{
  std::size_t n = 0;
  for (long ty = 0; ty < m_nty; ++ty)
    for (long tx = 0; tx < m_ntx; ++tx)
    {
      const int32_t s = slotOf(tx, ty);
      if (s == 0) continue;
      const uint16_t* q = m_q.data() + std::size_t(s) * kHeights;
      for (long ly = 0; ly < kTile && ty * kTile + ly < m_ny; ++ly)
        for (long lx = 0; lx < kTile && tx * kTile + lx < m_nx; ++lx)
          n += q[ly * kStride + lx] != kUnknown;
    }
  return n;
}

std::pair<float, float> GridTiles::knownHeightRange() const
{
  float lo = std::numeric_limits<float>::max(), hi = -lo;
  for (std::size_t s = 1; s < m_off.size(); ++s)
  {
    const uint16_t* q = m_q.data() + s * kHeights;
    for (int j = 0; j < kHeights; ++j)
      if (q[j] != kUnknown)
      {
        const float z = m_off[s] + m_scale * float(q[j]);
        lo = std::min(lo, z), hi = std::max(hi, z);
      }
  }
  return lo > hi ? std::pair{0.0f, 0.0f} : std::pair{lo, hi};
}

void GridTiles::smoothDisc(int r)
{
  if (r < 1 || storedTiles() == 0) return;
  if (r > 256)
    throw std::invalid_argument("GridTiles: smoothing radius of " + std::to_string(r) +
                                " cells (at most 256)");
  std::vector<std::pair<int, int>> disc;  // (dx, dy), in a fixed order
  for (int i = -r; i <= r; ++i)
    for (int j = -r; j <= r; ++j)
      if (i * i + j * j <= r * r) disc.emplace_back(j, i);
  const GridTiles old = std::move(*this);
  const int W = kStride + 2 * r;
  *this = buildTiles(
      old.m_nx, old.m_ny, [&](long tx, long ty) { return old.stored(tx, ty); },
      [&](long tx, long ty, float* out)
      {
        // the window of the old heights around the tile and its apron (edges replicate);
        // each value then depends on its cell only, so the apron matches the owner's
        std::vector<float> win(std::size_t(W * W));
        for (int wy = 0; wy < W; ++wy)
          for (int wx = 0; wx < W; ++wx)
            win[std::size_t(wy * W + wx)] =
                old.height(std::clamp(tx * kTile + wx - r, 0L, old.m_nx - 1),
                           std::clamp(ty * kTile + wy - r, 0L, old.m_ny - 1));
        for (int ly = 0; ly < kStride; ++ly)
          for (int lx = 0; lx < kStride; ++lx)
          {
            const float* c = win.data() + (ly + r) * W + (lx + r);
            float& o = out[ly * kStride + lx];
            if (*c != *c)
            {
              o = std::numeric_limits<float>::quiet_NaN();
              continue;
            }
            double sum = 0;
            int n = 0;
            for (const auto& [dx, dy] : disc)
            {
              const float z = c[dy * W + dx];
              if (z == z) sum += double(z), ++n;
            }
            o = float(sum / n);
          }
      });
  m_pal = old.m_pal;
  refresh();
}

std::size_t GridTiles::bytes() const
{
  return m_slot.size() * sizeof(int32_t) + m_rec.size() * sizeof(uint64_t) +
         m_q.size() * sizeof(uint16_t) + m_off.size() * sizeof(float) + m_pal.local.size() +
         (m_pal.base.size() + m_pal.entries.size()) * sizeof(uint32_t);
}

void GridTiles::write(mrpt::serialization::CArchive& out) const
{
  out.WriteAs<int64_t>(m_nx);
  out.WriteAs<int64_t>(m_ny);
  out << m_scale;
  std::vector<uint32_t> tiles;
  for (std::size_t t = 0; t < m_slot.size(); ++t)
    if (m_slot[t]) tiles.push_back(uint32_t(t));
  out.WriteAs<uint64_t>(tiles.size());
  if (!tiles.empty())
  {
    out.WriteBufferFixEndianness(tiles.data(), tiles.size());
    out.WriteBufferFixEndianness(m_off.data() + 1, tiles.size());
    out.WriteBufferFixEndianness(m_q.data() + kHeights, tiles.size() * kHeights);
  }
}

void GridTiles::read(mrpt::serialization::CArchive& in)
{
  const auto nx = in.ReadAs<int64_t>(), ny = in.ReadAs<int64_t>();
  float scale;
  in >> scale;
  try
  {
    checkExtent(long(nx), long(ny));
  }
  catch (const std::invalid_argument& e)
  {
    throw std::runtime_error(std::string("corrupt tiled grid: ") + e.what());
  }
  int e2;
  if (!(scale > 0) || std::frexp(scale, &e2) != 0.5f || scale < 1.0f / 8192 || scale > 1.0f)
    throw std::runtime_error("corrupt tiled grid: height scale " + std::to_string(scale));
  GridTiles g;
  g.m_nx = long(nx), g.m_ny = long(ny);
  g.m_ntx = (g.m_nx + kTile - 1) >> kShift;
  g.m_nty = (g.m_ny + kTile - 1) >> kShift;
  g.m_scale = scale;
  const auto n = in.ReadAs<uint64_t>();
  if (n > uint64_t(g.m_ntx * g.m_nty) || double(n + 1) * kHeights >= double(INT_MAX))
    throw std::runtime_error("corrupt tiled grid: " + std::to_string(n) + " tiles in a grid of " +
                             std::to_string(g.m_ntx * g.m_nty));
  // read in chunks, the arrays growing with what the file holds: a corrupt count ends at
  // the end of the file, not in one huge allocation
  std::vector<uint32_t> tiles;
  g.m_off.assign(1, 0.0f);
  g.m_q.assign(kHeights, kUnknown);
  // `per` values a tile, after `first` already there
  const auto readChunked = [&](auto& v, std::size_t first, std::size_t per)
  {
    constexpr std::size_t kChunk = 1 << 16;
    for (std::size_t done = 0; done < n;)
    {
      const std::size_t k = std::min<std::size_t>(kChunk, n - done);
      v.resize(first + (done + k) * per);
      in.ReadBufferFixEndianness(v.data() + first + done * per, k * per);
      done += k;
    }
  };
  readChunked(tiles, 0, 1);
  readChunked(g.m_off, 1, 1);
  readChunked(g.m_q, kHeights, kHeights);
  g.m_slot.assign(std::size_t(g.m_ntx * g.m_nty), 0);
  for (std::size_t i = 0; i < n; ++i)
  {
    if (tiles[i] >= g.m_slot.size() || (i > 0 && tiles[i] <= tiles[i - 1]))
      throw std::runtime_error("corrupt tiled grid: tile list not increasing or out of range");
    g.m_slot[tiles[i]] = int32_t(i + 1);
    const float o = g.m_off[i + 1];
    if (!std::isfinite(o) || std::abs(o) >= scale * float(1 << 23) ||
        o / scale != std::round(o / scale))
      throw std::runtime_error("corrupt tiled grid: tile offset " + std::to_string(o));
  }
  *this = std::move(g);
}

}  // namespace hmcl::maps
