// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/maps/CTerrainClassGridMap.h>
#include <hmcl/obs/archive_read.h>
#include <mrpt/config/CConfigFileBase.h>
#include <mrpt/opengl/CPointCloudColoured.h>
#include <mrpt/opengl/CSetOfObjects.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/filesystem.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace hmcl::maps
{
IMPLEMENTS_SERIALIZABLE(CTerrainClassGridMap, CElevationGridMap, hmcl::maps)

MAP_DEFINITION_REGISTER("hmcl::maps::CTerrainClassGridMap,terrainClassGridMap",
                        hmcl::maps::CTerrainClassGridMap)

namespace
{
constexpr double kInvSqrt2Pi = 0.39894228040143267794;

std::string hex(const std::array<uint8_t, 3>& c)
{
  char b[8];
  std::snprintf(b, sizeof(b), "%02x%02x%02x", c[0], c[1], c[2]);
  return b;
}

std::vector<std::string> words(const std::string& s)
{
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}
}  // namespace

// ---------------------------------------------------------------------------------------
namespace
{
const hmcl::common::TEnumName<HapticMode> kModeNames[] = {{HapticMode::Geometry, "HL-G"},
                                                          {HapticMode::GeometryClass, "HL-GC"},
                                                          {HapticMode::Class, "HL-C"}};
const hmcl::common::TEnumName<ClassVariant> kVariantNames[] = {{ClassVariant::Argmax, "argmax"},
                                                               {ClassVariant::Soft, "soft"}};
}  // namespace

HapticMode parseHapticMode(const std::string& s, const std::string& where)
{
  return hmcl::common::enumValue(s, kModeNames, "mode", where);
}

const char* toString(HapticMode m)
{
  return hmcl::common::enumName(m, kModeNames);
}

void TClassLikelihoodOptions::loadFromConfigFile(const mrpt::config::CConfigFileBase& c,
                                                 const std::string& s)
{
  const std::string where = "file " + hmcl::common::configFileName(c) + ", section [" + s + "]";
  hmcl::common::checkKnownKeys(c, s, {"mode", "variant", "sigma_c", "rho_c", "outside_likelihood"});
  mode = parseHapticMode(c.read_string(s, "mode", toString(mode)), where);
  variant = hmcl::common::enumValue(
      c.read_string(s, "variant", hmcl::common::enumName(variant, kVariantNames)), kVariantNames,
      "variant", where);
  sigma_c = hmcl::common::readDoubleInRange(c, s, "sigma_c", sigma_c, 1e-4, 100.0);
  // the floor defaults to N(3 sigma_c) for the sigma_c given
  const double floor3 = kInvSqrt2Pi / sigma_c * std::exp(-4.5);
  rho_c = hmcl::common::readDoubleInRange(c, s, "rho_c", c.keyExists(s, "sigma_c") ? floor3 : rho_c,
                                          0.0, 1e9);
  outside_likelihood = hmcl::common::readDoubleInRange(c, s, "outside_likelihood", rho_c, 0.0, 1e9);
}

void TClassLikelihoodOptions::dumpToTextStream(std::ostream& o) const
{
  o << "  mode               = " << toString(mode) << "\n"
    << "  variant            = " << hmcl::common::enumName(variant, kVariantNames) << "\n"
    << "  sigma_c            = " << sigma_c << " m\n"
    << "  rho_c              = " << rho_c << " 1/m (per-foot class likelihood floor)\n"
    << "  outside_likelihood = " << outside_likelihood << " 1/m\n";
}

double TClassLikelihoodOptions::classLikelihood(double dist) const
{
  if (dist > floorRadius()) return 0.0;
  const double u = dist / sigma_c;
  return kInvSqrt2Pi / sigma_c * std::exp(-0.5 * u * u);
}

double TClassLikelihoodOptions::floorRadius() const
{
  const double peak = kInvSqrt2Pi / sigma_c;
  if (!(rho_c > 0)) return std::numeric_limits<double>::infinity();
  if (rho_c >= peak) return 0.0;
  return sigma_c * std::sqrt(2.0 * std::log(peak / rho_c));
}

namespace
{
/** Throws unless `o` suits a tiled class map of `resolution`: its distances reach only as
 *  far as the floor, so it needs a floor rho_c > 0, at most 1000 cells away. */
void requireFloorForTiles(const TClassLikelihoodOptions& o, double resolution)
{
  const double R = o.floorRadius();
  if (!std::isfinite(R))
    throw std::runtime_error(
        "CTerrainClassGridMap: a tiled class map needs a class likelihood floor rho_c > 0 (its "
        "distances reach only as far as the floor)");
  if (R / resolution > 1000)
    throw std::runtime_error("CTerrainClassGridMap: a class floor radius of " + std::to_string(R) +
                             " m is more than 1000 cells");
}
}  // namespace

// ---------------------------------------------------------------------------------------
CTerrainClassGridMap::TMapDefinition::TMapDefinition() = default;

void CTerrainClassGridMap::TMapDefinition::loadFromConfigFile_map_specific(
    const mrpt::config::CConfigFileBase& src, const std::string& prefix)
{
  const std::string sc = prefix + "_creationOpts";
  const std::string where = "file " + hmcl::common::configFileName(src) + ", section [" + sc + "]";
  hmcl::common::checkKnownKeys(
      src, sc,
      {"file", "layout", "class_file", "classes", "class_colors", "resolution", "x_min", "y_min",
       "height_scale", "height_offset", "unknown_value", "enableSaveAs3DObject",
       "enableObservationLikelihood", "enableObservationInsertion"});
  hmcl::common::requireKey(src, sc, "file");
  const std::string base = hmcl::common::configBaseDir(src);
  file = hmcl::common::resolvePath(base, src.read_string(sc, "file", ""));
  layout = readLayoutKey(src, sc, file);
  likelihoodOpts.loadFromConfigFile(src, prefix + "_likelihoodOpts");
  classLikelihoodOpts.loadFromConfigFile(src, prefix + "_classLikelihoodOpts");
  if (isHmapFile(file)) return;  // the file holds the grid, the classes and their colours
  for (const char* k : {"class_file", "classes"}) hmcl::common::requireKey(src, sc, k);
  class_file = hmcl::common::resolvePath(base, src.read_string(sc, "class_file", ""));
  classes = words(src.read_string(sc, "classes", ""));
  if (classes.empty() || classes.size() > 250)
    throw std::runtime_error(where + ": key 'classes' needs 1 to 250 names");
  for (std::size_t i = 0; i < classes.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (classes[i] == classes[j])
        throw std::runtime_error(where + ": class '" + classes[i] + "' listed twice");
  const auto cols = words(src.read_string(sc, "class_colors", ""));
  class_colors.clear();
  if (cols.empty())
    for (std::size_t i = 0; i < classes.size(); ++i) class_colors.push_back(defaultColor(i));
  else if (cols.size() != classes.size())
    throw std::runtime_error(where + ": 'class_colors' has " + std::to_string(cols.size()) +
                             " colours for " + std::to_string(classes.size()) + " classes");
  else
    for (const auto& c : cols) class_colors.push_back(parseColor(c, where));
  for (std::size_t i = 0; i < class_colors.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (class_colors[i] == class_colors[j])
        throw std::runtime_error(where + ": classes '" + classes[j] + "' and '" + classes[i] +
                                 "' have the same colour");
  readGridKeys(src, sc, resolution, x_min, y_min, image);
}

void CTerrainClassGridMap::TMapDefinition::dumpToTextStream_map_specific(std::ostream& o) const
{
  o << "  file               = " << file << "\n"
    << "  class_file         = " << class_file << "\n"
    << "  classes            =";
  for (std::size_t i = 0; i < classes.size(); ++i)
    o << " " << classes[i] << "(" << hex(class_colors[i]) << ")";
  o << "\n  resolution         = " << resolution << " m\n"
    << "  x_min, y_min       = " << x_min << ", " << y_min << " m\n";
  likelihoodOpts.dumpToTextStream(o);
  classLikelihoodOpts.dumpToTextStream(o);
}

mrpt::maps::CMetricMap* CTerrainClassGridMap::internal_CreateFromMapDefinition(
    const mrpt::maps::TMetricMapInitializer& def_)
{
  const auto& def = dynamic_cast<const CTerrainClassGridMap::TMapDefinition&>(def_);
  auto m = std::make_unique<CTerrainClassGridMap>();
  const bool hmap = isHmapFile(def.file);
  if (hmap)
    m->loadFromHmap(def.file);
  else
  {
    m->classOptions = def.classLikelihoodOpts;
    m->loadHeights(def.file, def.resolution, def.x_min, def.y_min, def.image, def.likelihoodOpts);
    m->loadClassPNG(def.class_file, def.classes, def.class_colors);
  }
  m->classOptions = def.classLikelihoodOpts;
  m->finishLoad(def.likelihoodOpts, def.layout, !hmap);
  if (m->isTiled()) m->ensurePalette();
  return m.release();
}

// ---------------------------------------------------------------------------------------
CTerrainClassGridMap::CTerrainClassGridMap(double xMin, double yMin, double resolution,
                                           std::size_t nx, std::size_t ny,
                                           std::vector<std::string> classes, uint8_t cls)
    : CElevationGridMap(xMin, yMin, resolution, nx, ny)
{
  m_classes = std::move(classes);
  for (std::size_t i = 0; i < m_classes.size(); ++i) m_colors.push_back(defaultColor(i));
  setClassLayer(std::vector<uint8_t>(nx * ny, cls));
}

std::array<uint8_t, 3> CTerrainClassGridMap::parseColor(const std::string& s,
                                                        const std::string& where)
{
  std::string h = s;
  if (!h.empty() && h[0] == '#') h = h.substr(1);
  if (h.size() != 6 || h.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos)
    throw std::runtime_error(where + ": colour '" + s + "' is not a hex RGB like ff8000");
  const unsigned long v = std::stoul(h, nullptr, 16);
  return {uint8_t(v >> 16), uint8_t((v >> 8) & 0xff), uint8_t(v & 0xff)};
}

std::array<uint8_t, 3> CTerrainClassGridMap::defaultColor(std::size_t i)
{
  // matplotlib's tab10
  static const std::array<uint8_t, 3> k[10] = {
      {{0x1f, 0x77, 0xb4}}, {{0xff, 0x7f, 0x0e}}, {{0x2c, 0xa0, 0x2c}}, {{0xd6, 0x27, 0x28}},
      {{0x94, 0x67, 0xbd}}, {{0x8c, 0x56, 0x4b}}, {{0xe3, 0x77, 0xc2}}, {{0x7f, 0x7f, 0x7f}},
      {{0xbc, 0xbd, 0x22}}, {{0x17, 0xbe, 0xcf}}};
  auto c = k[i % 10];
  if (i >= 10) c[0] = uint8_t(c[0] ^ uint8_t(17 * (i / 10)));  // keep colours distinct
  return c;
}

void CTerrainClassGridMap::setColors(std::vector<std::array<uint8_t, 3>> c)
{
  if (c.size() != m_classes.size())
    throw std::invalid_argument("CTerrainClassGridMap: one colour per class needed");
  m_colors = std::move(c);
}

void CTerrainClassGridMap::setElevation(const CElevationGridMap& e)
{
  if (e.sizeX() != sizeX() || e.sizeY() != sizeY())
    throw std::invalid_argument("CTerrainClassGridMap: elevation grid of a different size");
  for (std::size_t iy = 0; iy < sizeY(); ++iy)
    for (std::size_t ix = 0; ix < sizeX(); ++ix) cell(ix, iy) = e.cell(ix, iy);
}

void CTerrainClassGridMap::setClassLayer(const std::vector<uint8_t>& cls)
{
  if (isTiled())
    throw std::logic_error("CTerrainClassGridMap: the class layer of a tiled map is read-only");
  if (cls.size() != sizeX() * sizeY())
    throw std::invalid_argument("CTerrainClassGridMap: class layer of the wrong size");
  for (uint8_t c : cls)
    if (c != kNoClass && c >= m_classes.size())
      throw std::invalid_argument("CTerrainClassGridMap: class index out of range");
  m_cls = cls;
  computeDistanceTransforms();
}

void CTerrainClassGridMap::computeDistanceTransforms()
{
  {
    std::lock_guard<std::mutex> lock(m_lik.m);
    m_lik.sigma = -1;  // the likelihood table follows the new layer at its next use
  }
  const int nx = int(sizeX()), ny = int(sizeY());
  m_dist.assign(m_classes.size(), {});
  for (std::size_t c = 0; c < m_classes.size(); ++c)
  {
    // zero pixels are the cells of class c: the transform gives each cell's distance
    // (exact Euclidean, in cells) to the nearest of them
    cv::Mat notC(ny, nx, CV_8U);
    bool present = false;
    for (int iy = 0; iy < ny; ++iy)
      for (int ix = 0; ix < nx; ++ix)
      {
        const bool isC = m_cls[std::size_t(iy) * std::size_t(nx) + std::size_t(ix)] == c;
        notC.at<uint8_t>(iy, ix) = isC ? 0 : 1;
        present |= isC;
      }
    auto& d = m_dist[c];
    if (!present)
    {
      d.assign(m_cls.size(), std::numeric_limits<float>::infinity());
      continue;
    }
    cv::Mat dist;
    cv::distanceTransform(notC, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
    d.resize(m_cls.size());
    const float res = float(resolution());
    for (int iy = 0; iy < ny; ++iy)
      for (int ix = 0; ix < nx; ++ix)
        d[std::size_t(iy) * std::size_t(nx) + std::size_t(ix)] = dist.at<float>(iy, ix) * res;
  }
}

int CTerrainClassGridMap::classAt(double x, double y) const
{
  if (!hasClasses()) return -1;
  if (isTiled()) ensurePalette();
  const long ix = std::lround((x - xMin()) / resolution());
  const long iy = std::lround((y - yMin()) / resolution());
  if (ix < 0 || iy < 0 || ix >= long(sizeX()) || iy >= long(sizeY())) return -1;
  const uint8_t c = classCell(std::size_t(ix), std::size_t(iy));
  return c == kNoClass ? -1 : int(c);
}

double CTerrainClassGridMap::distanceToClass(double x, double y, std::size_t c) const
{
  if (c >= m_classes.size() || !hasClasses()) return std::numeric_limits<double>::infinity();
  const long ix = std::lround((x - xMin()) / resolution());
  const long iy = std::lround((y - yMin()) / resolution());
  if (ix < 0 || iy < 0 || ix >= long(sizeX()) || iy >= long(sizeY()))
    return std::numeric_limits<double>::infinity();
  if (isTiled())
  {
    ensurePalette();
    return m_pal.dist[std::size_t(tiles()->paletteEntry(ix, iy)) * m_classes.size() + c];
  }
  return m_dist[c][std::size_t(iy) * sizeX() + std::size_t(ix)];
}

void CTerrainClassGridMap::makeTiled()
{
  if (isTiled()) return;
  requireFloorForTiles(classOptions, resolution());
  const long nx = long(sizeX()), ny = long(sizeY());
  const std::vector<float>& z = data();
  const auto cls = std::move(m_cls);
  constexpr int T = GridTiles::kTile;
  m_tiles = GridTiles::build(
      nx, ny,
      [&](long tx, long ty)
      {
        for (long iy = ty * T; iy < std::min(ny, (ty + 1) * T); ++iy)
          for (long ix = tx * T; ix < std::min(nx, (tx + 1) * T); ++ix)
          {
            const std::size_t k = std::size_t(iy * nx + ix);
            if (z[k] == z[k] || cls[k] != kNoClass) return true;
          }
        return false;
      },
      [&](long ix, long iy) { return z[std::size_t(iy * nx + ix)]; });
  dropDenseHeights();
  m_cls = {};
  m_dist = {};
  m_lik = TLikTable();
  m_pal = TPalette();
  buildPalette([&](long ix, long iy) { return cls[std::size_t(iy * nx + ix)]; });
}

void CTerrainClassGridMap::setTiles(double xMin, double yMin, double resolution, GridTiles tiles,
                                    std::vector<std::string> classes,
                                    const std::function<uint8_t(long, long)>& cls)
{
  if (classes.empty() || classes.size() > 250)
    throw std::invalid_argument("CTerrainClassGridMap: 1 to 250 classes needed");
  CElevationGridMap::setTiles(xMin, yMin, resolution, std::move(tiles));
  m_classes = std::move(classes);
  m_colors.clear();
  for (std::size_t i = 0; i < m_classes.size(); ++i) m_colors.push_back(defaultColor(i));
  m_cls = {};
  m_dist = {};
  m_lik = TLikTable();
  m_pal = TPalette();
  buildPalette(cls);
}

void CTerrainClassGridMap::makeDense()
{
  if (!isTiled()) return;
  ensurePalette();
  std::vector<uint8_t> cls(sizeX() * sizeY());
  for (std::size_t iy = 0; iy < sizeY(); ++iy)
    for (std::size_t ix = 0; ix < sizeX(); ++ix) cls[iy * sizeX() + ix] = classCell(ix, iy);
  CElevationGridMap::makeDense();
  m_pal = TPalette();
  setClassLayer(cls);
}

std::size_t CTerrainClassGridMap::gridBytes() const
{
  std::size_t b = CElevationGridMap::gridBytes();
  if (isTiled())
    return b + m_pal.cls.size() + (m_pal.dist.size() + m_pal.lik.size()) * sizeof(float);
  b += m_cls.size() + m_lik.v.size() * sizeof(float);
  for (const auto& d : m_dist) b += d.size() * sizeof(float);
  return b;
}

void CTerrainClassGridMap::ensurePalette() const
{
  std::lock_guard<std::mutex> lock(m_pal.m);
  constexpr int T = GridTiles::kTile, S = GridTiles::kShift;
  const GridTiles& t = *tiles();
  // tiles replaced under the palette (clear(), the heights set anew): no class anywhere
  const bool indexed = t.palette().base.size() == t.storedTiles() + 1;
  if (indexed && m_pal.pending.empty() && m_pal.sigma == classOptions.sigma_c &&
      m_pal.rho == classOptions.rho_c)
    return;
  if (!indexed && m_pal.pending.empty()) return buildPalette([](long, long) { return kNoClass; });
  if (!m_pal.pending.empty())
  {
    const auto& pending = m_pal.pending;  // cleared once the palette is built from it
    buildPalette(
        [&](long ix, long iy)
        {
          const std::size_t s = std::size_t(t.slotOf(ix >> S, iy >> S));
          return pending[(s - 1) * T * T + std::size_t((iy & (T - 1)) * T + (ix & (T - 1)))];
        });
    m_pal.pending.clear();
    return;
  }
  const std::vector<uint8_t> oldCls = m_pal.cls;
  const GridTiles::TPaletteIndex oldIndex = t.palette();
  buildPalette(
      [&](long ix, long iy)
      {
        const std::size_t s = std::size_t(t.slotOf(ix >> S, iy >> S));
        return oldCls[oldIndex.entries[oldIndex.base[s] +
                                       oldIndex.local[s * T * T + std::size_t((iy & (T - 1)) * T +
                                                                              (ix & (T - 1)))]]];
      });
}

void CTerrainClassGridMap::buildPalette(const std::function<uint8_t(long, long)>& clsOf) const
{
  constexpr int T = GridTiles::kTile;
  GridTiles& tiles = const_cast<GridTiles&>(*m_tiles);  // the palette is derived data
  requireFloorForTiles(classOptions, resolution());
  const double R = classOptions.floorRadius();
  const std::size_t K = m_classes.size();
  const long nx = long(sizeX()), ny = long(sizeY());
  const int m = int(std::ceil(R / resolution())) + 1;  // window margin [cells]
  const int W = T + 2 * m;
  const float res = float(resolution());
  const float inf = std::numeric_limits<float>::infinity();
  // built aside, and taken only once complete (an error leaves the map as it was)
  struct
  {
    std::vector<uint8_t> cls;
    std::vector<float> dist;
  } P;
  P.cls.assign(1, kNoClass);
  P.dist.assign(K, inf);
  std::unordered_map<std::string, uint32_t> index;
  const auto entry = [&](const float* rec) -> uint32_t
  {
    // rec = class, then K distances
    if (rec[0] == float(kNoClass)) return 0;
    std::string key(reinterpret_cast<const char*>(rec), (K + 1) * sizeof(float));
    const auto it = index.find(key);
    if (it != index.end()) return it->second;
    if (P.cls.size() >= 0x7fffffffu)
      throw std::runtime_error("CTerrainClassGridMap: more than 2^31 class neighbourhoods");
    const uint32_t e = uint32_t(P.cls.size());
    P.cls.push_back(uint8_t(rec[0]));
    P.dist.insert(P.dist.end(), rec + 1, rec + 1 + K);
    index.emplace(std::move(key), e);
    return e;
  };
  const long ntx = tiles.ntx(), nty = tiles.nty();
  std::vector<long> stored;  // tile numbers, in slot order
  for (long ty = 0; ty < nty; ++ty)
    for (long tx = 0; tx < ntx; ++tx)
      if (tiles.stored(tx, ty)) stored.push_back(ty * ntx + tx);
  GridTiles::TPaletteIndex pal;
  pal.local.assign((stored.size() + 1) * std::size_t(T * T) + GridTiles::kLocalPadding, 0);
  pal.base.assign(stored.size() + 1, 0);
  pal.entries.assign(1, 0);    // slot 0: "no class"
  std::vector<uint32_t> list;  // a tile's entries
  const auto local = [&](uint32_t e)
  {
    const auto it = std::find(list.begin(), list.end(), e);
    if (it != list.end()) return uint8_t(it - list.begin());
    list.push_back(e);
    return uint8_t(list.size() - 1);
  };
  constexpr std::size_t kChunk = 1024;
  const std::size_t R1 = K + 1;
  std::vector<float> rec(kChunk * T * T * R1);
  std::vector<int> uniform(kChunk);   // a window of one class value: that value, else -1
  std::atomic<bool> badClass{false};  // no exception may leave the parallel loop
  for (std::size_t c0 = 0; c0 < stored.size(); c0 += kChunk)
  {
    const long nc = long(std::min(kChunk, stored.size() - c0));
#pragma omp parallel for schedule(dynamic, 8)
    for (long i = 0; i < nc; ++i)
    {
      const long tx = stored[c0 + std::size_t(i)] % ntx, ty = stored[c0 + std::size_t(i)] / ntx;
      // the classes of the tile and of its margin (kNoClass beyond the grid or stored tiles)
      cv::Mat win(W, W, CV_8U);
      for (int r = 0; r < W; ++r)
        for (int c = 0; c < W; ++c)
        {
          const long ix = tx * T - m + c, iy = ty * T - m + r;
          const bool in = ix >= 0 && iy >= 0 && ix < nx && iy < ny &&
                          tiles.stored(ix >> GridTiles::kShift, iy >> GridTiles::kShift);
          uint8_t v = in ? clsOf(ix, iy) : kNoClass;
          if (v != kNoClass && v >= K) badClass = true, v = kNoClass;
          win.at<uint8_t>(r, c) = v;
        }
      // at most one class in the window (unclassified cells aside): each cell is that class
      // at distance 0 from itself and beyond the floor from any other, or unclassified
      int only = -1;
      bool several = false;
      for (int j = 0; j < W * W && !several; ++j)
      {
        const int v = win.data[j];
        if (v == kNoClass || v == only) continue;
        several = only >= 0;
        only = v;
      }
      uniform[std::size_t(i)] = several ? -1 : (only < 0 ? int(kNoClass) : only);
      float* out = rec.data() + std::size_t(i) * T * T * R1;
      if (!several)
      {
        for (int j = 0; j < T * T; ++j)
          out[std::size_t(j) * R1] = float(win.at<uint8_t>(m + j / T, m + j % T));
        continue;
      }
      for (int j = 0; j < T * T; ++j)
      {
        out[std::size_t(j) * R1] = float(win.at<uint8_t>(m + j / T, m + j % T));
        for (std::size_t c = 0; c < K; ++c) out[std::size_t(j) * R1 + 1 + c] = inf;
      }
      for (std::size_t c = 0; c < K; ++c)
      {
        const cv::Mat notC = win != uint8_t(c);  // 0 on the cells of class c
        if (cv::countNonZero(notC) == W * W) continue;
        cv::Mat d;
        cv::distanceTransform(notC / 255, d, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
        for (int j = 0; j < T * T; ++j)
        {
          const float v = d.at<float>(m + j / T, m + j % T) * res;  // as the dense layout's
          out[std::size_t(j) * R1 + 1 + c] = double(v) > R ? inf : v;
        }
      }
    }
    if (badClass) throw std::invalid_argument("CTerrainClassGridMap: class index out of range");
    // entries in slot order: the palette does not depend on the threads
    for (long i = 0; i < nc; ++i)
    {
      const std::size_t slot = c0 + std::size_t(i) + 1;
      uint8_t* p = pal.local.data() + slot * std::size_t(T * T);
      const int u = uniform[std::size_t(i)];
      const float* r = rec.data() + std::size_t(i) * T * T * R1;
      list.clear();
      if (u >= 0)
      {
        // one class c (or none): the entry of c alone, unclassified cells 0
        std::vector<float> one(R1, inf);
        one[0] = float(u);
        if (u != kNoClass) one[1 + std::size_t(u)] = 0.0f;
        const uint32_t e = entry(one.data());
        for (int j = 0; j < T * T; ++j)
          p[j] = local(r[std::size_t(j) * R1] == float(kNoClass) ? 0 : e);
      }
      else
        for (int j = 0; j < T * T; ++j) p[j] = local(entry(r + std::size_t(j) * R1));
      pal.base[slot] = uint32_t(pal.entries.size());
      pal.entries.insert(pal.entries.end(), list.begin(), list.end());
    }
  }
  std::vector<float> lik(P.dist.size());
  for (std::size_t k = 0; k < P.dist.size(); ++k)
    lik[k] = float(classOptions.classLikelihood(P.dist[k]));
  tiles.setPalette(std::move(pal));
  m_pal.cls = std::move(P.cls);
  m_pal.dist = std::move(P.dist);
  m_pal.lik = std::move(lik);
  m_pal.sigma = classOptions.sigma_c;
  m_pal.rho = classOptions.rho_c;
}

std::vector<int> CTerrainClassGridMap::classIndexMap(
    const hmcl::obs::CObservationTerrainClass& o) const
{
  if (o.classNames == m_classes) return {};
  std::vector<int> toMap(o.classNames.size(), -1);
  for (std::size_t i = 0; i < o.classNames.size(); ++i)
    for (std::size_t j = 0; j < m_classes.size(); ++j)
      if (o.classNames[i] == m_classes[j]) toMap[i] = int(j);
  return toMap;
}

double CTerrainClassGridMap::classWeights(const std::vector<float>& p,
                                          const std::vector<int>& toMap, double* w) const
{
  const bool identity = toMap.empty();
  const std::size_t known = identity ? m_classes.size() : toMap.size();
  const auto mapped = [&](std::size_t i) { return identity ? int(i) : toMap[i]; };
  std::fill(w, w + m_classes.size(), 0.0);
  if (classOptions.variant == ClassVariant::Argmax)
  {
    const std::size_t best = std::size_t(std::max_element(p.begin(), p.end()) - p.begin());
    const int c = best < known ? mapped(best) : -1;
    if (c < 0) return classOptions.rho_c;  // a class the map cannot place: the floor
    w[c] = 1.0;
    return 0.0;
  }
  double placed = 0;
  for (std::size_t i = 0; i < p.size() && i < known; ++i)
    if (mapped(i) >= 0)
    {
      w[mapped(i)] += double(p[i]);
      placed += p[i];
    }
  return (1.0 - placed) * classOptions.rho_c;
}

double CTerrainClassGridMap::footClassLogLikelihood(const std::vector<float>& p,
                                                    const std::vector<int>& toMap, double gx,
                                                    double gy) const
{
  const auto& opt = classOptions;
  double l = opt.outside_likelihood;
  if (classAt(gx, gy) >= 0)
  {
    double w[256];
    l = classWeights(p, toMap, w);
    for (std::size_t c = 0; c < m_classes.size(); ++c)
      if (w[c] != 0) l += w[c] * opt.classLikelihood(distanceToClass(gx, gy, c));
  }
  return std::log(std::max(opt.rho_c, std::max(l, 1e-300)));
}

bool CTerrainClassGridMap::samplePoses(const mrpt::obs::CObservation& obs,
                                       const TPoseRegion& region, std::size_t n, uint64_t seed,
                                       double* x, double* y, double* yaw, double* logq) const
{
  if (!IS_CLASS(obs, hmcl::obs::CObservationTerrainClass))
    return CElevationGridMap::samplePoses(obs, region, n, seed, x, y, yaw, logq);
  if (classOptions.mode == HapticMode::Geometry || !hasClasses()) return false;
  const auto& o = static_cast<const hmcl::obs::CObservationTerrainClass&>(obs);
  const auto toMap = classIndexMap(o);
  const std::size_t K = m_classes.size();
  // the feet with an estimate: their positions in the base frame, their class weights
  struct Foot
  {
    double px, py;
    std::vector<double> p;  ///< over the map's classes: (1 - eps) p(c) + eps / K
  };
  std::vector<Foot> feet;
  constexpr double kEps = 0.1;
  for (std::size_t f = 0; f < hmcl::obs::kNumFeet; ++f)
  {
    if (o.probabilities[f].empty()) continue;
    Foot ft;
    const auto& q = o.footPositions[f];
    double gz;
    o.sensorPose.composePoint(q.x, q.y, q.z, ft.px, ft.py, gz);
    ft.p.assign(K, kEps / double(K));
    for (std::size_t i = 0; i < o.probabilities[f].size(); ++i)
    {
      const int c = toMap.empty() ? int(i) : toMap[i];
      if (c >= 0 && std::size_t(c) < K) ft.p[std::size_t(c)] += (1 - kEps) * o.probabilities[f][i];
    }
    feet.push_back(std::move(ft));
  }
  if (feet.empty()) return false;
  // the cells of each class within the region
  const double res = resolution();
  const long ix0 = std::max(0L, long(std::ceil((region.x0 - xMin()) / res - 0.5)));
  const long ix1 = std::min(long(sizeX()) - 1, long(std::floor((region.x1 - xMin()) / res + 0.5)));
  const long iy0 = std::max(0L, long(std::ceil((region.y0 - yMin()) / res - 0.5)));
  const long iy1 = std::min(long(sizeY()) - 1, long(std::floor((region.y1 - yMin()) / res + 0.5)));
  if (ix0 > ix1 || iy0 > iy1) return false;
  std::vector<std::vector<uint32_t>> cells(K);
  for (long iy = iy0; iy <= iy1; ++iy)
    for (long ix = ix0; ix <= ix1; ++ix)
    {
      const uint8_t c = classCell(std::size_t(ix), std::size_t(iy));
      if (c < K) cells[c].push_back(uint32_t((iy - iy0) * (ix1 - ix0 + 1) + (ix - ix0)));
    }
  // classes without cells here drop out of every foot's weights
  for (auto& ft : feet)
  {
    double s = 0;
    for (std::size_t c = 0; c < K; ++c) s += cells[c].empty() ? (ft.p[c] = 0) : ft.p[c];
    if (s <= 0) return false;
    for (double& v : ft.p) v /= s;
  }
  const long wx = ix1 - ix0 + 1;
  const double cellArea = res * res;
  mrpt::random::CRandomGenerator rng(uint32_t(hmcl::kernels::mix64(seed ^ 0xc1a55u)));
  for (std::size_t i = 0; i < n; ++i)
  {
    const Foot& ft =
        feet[std::min(feet.size() - 1, std::size_t(rng.drawUniform(0, double(feet.size()))))];
    double u = rng.drawUniform(0, 1);
    std::size_t c = 0;
    while (c + 1 < K && (u -= ft.p[c]) > 0) ++c;
    while (cells[c].empty()) c = (c + 1) % K;  // u past the last weight by rounding
    const auto& list = cells[c];
    const uint32_t k =
        list[std::min(list.size() - 1, std::size_t(rng.drawUniform(0, double(list.size()))))];
    const double fx = xMin() + double(ix0 + long(k) % wx) * res + rng.drawUniform(-0.5, 0.5) * res;
    const double fy = yMin() + double(iy0 + long(k) / wx) * res + rng.drawUniform(-0.5, 0.5) * res;
    yaw[i] = rng.drawUniform(-M_PI, M_PI);
    const double cy = std::cos(yaw[i]), sy = std::sin(yaw[i]);
    x[i] = fx - (cy * ft.px - sy * ft.py);
    y[i] = fy - (sy * ft.px + cy * ft.py);
    // the density of the mixture over the feet at this pose
    double q = 0;
    for (const auto& g : feet)
    {
      const int cg = classAt(x[i] + cy * g.px - sy * g.py, y[i] + sy * g.px + cy * g.py);
      if (cg >= 0) q += g.p[std::size_t(cg)] / (double(cells[std::size_t(cg)].size()) * cellArea);
    }
    logq[i] = std::log(std::max(q, 1e-300) / double(feet.size()) / (2 * M_PI));
  }
  return true;
}

double CTerrainClassGridMap::terrainClassLogLikelihood(const hmcl::obs::CObservationTerrainClass& o,
                                                       const mrpt::poses::CPose3D& robotPose) const
{
  if (classOptions.mode == HapticMode::Geometry || !hasClasses()) return 0.0;
  const auto toMap = classIndexMap(o);
  const mrpt::poses::CPose3D sensorPose =
      isIdentityPose(o.sensorPose) ? robotPose : robotPose + o.sensorPose;
  double logLik = 0;
  for (std::size_t f = 0; f < hmcl::obs::kNumFeet; ++f)
  {
    if (o.probabilities[f].empty()) continue;
    double gx, gy, gz;
    const auto& q = o.footPositions[f];
    sensorPose.composePoint(q.x, q.y, q.z, gx, gy, gz);
    logLik += footClassLogLikelihood(o.probabilities[f], toMap, gx, gy);
  }
  return logLik;
}

const std::vector<float>& CTerrainClassGridMap::likelihoodTable() const
{
  std::lock_guard<std::mutex> lock(m_lik.m);
  const std::size_t K = m_classes.size(), cells = m_cls.size();
  if (!(m_lik.sigma == classOptions.sigma_c && m_lik.rho == classOptions.rho_c &&
        m_lik.v.size() == K * cells))
  {
    m_lik.v.resize(K * cells);
    for (std::size_t cell = 0; cell < cells; ++cell)
      for (std::size_t c = 0; c < K; ++c)
        m_lik.v[cell * K + c] = float(classOptions.classLikelihood(m_dist[c][cell]));
    m_lik.sigma = classOptions.sigma_c;
    m_lik.rho = classOptions.rho_c;
  }
  return m_lik.v;
}

namespace
{
/** The farthest a foot of `k` is from the base [m]. */
double footReach(const hmcl::kernels::TClassParams& k)
{
  double reach = 0;
  for (int j = 0; j < k.nfeet; ++j)
    reach = std::max(
        reach, std::sqrt(k.p[j][0] * k.p[j][0] + k.p[j][1] * k.p[j][1] + k.p[j][2] * k.p[j][2]));
  return reach;
}

/** The class likelihood of one prepared estimate: the kernel's parameters, the class
 *  weights they point to, and the step's memo. */
class ClassBatch : public IBatchLikelihood::Batch
{
 public:
  hmcl::kernels::TClassParams k;
  double w[hmcl::obs::kNumFeet][256];  ///< per foot: the first K entries are used
  std::shared_ptr<const void> hold;    ///< a tiled map's window of palette entries
  /** The step's memo (k.memo): log l per entry and foot estimate, shared by the threads
   *  weighing the step's chunks; zeroed, so that nothing in it is taken as computed. */
  std::unique_ptr<uint64_t[]> memo;
  void makeMemo(std::size_t n)
  {
    memo.reset(new uint64_t[std::max<std::size_t>(1, n)]());
    k.memo = memo.get();
  }

  void addLogLikelihood(const TPoseBatch& P, double* out) const override
  {
    hmcl::kernels::classLogLikelihood(k, P, out);
  }
};
}  // namespace

std::unique_ptr<const IBatchLikelihood::Batch> CTerrainClassGridMap::prepareBatch(
    const mrpt::obs::CObservation& obs) const
{
  return prepareClass(obs, nullptr);
}

std::unique_ptr<const IBatchLikelihood::Batch> CTerrainClassGridMap::prepareBatchIn(
    const mrpt::obs::CObservation& obs, const TPoseRegion& region) const
{
  return prepareClass(obs, &region);
}

std::unique_ptr<const IBatchLikelihood::Batch> CTerrainClassGridMap::prepareClass(
    const mrpt::obs::CObservation& obs, const TPoseRegion* r) const
{
  if (IS_CLASS(obs, hmcl::obs::CObservationFootContacts))
    return providesGeometry() ? prepareElevation(obs, r) : constantBatch(0.0);
  if (!IS_CLASS(obs, hmcl::obs::CObservationTerrainClass)) return nullptr;
  const auto& o = static_cast<const hmcl::obs::CObservationTerrainClass&>(obs);
  if (classOptions.mode == HapticMode::Geometry || !hasClasses()) return constantBatch(0.0);
  const auto toMap = classIndexMap(o);
  auto b = std::make_unique<ClassBatch>();
  auto& k = b->k;
  k.K = int(m_classes.size());
  k.nx = long(sizeX()), k.ny = long(sizeY());
  k.xMin = xMin(), k.yMin = yMin(), k.res = resolution();
  k.rho = classOptions.rho_c;
  k.outsideLik = classOptions.outside_likelihood;
  // per foot with an estimate: its position in the robot frame and the class weights
  // (k.epoch: the tags of its memo entries)
  for (std::size_t f = 0; f < hmcl::obs::kNumFeet; ++f)
  {
    const auto& p = o.probabilities[f];
    if (p.empty()) continue;
    const int j = k.nfeet++;
    const auto& q = o.footPositions[f];
    o.sensorPose.composePoint(q.x, q.y, q.z, k.p[j][0], k.p[j][1], k.p[j][2]);
    k.w0[j] = classWeights(p, toMap, b->w[j]);
    k.w[j] = b->w[j];
  }
  if (isTiled())
  {
    // per palette entry what the dense layout has per cell: classes, likelihoods, memo
    ensurePalette();
    std::lock_guard<std::mutex> lock(m_pal.m);
    k.tiles = &tiles()->view();
    k.lik = m_pal.lik.data();
    k.cls = m_pal.cls.data();
    b->makeMemo(m_pal.cls.size());
    if (r)
    {
      // a dense window of the palette entries where the feet can reach
      const double reach = footReach(k);
      const GridTiles& t = *tiles();
      auto w = windowOver(m_entryWindow, r->x0 - reach, r->x1 + reach, r->y0 - reach, r->y1 + reach,
                          [&](long ix, long iy) { return t.paletteEntry(ix, iy); });
      if (w)
      {
        k.tiles = nullptr;
        k.window = w->v.data();
        k.nx = w->nx, k.ny = w->ny;
        k.xMin = xMin() + double(w->ix0) * resolution();
        k.yMin = yMin() + double(w->iy0) * resolution();
        b->hold = std::move(w);
      }
    }
    return b;
  }
  k.lik = likelihoodTable().data();
  static_assert(kNoClass == 255, "hmcl::kernels::TClassParams::cls marks no class by 255");
  k.cls = m_cls.data();
  // the memo over the cells the feet can reach from the region (the whole grid without one)
  k.memoX0 = 0, k.memoY0 = 0, k.memoNx = k.nx, k.memoNy = k.ny;
  if (r)
  {
    const double reach = footReach(k), res = resolution();
    const auto cellOf = [&](double v, double v0, long n)
    { return std::clamp(long(std::floor((v - v0) / res + 0.5)), 0L, n - 1); };
    k.memoX0 = cellOf(r->x0 - reach, k.xMin, k.nx);
    k.memoY0 = cellOf(r->y0 - reach, k.yMin, k.ny);
    k.memoNx = cellOf(r->x1 + reach, k.xMin, k.nx) - k.memoX0 + 1;
    k.memoNy = cellOf(r->y1 + reach, k.yMin, k.ny) - k.memoY0 + 1;
  }
  b->makeMemo(std::size_t(k.memoNx) * std::size_t(k.memoNy));
  return b;
}

bool CTerrainClassGridMap::internal_canComputeObservationLikelihood(
    const mrpt::obs::CObservation& obs) const
{
  if (IS_CLASS(obs, hmcl::obs::CObservationFootContacts)) return providesGeometry();
  if (IS_CLASS(obs, hmcl::obs::CObservationTerrainClass))
    return classOptions.mode != HapticMode::Geometry;
  return false;
}

double CTerrainClassGridMap::internal_computeObservationLikelihood(
    const mrpt::obs::CObservation& obs, const mrpt::poses::CPose3D& takenFrom) const
{
  if (IS_CLASS(obs, hmcl::obs::CObservationFootContacts))
    return providesGeometry()
               ? footContactsLogLikelihood(
                     static_cast<const hmcl::obs::CObservationFootContacts&>(obs), takenFrom)
               : 0.0;
  if (IS_CLASS(obs, hmcl::obs::CObservationTerrainClass))
    return terrainClassLogLikelihood(static_cast<const hmcl::obs::CObservationTerrainClass&>(obs),
                                     takenFrom);
  return 0.0;
}

// ---------------------------------------------------------------------------------------
void CTerrainClassGridMap::loadClassPNG(const std::string& file,
                                        const std::vector<std::string>& classes,
                                        const std::vector<std::array<uint8_t, 3>>& colors)
{
  if (colors.size() != classes.size())
    throw std::invalid_argument("CTerrainClassGridMap: one colour per class needed");
  if (!mrpt::system::fileExists(file))
    throw std::runtime_error("CTerrainClassGridMap: class image not found: '" + file + "'");
  const cv::Mat img = cv::imread(file, cv::IMREAD_COLOR);  // BGR
  if (img.empty())
    throw std::runtime_error("CTerrainClassGridMap: cannot decode image '" + file + "'");
  if (std::size_t(img.cols) != sizeX() || std::size_t(img.rows) != sizeY())
    throw std::runtime_error("CTerrainClassGridMap: class image '" + file + "' is " +
                             std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                             " pixels, the height image " + std::to_string(sizeX()) + "x" +
                             std::to_string(sizeY()));
  m_classes = classes;
  m_colors = colors;
  std::vector<uint8_t> cls(sizeX() * sizeY(), kNoClass);
  for (int r = 0; r < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c)
    {
      const auto& v = img.at<cv::Vec3b>(r, c);
      const std::array<uint8_t, 3> rgb = {v[2], v[1], v[0]};
      const auto it = std::find(colors.begin(), colors.end(), rgb);
      if (it == colors.end())
        throw std::runtime_error("CTerrainClassGridMap: '" + file + "', pixel (column " +
                                 std::to_string(c) + ", row " + std::to_string(r) +
                                 ") has colour " + hex(rgb) +
                                 ", which 'class_colors' does not name");
      cls[std::size_t(img.rows - 1 - r) * sizeX() + std::size_t(c)] = uint8_t(it - colors.begin());
    }
  setClassLayer(cls);
}

void CTerrainClassGridMap::saveClassPNG(const std::string& file) const
{
  cv::Mat img(int(sizeY()), int(sizeX()), CV_8UC3, cv::Scalar(0, 0, 0));
  for (std::size_t iy = 0; iy < sizeY(); ++iy)
    for (std::size_t ix = 0; ix < sizeX(); ++ix)
    {
      const uint8_t c = classCell(ix, iy);
      if (c == kNoClass) continue;
      const auto& k = m_colors[c];
      img.at<cv::Vec3b>(int(sizeY() - 1 - iy), int(ix)) = cv::Vec3b(k[2], k[1], k[0]);
    }
  if (!cv::imwrite(file, img))
    throw std::runtime_error("CTerrainClassGridMap: cannot write " + file);
}

void CTerrainClassGridMap::saveWithIni(const std::string& dir, const std::string& name,
                                       MapFormat format) const
{
  const bool hmap = format == MapFormat::Hmap;
  TImageParams p;
  if (hmap)
    saveTiledHmap(dir + "/" + name + ".hmap");
  else
  {
    p = saveToPNG(dir + "/" + name + ".png");
    saveClassPNG(dir + "/" + name + "_classes.png");
  }
  std::ofstream f(dir + "/" + name + ".ini");
  if (!f)
    throw std::runtime_error("CTerrainClassGridMap: cannot write " + dir + "/" + name + ".ini");
  f.precision(10);
  f << "# Prior class map Mc (2.5D heights + a terrain class per cell), written by haptic-mcl.\n"
    << (hmap ? "# The binary map format: grid, classes and colours, tiled, in " + name + ".hmap.\n"
             : "# Heights [m] = height_offset + PNG value * height_scale; row 0 of the PNGs is "
               "y max.\n")
    << "[MAPS]\nterrainClassGridMap_count = 1\n\n"
    << "[MAPS_terrainClassGridMap_00_creationOpts]\n";
  if (!hmap)
  {
    f << "class_file    = " << name << "_classes.png\n"
      << "classes       =";
    for (const auto& c : m_classes) f << " " << c;
    f << "\nclass_colors  =";
    for (const auto& c : m_colors) f << " " << hex(c);
    f << "\n";
  }
  writeGridKeys(f, name + (hmap ? ".hmap" : ".png"), hmap ? nullptr : &p,
                "[MAPS_terrainClassGridMap_00_likelihoodOpts]");
  f << "\n"
    << "[MAPS_terrainClassGridMap_00_classLikelihoodOpts]\n"
    << "mode    = " << toString(classOptions.mode) << "   // HL-G | HL-GC | HL-C\n"
    << "variant = " << hmcl::common::enumName(classOptions.variant, kVariantNames)
    << "   // soft | argmax (the paper's)\n"
    << "sigma_c = " << classOptions.sigma_c << "   // [m]\n";
}

void CTerrainClassGridMap::saveMetricMapRepresentationToFile(const std::string& prefix) const
{
  const std::string dir = mrpt::system::extractFileDirectory(prefix);
  saveWithIni(dir.empty() ? "." : dir, mrpt::system::extractFileName(prefix));
}

std::string CTerrainClassGridMap::asString() const
{
  std::ostringstream s;
  s << "CTerrainClassGridMap " << sizeX() << "x" << sizeY() << " cells @ " << resolution() << " m, "
    << m_classes.size() << " classes, mode " << toString(classOptions.mode);
  return s.str();
}

void CTerrainClassGridMap::getVisualizationInto(mrpt::opengl::CSetOfObjects& outObj) const
{
  if (!genericMapParams.enableSaveAs3DObject || !hasClasses()) return;
  auto pts = mrpt::opengl::CPointCloudColoured::Create();
  const std::size_t step = std::max<std::size_t>(1, std::size_t(0.04 / resolution()));
  for (std::size_t iy = 0; iy < sizeY(); iy += step)
    for (std::size_t ix = 0; ix < sizeX(); ix += step)
    {
      const uint8_t c = classCell(ix, iy);
      const auto k = c == kNoClass ? std::array<uint8_t, 3>{0, 0, 0} : m_colors[c];
      pts->push_back(float(xMin() + double(ix) * resolution()),
                     float(yMin() + double(iy) * resolution()), cell(ix, iy), k[0] / 255.f,
                     k[1] / 255.f, k[2] / 255.f);
    }
  outObj.insert(pts);
}

// ---------------------------------------------------------------------------------------
uint8_t CTerrainClassGridMap::serializeGetVersion() const
{
  return 1;
}

void CTerrainClassGridMap::serializeTo(mrpt::serialization::CArchive& out) const
{
  CElevationGridMap::serializeTo(out);
  out << uint8_t(classOptions.mode) << uint8_t(classOptions.variant) << classOptions.sigma_c
      << classOptions.rho_c << classOptions.outside_likelihood;
  out.WriteAs<uint32_t>(uint32_t(m_classes.size()));
  for (std::size_t i = 0; i < m_classes.size(); ++i)
    out << m_classes[i] << m_colors[i][0] << m_colors[i][1] << m_colors[i][2];
  if (isTiled())
  {
    // the class of each cell of the stored tiles, in slot order (the palette is rebuilt)
    ensurePalette();
    constexpr int T = GridTiles::kTile;
    const auto& pal = tiles()->palette();
    std::vector<uint8_t> cls(pal.local.size() - std::size_t(T * T) - GridTiles::kLocalPadding);
    for (std::size_t i = 0; i < cls.size(); ++i)
    {
      const std::size_t slot = i / (T * T) + 1;
      cls[i] = paletteClass(pal.entries[pal.base[slot] + pal.local[i + T * T]]);
    }
    out.WriteAs<uint64_t>(cls.size());
    out.WriteBuffer(cls.data(), cls.size());
    return;
  }
  out.WriteAs<uint64_t>(m_cls.size());
  if (!m_cls.empty()) out.WriteBuffer(m_cls.data(), m_cls.size());
}

void CTerrainClassGridMap::serializeFrom(mrpt::serialization::CArchive& in, uint8_t version)
{
  switch (version)
  {
    case 0:
    case 1:
    {
      CElevationGridMap::serializeFrom(in, version);
      uint8_t mode, variant;
      in >> mode >> variant >> classOptions.sigma_c >> classOptions.rho_c >>
          classOptions.outside_likelihood;
      // the ranges an ini file may give ([MAPS_..._classLikelihoodOpts]), and what a tiled
      // map needs of them
      const auto& o = classOptions;
      if (mode > 2 || variant > 1 || !(o.sigma_c >= 1e-4 && o.sigma_c <= 100) ||
          !(o.rho_c >= 0 && o.rho_c <= 1e9) ||
          !(o.outside_likelihood >= 0 && o.outside_likelihood <= 1e9))
        throw std::runtime_error("CTerrainClassGridMap: corrupt likelihood options");
      if (isTiled()) requireFloorForTiles(o, resolution());
      classOptions.mode = HapticMode(mode);
      classOptions.variant = ClassVariant(variant);
      const auto n = in.ReadAs<uint32_t>();
      if (n > 250) throw std::runtime_error("CTerrainClassGridMap: corrupt class count");
      m_classes.resize(n);
      m_colors.resize(n);
      for (std::size_t i = 0; i < n; ++i)
      {
        m_classes[i] =
            hmcl::obs::readString(in, hmcl::obs::kMaxLabel, "CTerrainClassGridMap: class name");
        in >> m_colors[i][0] >> m_colors[i][1] >> m_colors[i][2];
      }
      const auto nc = in.ReadAs<uint64_t>();
      m_cls = {};
      m_dist = {};
      m_lik = TLikTable();
      m_pal = TPalette();
      if (isTiled())
      {
        constexpr int T = GridTiles::kTile;
        if (nc != tiles()->storedTiles() * T * T)
          throw std::runtime_error("CTerrainClassGridMap: corrupt class layer size");
        hmcl::obs::readGrowing(in, m_pal.pending, nc);
        for (const uint8_t c : m_pal.pending)
          if (c != kNoClass && c >= n)
            throw std::runtime_error("CTerrainClassGridMap: corrupt class index");
        if (nc == 0) m_pal.pending.assign(1, kNoClass);  // still to build (empty)
        break;
      }
      if (nc != sizeX() * sizeY())
        throw std::runtime_error("CTerrainClassGridMap: corrupt class layer size");
      std::vector<uint8_t> cls;
      hmcl::obs::readGrowing(in, cls, nc);
      setClassLayer(cls);
    }
    break;
    default:
      MRPT_THROW_UNKNOWN_SERIALIZATION_VERSION(version);
  }
}

}  // namespace hmcl::maps
