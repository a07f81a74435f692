// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/progress.h>
#include <hmcl/maps/mapgen.h>
#include <hmcl/maps/ply_check.h>
#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/filesystem.h>
#include <mrpt/system/string_utils.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

namespace hmcl::maps
{
namespace
{
/** The object header of a serialized CSimplePointsMap and its point count (the first field of
 *  every version: a u32, then the x, y and z floats) against the bytes that follow; throws
 *  naming `file`. */
void checkPointsArchive(const std::string& b, const std::string& file)
{
  const auto fail = [&](const std::string& why)
  { throw std::runtime_error("'" + file + "' is not a serialized MRPT CSimplePointsMap: " + why); };
  if (b.empty()) fail("empty file");
  const auto lenByte = uint8_t(b[0]);
  // MRPT's object header: a name length (bit 7 set: the current format, a 1-byte version
  // after the name; else a 4-byte one), the class name, the version
  const std::size_t nameLen = lenByte & 0x7f, versionBytes = (lenByte & 0x80) ? 1 : 4;
  const std::size_t start = 1 + nameLen + versionBytes;
  if (b.size() < start + 4) fail("truncated header");
  const std::string name = b.substr(1, nameLen);
  if (name != "CSimplePointsMap" && name != "mrpt::maps::CSimplePointsMap")
    fail("it holds a '" + name + "'");
  uint32_t n = 0;
  for (int i = 3; i >= 0; --i) n = (n << 8) | uint8_t(b[start + std::size_t(i)]);
  if (12 * uint64_t(n) > b.size() - start - 4)
    fail(std::to_string(n) + " points declared, " + std::to_string(b.size()) +
         " bytes in the file");
}
}  // namespace

mrpt::maps::CSimplePointsMap loadCloud(const std::string& file)
{
  if (!mrpt::system::fileExists(file))
    throw std::runtime_error("point cloud file not found: '" + file + "'");
  const std::string ext = mrpt::system::lowerCase(mrpt::system::extractFileExtension(file));
  mrpt::maps::CSimplePointsMap pts;
  if (ext == "ply")
  {
    checkPLY(file);  // MRPT's importer crashes on some malformed files
    if (!pts.loadFromPlyFile(file))
      throw std::runtime_error("malformed PLY file '" + file + "': " + pts.getLoadPLYErrorString());
  }
  else if (ext == "txt" || ext == "xyz")
  {
    std::ifstream in(file);
    if (!in) throw std::runtime_error("cannot read '" + file + "'");
    std::string line;
    for (std::size_t n = 1; std::getline(in, line); ++n)
    {
      const auto hash = line.find('#');
      if (hash != std::string::npos) line.resize(hash);
      if (line.find_first_not_of(" \t\r,") == std::string::npos) continue;
      std::replace(line.begin(), line.end(), ',', ' ');
      std::istringstream s(line);
      double x, y, z;
      if (!(s >> x >> y >> z))
        throw std::runtime_error(file + ":" + std::to_string(n) + ": expected 'x y z'");
      pts.insertPointFast(float(x), float(y), float(z));
    }
  }
  else if (ext == "bin")
  {
    // read whole (plain or gzip) and its point count checked against its size first: MRPT
    // sizes the cloud from the count, up to 48 GB
    std::string bytes;
    {
      mrpt::io::CFileGZInputStream in;
      if (!in.open(file)) throw std::runtime_error("cannot read '" + file + "'");
      char buf[1 << 16];
      for (std::size_t n; (n = in.Read(buf, sizeof buf)) > 0;) bytes.append(buf, n);
    }
    checkPointsArchive(bytes, file);
    try
    {
      mrpt::io::CMemoryStream in;
      in.assignMemoryNotOwn(bytes.data(), bytes.size());
      mrpt::serialization::archiveFrom(in) >> pts;
    }
    catch (const std::exception& e)
    {
      throw std::runtime_error("'" + file +
                               "' is not a serialized MRPT CSimplePointsMap: " + e.what());
    }
  }
  else
    throw std::runtime_error("'" + file +
                             "': unknown point cloud extension (use .ply, .txt, .xyz or .bin)");
  if (pts.empty()) throw std::runtime_error("'" + file + "' holds no points");
  const auto &X = pts.getPointsBufferRef_x(), &Y = pts.getPointsBufferRef_y(),
             &Z = pts.getPointsBufferRef_z();
  for (std::size_t i = 0; i < X.size(); ++i)
    if (!std::isfinite(X[i]) || !std::isfinite(Y[i]) || !std::isfinite(Z[i]))
      throw std::runtime_error("'" + file + "': point " + std::to_string(i) +
                               " has a non-finite coordinate");
  return pts;
}

namespace
{
/** A point of a cell: its height and its squared distance from the cell's centre. */
struct TCellPoint
{
  float z, d2;
  bool operator<(const TCellPoint& o) const { return z < o.z; }
};

/** The ground height of one cell from its points (sorted in place), or NaN. */
float cellGround(std::vector<TCellPoint>& p, const TElevationFromCloudOptions& o, TMapgenStats& st)
{
  std::sort(p.begin(), p.end());
  std::vector<float> z(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) z[i] = p[i].z;
  // layers: runs of heights without a gap of layer_gap; the ground is the lowest one big
  // enough
  std::size_t begin = 0, layers = 0, gb = 0, ge = 0;
  bool found = false;
  for (std::size_t i = 1; i <= z.size(); ++i)
    if (i == z.size() || z[i] - z[i - 1] > float(o.layer_gap))
    {
      if (i - begin >= std::size_t(o.min_layer_points))
      {
        ++layers;
        if (!found) gb = begin, ge = i, found = true;
      }
      begin = i;
    }
  if (!found) return CElevationGridMap::unknownHeight();
  if (layers > 1) ++st.overhang_cells;
  const auto median = [](const float* a, std::size_t n)
  { return n % 2 ? a[n / 2] : 0.5f * (a[n / 2 - 1] + a[n / 2]); };
  // a step edge in the cell (the layer spans more than two surface windows): the surface
  // at its centre is what its nearest points say (the half of them closest to it, in x-y),
  // not the side the scanner happened to see most of
  if (z[ge - 1] - z[gb] > 2 * float(o.surface_window) &&
      ge - gb >= 2 * std::size_t(o.min_layer_points))
  {
    std::vector<TCellPoint> layer(p.begin() + long(gb), p.begin() + long(ge));
    const std::size_t keep = std::max(std::size_t(o.min_layer_points), layer.size() / 2);
    std::nth_element(layer.begin(), layer.begin() + long(keep) - 1, layer.end(),
                     [](const TCellPoint& a, const TCellPoint& b) { return a.d2 < b.d2; });
    z.resize(gb + keep);
    for (std::size_t i = 0; i < keep; ++i) z[gb + i] = layer[i].z;
    std::sort(z.begin() + long(gb), z.end());
    ge = z.size();
  }
  // the surface: the densest `surface_window` of heights in the layer (the lower one on a
  // tie), so that a cell on a step edge takes the side most of its points lie on, not the
  // vertical face between; its median is the cell's height
  const float win = float(o.surface_window);
  std::size_t wb = gb, we = gb;
  for (std::size_t a = gb, b = gb; a < ge; ++a)
  {
    while (b < ge && z[b] - z[a] <= win) ++b;
    if (b - a > we - wb) wb = a, we = b;
  }
  const float med = median(z.data() + wb, we - wb);
  // outliers (counted, for the summary): farther than k robust deviations from it
  std::vector<float> dev(ge - gb);
  for (std::size_t i = gb; i < ge; ++i) dev[i - gb] = std::abs(z[i] - med);
  std::sort(dev.begin(), dev.end());
  const float sd = std::max(float(o.min_spread), 1.4826f * median(dev.data(), dev.size()));
  for (const float d : dev) st.outliers += d > float(o.outlier_k) * sd;
  return med;
}
}  // namespace

CElevationGridMap elevationFromCloud(const mrpt::maps::CSimplePointsMap& cloud,
                                     const TElevationFromCloudOptions& o, TMapgenStats* stats,
                                     std::ostream* progress)
{
  if (!(o.resolution > 0)) throw std::invalid_argument("mapgen: resolution must be > 0");
  if (cloud.empty()) throw std::invalid_argument("mapgen: the cloud holds no points");
  const auto &X = cloud.getPointsBufferRef_x(), &Y = cloud.getPointsBufferRef_y(),
             &Z = cloud.getPointsBufferRef_z();
  double x0 = o.x_min, x1 = o.x_max, y0 = o.y_min, y1 = o.y_max;
  if (x0 == 0 && x1 == 0 && y0 == 0 && y1 == 0)
  {
    const auto [xl, xh] = std::minmax_element(X.begin(), X.end());
    const auto [yl, yh] = std::minmax_element(Y.begin(), Y.end());
    // cell centres on multiples of the resolution, covering every point
    x0 = std::floor(double(*xl) / o.resolution + 0.5) * o.resolution;
    y0 = std::floor(double(*yl) / o.resolution + 0.5) * o.resolution;
    x1 = double(*xh), y1 = double(*yh);
  }
  if (!(x1 > x0) || !(y1 > y0)) throw std::invalid_argument("mapgen: empty grid bounds");
  const auto nx = std::size_t(std::floor((x1 - x0) / o.resolution + 0.5)) + 1;
  const auto ny = std::size_t(std::floor((y1 - y0) / o.resolution + 0.5)) + 1;
  CElevationGridMap map(x0, y0, o.resolution, std::max<std::size_t>(nx, 2),
                        std::max<std::size_t>(ny, 2), CElevationGridMap::unknownHeight());
  const std::size_t NX = map.sizeX(), NY = map.sizeY(), N = NX * NY;
  TMapgenStats st;
  st.points = cloud.size();
  st.cells = N;

  // the points of each cell, contiguous (a counting sort by cell)
  std::vector<uint32_t> cellOf(cloud.size());
  std::vector<std::size_t> start(N + 1, 0);
  constexpr uint32_t kNone = 0xffffffffu;
  for (std::size_t i = 0; i < cloud.size(); ++i)
  {
    const double u = std::floor((double(X[i]) - x0) / o.resolution + 0.5);
    const double v = std::floor((double(Y[i]) - y0) / o.resolution + 0.5);
    cellOf[i] = (u >= 0 && v >= 0 && u < double(NX) && v < double(NY))
                    ? uint32_t(std::size_t(v) * NX + std::size_t(u))
                    : kNone;
    if (cellOf[i] != kNone) ++start[cellOf[i] + 1], ++st.points_in_grid;
  }
  std::partial_sum(start.begin(), start.end(), start.begin());
  struct TPoint
  {
    float z, x, y;
  };
  std::vector<TPoint> zs(st.points_in_grid);
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < cloud.size(); ++i)
      if (cellOf[i] != kNone) zs[fill[cellOf[i]]++] = {Z[i], X[i], Y[i]};
  }
  cellOf = {};

  hmcl::common::ProgressLine line("mapgen: cells", N, progress ? *progress : std::cerr);
  std::vector<TCellPoint> z;
  for (std::size_t c = 0; c < N; ++c)
  {
    if (progress && c % 65536 == 0) line.update(c);
    if (start[c + 1] == start[c]) continue;
    const long cx = long(c % NX), cy = long(c / NX);
    const float px = float(x0 + double(cx) * o.resolution),
                py = float(y0 + double(cy) * o.resolution);
    const auto take = [&](std::size_t k)
    {
      for (std::size_t i = start[k]; i < start[k + 1]; ++i)
      {
        const float dx = zs[i].x - px, dy = zs[i].y - py;
        z.push_back({zs[i].z, dx * dx + dy * dy});
      }
    };
    z.clear();
    take(c);
    // sparse: the points of the cells around it
    for (long r = 1; r <= 2 && z.size() < std::size_t(o.min_points); ++r)
    {
      z.clear();
      for (long y = std::max(0L, cy - r); y <= std::min(long(NY) - 1, cy + r); ++y)
        for (long x = std::max(0L, cx - r); x <= std::min(long(NX) - 1, cx + r); ++x)
          take(std::size_t(y) * NX + std::size_t(x));
    }
    const float h = cellGround(z, o, st);
    map.cell(c % NX, c / NX) = h;
    if (!CElevationGridMap::isUnknown(h)) ++st.surveyed;
  }
  if (progress) line.finish();

  // holes: a cell without ground is filled when a surveyed cell lies within half of
  // max_hole (so holes up to max_hole wide fill whole, and a wider one only along its rim);
  // the rest stays unknown
  cv::Mat unknown(int(NY), int(NX), CV_8U);
  for (std::size_t iy = 0; iy < NY; ++iy)
    for (std::size_t ix = 0; ix < NX; ++ix)
      unknown.at<uint8_t>(int(iy), int(ix)) =
          CElevationGridMap::isUnknown(map.cell(ix, iy)) ? 255 : 0;
  cv::Mat dist;  // per unknown cell: the distance to the nearest surveyed cell [cells]
  cv::distanceTransform(unknown, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  const double reach = 0.5 * o.max_hole / o.resolution + 0.5 + 1e-9;
  cv::Mat fill(unknown.size(), CV_8U, cv::Scalar(0));
  for (int r = 0; r < fill.rows; ++r)
    for (int c = 0; c < fill.cols; ++c)
      if (unknown.at<uint8_t>(r, c) && st.surveyed > 0 && double(dist.at<float>(r, c)) <= reach)
        fill.at<uint8_t>(r, c) = 255;
  // fill from the rim inwards: each pass, a hole cell with known 8-neighbours takes the
  // lowest of them (the cells filled in one pass become known for the next). A hole beside
  // surveyed ground is mostly a shadow behind an occluder (a ridge, a block edge), whose
  // hidden ground lies below the occluder's top: the lowest rim is the better guess.
  std::vector<std::pair<int, int>> todo;
  for (int r = 0; r < fill.rows; ++r)
    for (int c = 0; c < fill.cols; ++c)
      if (fill.at<uint8_t>(r, c)) todo.push_back({r, c});
  st.filled = todo.size();
  while (!todo.empty())
  {
    std::vector<std::pair<std::pair<int, int>, float>> done;
    std::vector<std::pair<int, int>> rest;
    for (const auto& [r, c] : todo)
    {
      float lo = std::numeric_limits<float>::infinity();
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc)
        {
          const int rr = r + dr, cc = c + dc;
          if ((dr || dc) && rr >= 0 && cc >= 0 && rr < int(NY) && cc < int(NX))
          {
            const float h = map.cell(std::size_t(cc), std::size_t(rr));
            if (!CElevationGridMap::isUnknown(h)) lo = std::min(lo, h);
          }
        }
      if (std::isfinite(lo))
        done.push_back({{r, c}, lo});
      else
        rest.push_back({r, c});
    }
    if (done.empty()) break;  // cannot happen: a small hole has a known rim
    for (const auto& [rc, h] : done) map.cell(std::size_t(rc.second), std::size_t(rc.first)) = h;
    todo.swap(rest);
  }
  st.unknown = map.unknownCells();
  if (stats) *stats = st;
  return map;
}

