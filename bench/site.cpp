// SPDX-License-Identifier: BSD-3-Clause
#include "site.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace hmcl::bench
{
namespace
{
/** A uniform draw in [0, 1) from (seed, a, b): a hash, so any cell in any order and thread. */
double hash01(uint64_t seed, int64_t a, int64_t b)
{
  uint64_t z = seed * 0x9E3779B97F4A7C15ull ^ uint64_t(a) * 0xBF58476D1CE4E5B9ull ^
               uint64_t(b) * 0x94D049BB133111EBull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return double(z >> 11) * 0x1.0p-53;
}
}  // namespace

std::unique_ptr<hmcl::maps::CTerrainClassGridMap> makeSite(const TSiteOptions& o)
{
  using hmcl::maps::CTerrainClassGridMap;
  using hmcl::maps::GridTiles;
  const auto* e = o.embed;
  const double cx = e ? 0.5 * (e->xMin() + e->xMax()) : 0.0;
  const double cy = e ? 0.5 * (e->yMin() + e->yMax()) : 0.0;
  const double res = o.resolution;
  const long n = long(std::llround(o.size / res)) + 1;
  // a whole cell from the embedded map's grid: its cells keep their centres
  const double x0 =
      e ? e->xMin() - res * std::round((e->xMin() - (cx - 0.5 * o.size)) / res) : cx - 0.5 * o.size;
  const double y0 =
      e ? e->yMin() - res * std::round((e->yMin() - (cy - 0.5 * o.size)) / res) : cy - 0.5 * o.size;
  const double L = 40.0, w = o.coverage >= 1 ? L : L * (1 - std::sqrt(1 - o.coverage));
  const auto inCorridor = [&](double x, double y)
  {
    const auto off = [&](double v, double c)
    {
      const double d = std::fmod(std::abs(v - c), L);
      return std::min(d, L - d);
    };
    return o.coverage >= 1 || off(x, cx) < 0.5 * w || off(y, cy) < 0.5 * w;
  };
  const auto inEmbed = [&](long ix, long iy, long& ex, long& ey)
  {
    if (!e) return false;
    ex = std::lround((x0 + double(ix) * res - e->xMin()) / res);
    ey = std::lround((y0 + double(iy) * res - e->yMin()) / res);
    return ex >= 0 && ey >= 0 && ex < long(e->sizeX()) && ey < long(e->sizeY());
  };
  const auto surveyed = [&](long ix, long iy)
  {
    long ex, ey;
    return ix < n && iy < n &&
           (inEmbed(ix, iy, ex, ey) || inCorridor(x0 + double(ix) * res, y0 + double(iy) * res));
  };
  const std::size_t K = e ? e->classes().size() : 8;
  constexpr int T = GridTiles::kTile;
  auto tiles = GridTiles::build(
      n, n,
      [&](long tx, long ty)
      {
        // corridors are axis-aligned bands: a tile meets one where a corner or the band
        // between two corners does; test the tile's border cells
        for (long k = 0; k < T; ++k)
          if (surveyed(tx * T + k, ty * T) || surveyed(tx * T + k, ty * T + T - 1) ||
              surveyed(tx * T, ty * T + k) || surveyed(tx * T + T - 1, ty * T + k))
            return true;
        return false;
      },
      [&](long ix, long iy)
      {
        long ex, ey;
        if (inEmbed(ix, iy, ex, ey)) return e->cell(std::size_t(ex), std::size_t(ey));
        if (!surveyed(ix, iy)) return std::numeric_limits<float>::quiet_NaN();
        const double x = x0 + double(ix) * res, y = y0 + double(iy) * res;
        return float(0.4 * std::sin(x / 23.0) + 0.3 * std::cos(y / 17.0) +
                     0.002 * (hash01(o.seed, ix, iy) - 0.5));
      });
  auto m = std::make_unique<CTerrainClassGridMap>();
  std::vector<std::string> names;
  if (e)
    names = e->classes();
  else
    for (std::size_t c = 0; c < K; ++c) names.push_back("class" + std::to_string(c));
  m->setTiles(x0, y0, res, std::move(tiles), names,
              [&](long ix, long iy) -> uint8_t
              {
                long ex, ey;
                if (inEmbed(ix, iy, ex, ey)) return e->classCell(std::size_t(ex), std::size_t(ey));
                if (!surveyed(ix, iy)) return CTerrainClassGridMap::kNoClass;
                const double x = x0 + double(ix) * res, y = y0 + double(iy) * res;
                return uint8_t(double(K) * hash01(o.seed + 1, int64_t(std::floor(x / o.patch)),
                                                  int64_t(std::floor(y / o.patch))));
              });
  if (e) m->setColors(e->colors());
  return m;
}

namespace
{
std::size_t statusField(const char* key)
{
  std::ifstream f("/proc/self/status");
  for (std::string line; std::getline(f, line);)
    if (line.rfind(key, 0) == 0)
    {
      std::istringstream s(line.substr(std::string(key).size()));
      std::size_t kb = 0;
      s >> kb;
      return kb * 1024;
    }
  return 0;
}
}  // namespace

std::size_t residentBytes()
{
  return statusField("VmRSS:");
}

std::size_t peakResidentBytes()
{
  return statusField("VmHWM:");
}

void resetPeak()
{
  std::ofstream("/proc/self/clear_refs") << "5";
}
}  // namespace hmcl::bench