mrpt::maps::CSimplePointsMap voxelDownsample(const mrpt::maps::CSimplePointsMap& cloud,
                                             double voxel)
{
  if (!(voxel > 0)) throw std::invalid_argument("mapgen: voxel size must be > 0");
  const auto &X = cloud.getPointsBufferRef_x(), &Y = cloud.getPointsBufferRef_y(),
             &Z = cloud.getPointsBufferRef_z();
  // 21 bits per axis: +-1e6 voxels, 2 km at 2 mm
  constexpr int64_t kHalf = int64_t(1) << 20;
  std::vector<std::pair<int64_t, uint32_t>> keys(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i)
  {
    const auto q = [&](float v)
    {
      const double k = std::floor(double(v) / voxel);
      if (k < -double(kHalf) || k >= double(kHalf))
        throw std::invalid_argument("mapgen: the cloud spans more than 2^21 voxels per axis");
      return int64_t(k) + kHalf;
    };
    keys[i] = {(q(X[i]) << 42) | (q(Y[i]) << 21) | q(Z[i]), uint32_t(i)};
  }
  std::sort(keys.begin(), keys.end());
  mrpt::maps::CSimplePointsMap out;
  for (std::size_t a = 0; a < keys.size();)
  {
    std::size_t b = a;
    double sx = 0, sy = 0, sz = 0;
    for (; b < keys.size() && keys[b].first == keys[a].first; ++b)
    {
      const auto i = keys[b].second;
      sx += X[i], sy += Y[i], sz += Z[i];
    }
    const double m = double(b - a);
    out.insertPointFast(float(sx / m), float(sy / m), float(sz / m));
    a = b;
  }
  return out;
}

std::vector<uint8_t> rasterizeClasses(const CElevationGridMap& grid,
                                      const std::function<int(double, double)>& classAt)
{
  std::vector<uint8_t> cls(grid.sizeX() * grid.sizeY(), 255);
  for (std::size_t iy = 0; iy < grid.sizeY(); ++iy)
    for (std::size_t ix = 0; ix < grid.sizeX(); ++ix)
    {
      const int c = classAt(grid.xMin() + double(ix) * grid.resolution(),
                            grid.yMin() + double(iy) * grid.resolution());
      if (c > 254) throw std::invalid_argument("mapgen: class index above 254");
      if (c >= 0) cls[iy * grid.sizeX() + ix] = uint8_t(c);
    }
  return cls;
}

void writeMapsIni(const std::string& dir, const std::string& gridIni, const std::string& cloudFile,
                  const std::string& comment)
{
  std::string ini;
  if (!gridIni.empty())
  {
    std::ifstream g(dir + "/" + gridIni);
    if (!g) throw std::runtime_error("cannot read " + dir + "/" + gridIni);
    std::stringstream ss;
    ss << g.rdbuf();
    ini = ss.str();
  }
  if (!cloudFile.empty())
  {
    if (ini.empty())
      ini =
          "# Prior point cloud map M3, written by haptic-mcl.\n[MAPS]\n"
          "contactPointCloudMap_count = 1\n";
    else
    {
      const auto at = ini.find("_count = 1");
      if (at == std::string::npos || ini.find("_likelihoodOpts]") == std::string::npos)
        throw std::runtime_error(dir + "/" + gridIni + ": no map with a likelihood section");
      ini.insert(at + 10, "\ncontactPointCloudMap_count = 1");
      // the grid's likelihood weighs standing feet: a key at the end of its section
      const auto lo = ini.find("_likelihoodOpts]");
      auto next = ini.find("\n[", lo);
      if (next == std::string::npos) next = ini.size();
      while (next > lo && ini[next - 1] == '\n') --next;  // before the blank lines
      ini.insert(next, "\ncontacts = standing");
      if (ini.back() != '\n') ini += '\n';
    }
    ini += "\n[MAPS_contactPointCloudMap_00_creationOpts]\nfile = " + cloudFile + "   // " +
           comment + "\nstructure = kdtree\n\n[MAPS_contactPointCloudMap_00_likelihoodOpts]\n" +
           "sigma_z = 0.01\ncontacts = probe\n";
  }
  std::ofstream f(dir + "/maps.ini");
  if (!(f << ini)) throw std::runtime_error("cannot write " + dir + "/maps.ini");
}

}  // namespace hmcl::maps
