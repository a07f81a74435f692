// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/maps/CElevationGridMap.h>
#include <hmcl/obs/archive_read.h>
#include <mrpt/config/CConfigFileBase.h>
#include <mrpt/img/color_maps.h>
#include <mrpt/io/CFileInputStream.h>
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/opengl/CPointCloudColoured.h>
#include <mrpt/opengl/CSetOfObjects.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/filesystem.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

namespace hmcl::maps
{
IMPLEMENTS_SERIALIZABLE(CElevationGridMap, mrpt::maps::CMetricMap, hmcl::maps)

MAP_DEFINITION_REGISTER("hmcl::maps::CElevationGridMap,elevationGridMap",
                        hmcl::maps::CElevationGridMap)

namespace
{
constexpr double kInvSqrt2Pi = 0.39894228040143267794;
}

// ---------------------------------------------------------------------------------------
namespace
{
const hmcl::common::TEnumName<ContactSelection> kContactNames[] = {
    {ContactSelection::Standing, "standing"},
    {ContactSelection::Probe, "probe"},
    {ContactSelection::All, "all"}};
}

ContactSelection parseContactSelection(const std::string& s, const std::string& where)
{
  return hmcl::common::enumValue(s, kContactNames, "contacts", where);
}

const char* toString(ContactSelection s)
{
  return hmcl::common::enumName(s, kContactNames);
}

void TElevationLikelihoodOptions::loadFromConfigFile(const mrpt::config::CConfigFileBase& c,
                                                     const std::string& s)
{
  hmcl::common::checkKnownKeys(c, s,
                               {"sigma_z", "rho", "outside_likelihood", "contacts", "foot_radius"});
  sigma_z = hmcl::common::readDoubleInRange(c, s, "sigma_z", sigma_z, 1e-6, 10.0);
  rho = hmcl::common::readDoubleInRange(c, s, "rho", rho, 0.0, 1e9);
  outside_likelihood = hmcl::common::readDoubleInRange(c, s, "outside_likelihood", rho, 0.0, 1e9);
  foot_radius = hmcl::common::readDoubleInRange(c, s, "foot_radius", foot_radius, 0.0, 1.0);
  contacts =
      parseContactSelection(c.read_string(s, "contacts", toString(contacts)),
                            "file " + hmcl::common::configFileName(c) + ", section [" + s + "]");
}

void TElevationLikelihoodOptions::dumpToTextStream(std::ostream& o) const
{
  o << "  sigma_z            = " << sigma_z << " m\n";
  o << "  rho                = " << rho << " 1/m (per-foot likelihood floor)\n";
  o << "  outside_likelihood = " << outside_likelihood << " 1/m\n";
  o << "  contacts           = " << toString(contacts) << "\n";
  o << "  foot_radius        = " << foot_radius << " m\n";
}

double TElevationLikelihoodOptions::footLikelihood(double z) const
{
  const double u = z / sigma_z;
  return std::max(rho, kInvSqrt2Pi / sigma_z * std::exp(-0.5 * u * u));
}

// ---------------------------------------------------------------------------------------
CElevationGridMap::TMapDefinition::TMapDefinition() = default;

void CElevationGridMap::TMapDefinition::loadFromConfigFile_map_specific(
    const mrpt::config::CConfigFileBase& src, const std::string& prefix)
{
  const std::string sc = prefix + "_creationOpts";
  hmcl::common::checkKnownKeys(src, sc,
                               {"file", "layout", "resolution", "x_min", "y_min", "height_scale",
                                "height_offset", "unknown_value", "enableSaveAs3DObject",
                                "enableObservationLikelihood", "enableObservationInsertion"});
  hmcl::common::requireKey(src, sc, "file");
  file =
      hmcl::common::resolvePath(hmcl::common::configBaseDir(src), src.read_string(sc, "file", ""));
  layout = readLayoutKey(src, sc, file);
  readGridKeys(src, sc, resolution, x_min, y_min, image);
  likelihoodOpts.loadFromConfigFile(src, prefix + "_likelihoodOpts");
}

void CElevationGridMap::readGridKeys(const mrpt::config::CConfigFileBase& src,
                                     const std::string& sc, double& resolution, double& x_min,
                                     double& y_min, TImageParams& image)
{
  resolution = hmcl::common::readDoubleInRange(src, sc, "resolution", resolution, 1e-4, 100.0);
  x_min = hmcl::common::readDoubleInRange(src, sc, "x_min", x_min, -1e7, 1e7);
  y_min = hmcl::common::readDoubleInRange(src, sc, "y_min", y_min, -1e7, 1e7);
  image.height_scale =
      hmcl::common::readDoubleInRange(src, sc, "height_scale", image.height_scale, 1e-9, 1e3);
  image.height_offset =
      hmcl::common::readDoubleInRange(src, sc, "height_offset", image.height_offset, -1e6, 1e6);
  image.unknown_value = int(
      hmcl::common::readDoubleInRange(src, sc, "unknown_value", image.unknown_value, -1, 65535));
}

void CElevationGridMap::loadHeights(const std::string& file, double resolution, double x_min,
                                    double y_min, const TImageParams& image,
                                    const TElevationLikelihoodOptions& lo)
{
  likelihoodOptions = lo;
  loadFromPNG(file, resolution, x_min, y_min, image);
  if (lo.foot_radius > 0) smoothDisc(lo.foot_radius);
}

CElevationGridMap::Layout CElevationGridMap::readLayoutKey(const mrpt::config::CConfigFileBase& src,
                                                           const std::string& sc,
                                                           const std::string& file)
{
  static const hmcl::common::TEnumName<Layout> kNames[] = {
      {Layout::AsStored, "as_stored"}, {Layout::Dense, "dense"}, {Layout::Tiled, "tiled"}};
  const std::string where = "file " + hmcl::common::configFileName(src) + ", section [" + sc + "]";
  const Layout l =
      hmcl::common::enumValue(src.read_string(sc, "layout", "as_stored"), kNames, "layout", where);
  if (isHmapFile(file))
    for (const char* k : {"resolution", "x_min", "y_min", "height_scale", "height_offset",
                          "unknown_value", "class_file", "classes", "class_colors"})
      if (src.keyExists(sc, k))
        throw std::runtime_error(where + ": key '" + k + "' does not apply to a .hmap file '" +
                                 file + "', which holds its own grid (remove the key)");
  return l;
}

void CElevationGridMap::finishLoad(const TElevationLikelihoodOptions& lo, Layout layout,
                                   bool smoothed)
{
  likelihoodOptions = lo;
  if (layout == Layout::Dense && isTiled()) makeDense();
  if (!smoothed && lo.foot_radius > 0) smoothDisc(lo.foot_radius);
  if (layout == Layout::Tiled && !isTiled()) makeTiled();
}

void CElevationGridMap::TMapDefinition::dumpToTextStream_map_specific(std::ostream& o) const
{
  o << "  file               = " << file << "\n";
  o << "  resolution         = " << resolution << " m\n";
  o << "  x_min, y_min       = " << x_min << ", " << y_min << " m\n";
  o << "  height_scale       = " << image.height_scale << " m/unit\n";
  o << "  height_offset      = " << image.height_offset << " m\n";
  if (image.unknown_value >= 0) o << "  unknown_value      = " << image.unknown_value << "\n";
  likelihoodOpts.dumpToTextStream(o);
}

mrpt::maps::CMetricMap* CElevationGridMap::internal_CreateFromMapDefinition(
    const mrpt::maps::TMetricMapInitializer& def_)
{
  const auto& def = dynamic_cast<const CElevationGridMap::TMapDefinition&>(def_);
  auto m = std::make_unique<CElevationGridMap>();
  const bool hmap = isHmapFile(def.file);
  if (hmap)
    m->loadFromHmap(def.file);
  else
    m->loadHeights(def.file, def.resolution, def.x_min, def.y_min, def.image, def.likelihoodOpts);
  m->finishLoad(def.likelihoodOpts, def.layout, !hmap);
  return m.release();
}

// ---------------------------------------------------------------------------------------
CElevationGridMap::CElevationGridMap(double xMin, double yMin, double resolution, std::size_t nx,
                                     std::size_t ny, float z0)
{
  resize(xMin, yMin, resolution, nx, ny, z0);
}

void CElevationGridMap::resize(double xMin, double yMin, double resolution, std::size_t nx,
                               std::size_t ny, float z0)
{
  if (!(resolution > 0)) throw std::invalid_argument("CElevationGridMap: resolution must be > 0");
  if (nx < 2 || ny < 2) throw std::invalid_argument("CElevationGridMap: need at least 2x2 cells");
  if (double(nx) * double(ny) >= 2147483647.0 - double(nx))
    throw std::invalid_argument(
        "CElevationGridMap: more than 2^31 cells (the kernels index "
        "cells with 32 bits)");
  m_xMin = xMin;
  m_yMin = yMin;
  m_res = resolution;
  m_nx = nx;
  m_ny = ny;
  m_tiles.reset();
  m_z.assign(nx * ny, z0);
}

void CElevationGridMap::makeTiled()
{
  if (m_tiles) return;
  m_tiles = GridTiles::fromDense(m_z, long(m_nx), long(m_ny));
  m_z = {};
}

void CElevationGridMap::setTiles(double xMin, double yMin, double resolution, GridTiles tiles)
{
  if (!(resolution > 0)) throw std::invalid_argument("CElevationGridMap: resolution must be > 0");
  m_xMin = xMin, m_yMin = yMin, m_res = resolution;
  m_nx = std::size_t(tiles.nx()), m_ny = std::size_t(tiles.ny());
  m_z = {};
  m_tiles = std::move(tiles);
}

void CElevationGridMap::makeDense()
{
  if (!m_tiles) return;
  if (double(m_nx) * double(m_ny) >= 2147483647.0 - double(m_nx))
    throw std::invalid_argument(
        "CElevationGridMap: more than 2^31 cells: too large for the dense layout");
  std::vector<float> z(m_nx * m_ny);
  for (std::size_t iy = 0; iy < m_ny; ++iy)
    for (std::size_t ix = 0; ix < m_nx; ++ix)
      z[iy * m_nx + ix] = m_tiles->height(long(ix), long(iy));
  m_tiles.reset();
  m_z = std::move(z);
}

bool CElevationGridMap::regionCells(double x0, double x1, double y0, double y1, long& ix0,
                                    long& ix1, long& iy0, long& iy1) const
{
  if (!(x0 <= x1 && y0 <= y1)) return false;
  const auto lo = [&](double v, double v0, std::size_t n)
  { return long(std::clamp(std::floor((v - v0) / m_res) - 1, 0.0, double(n) - 2)); };
  ix0 = lo(x0, m_xMin, m_nx), iy0 = lo(y0, m_yMin, m_ny);
  const auto hi = [&](double v, double v0, std::size_t n, long l)
  { return long(std::clamp(std::ceil((v - v0) / m_res) + 1, double(l + 1), double(n) - 1)); };
  ix1 = hi(x1, m_xMin, m_nx, ix0), iy1 = hi(y1, m_yMin, m_ny, iy0);
  return true;
}

bool CElevationGridMap::windowCells(long ix0, long ix1, long iy0, long iy1, long& a0, long& a1,
                                    long& b0, long& b1) const
{
  const long mx = std::max((ix1 - ix0) / 2, long(std::ceil(1.0 / m_res)));
  const long my = std::max((iy1 - iy0) / 2, long(std::ceil(1.0 / m_res)));
  a0 = std::max(0L, ix0 - mx), b0 = std::max(0L, iy0 - my);
  a1 = std::min(long(m_nx) - 1, ix1 + mx), b1 = std::min(long(m_ny) - 1, iy1 + my);
  return double(a1 - a0 + 1) * double(b1 - b0 + 1) <= double(kMaxWindowCells);
}

CElevationGridMap::TGridView CElevationGridMap::kernelGridOver(double x0, double x1, double y0,
                                                               double y1) const
{
  const auto w = windowOver(m_window, x0, x1, y0, y1,
                            [&](long ix, long iy) { return m_tiles->height(ix, iy); });
  if (!w) return {kernelGrid(), nullptr};
  hmcl::kernels::TGrid g{
      w->v.data(), w->nx,  w->ny, m_xMin + double(w->ix0) * m_res, m_yMin + double(w->iy0) * m_res,
      m_res,       nullptr};
  return {g, w};
}

std::size_t CElevationGridMap::gridBytes() const
{
  return m_tiles ? m_tiles->bytes() : m_z.size() * sizeof(float);
}

void CElevationGridMap::smoothDisc(double radius)
{
  const int r = int(std::round(radius / m_res));
  if (r < 1 || isEmpty()) return;
  if (m_tiles)
  {
    m_tiles->smoothDisc(r);
    return;
  }
  cv::Mat k(2 * r + 1, 2 * r + 1, CV_32F, cv::Scalar(0));
  for (int i = -r; i <= r; ++i)
    for (int j = -r; j <= r; ++j)
      if (i * i + j * j <= r * r) k.at<float>(i + r, j + r) = 1.0f;
  k /= cv::sum(k)[0];
  cv::Mat src(int(m_ny), int(m_nx), CV_32F, m_z.data()), dst;
  if (unknownCells() == 0)
  {
    cv::filter2D(src, dst, CV_32F, k, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
    std::copy(dst.begin<float>(), dst.end<float>(), m_z.begin());
    return;
  }
  // normalized convolution over the known cells: sum(k z m) / sum(k m), m = known
  cv::Mat known(src.size(), CV_32F), zk(src.size(), CV_32F), wsum;
  for (std::size_t i = 0; i < m_z.size(); ++i)
  {
    const bool kn = !isUnknown(m_z[i]);
    known.at<float>(int(i)) = kn ? 1.0f : 0.0f;
    zk.at<float>(int(i)) = kn ? m_z[i] : 0.0f;
  }
  cv::filter2D(zk, dst, CV_32F, k, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
  cv::filter2D(known, wsum, CV_32F, k, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
  for (std::size_t i = 0; i < m_z.size(); ++i)
    if (!isUnknown(m_z[i])) m_z[i] = dst.at<float>(int(i)) / wsum.at<float>(int(i));
}

std::size_t CElevationGridMap::unknownCells() const
{
  if (m_tiles) return m_nx * m_ny - m_tiles->knownCells();
  return std::size_t(std::count_if(m_z.begin(), m_z.end(), isUnknown));
}

std::pair<float, float> CElevationGridMap::knownHeightRange() const
{
  if (m_tiles) return m_tiles->knownHeightRange();
  float lo = std::numeric_limits<float>::max(), hi = -lo;
  for (const float z : m_z)
    if (!isUnknown(z)) lo = std::min(lo, z), hi = std::max(hi, z);
  return lo > hi ? std::pair{0.0f, 0.0f} : std::pair{lo, hi};
}

bool CElevationGridMap::height(double x, double y, double& z) const
{
  if (isEmpty()) return false;
  const double fx = (x - m_xMin) / m_res, fy = (y - m_yMin) / m_res;
  if (!(fx >= 0 && fy >= 0 && fx <= double(m_nx - 1) && fy <= double(m_ny - 1))) return false;
  const auto ix = std::min<std::size_t>(static_cast<std::size_t>(fx), m_nx - 2);
  const auto iy = std::min<std::size_t>(static_cast<std::size_t>(fy), m_ny - 2);
  const double ax = fx - double(ix), ay = fy - double(iy);
  float c[4];
  if (m_tiles)
    m_tiles->corners(long(ix), long(iy), c);
  else
  {
    const float* r0 = &m_z[iy * m_nx + ix];
    c[0] = r0[0], c[1] = r0[1], c[2] = r0[m_nx], c[3] = r0[m_nx + 1];
  }
  z = (1 - ay) * ((1 - ax) * c[0] + ax * c[1]) + ay * ((1 - ax) * c[2] + ax * c[3]);
  return z == z;  // false next to an unknown cell
}

void CElevationGridMap::loadFromPNG(const std::string& file, double resolution, double xMin,
                                    double yMin, const TImageParams& p)
{
  if (!mrpt::system::fileExists(file))
    throw std::runtime_error("CElevationGridMap: map file not found: '" + file + "'");
  const cv::Mat img = cv::imread(file, cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
  if (img.empty())
    throw std::runtime_error("CElevationGridMap: cannot decode image '" + file + "'");
  if (img.depth() != CV_16U && img.depth() != CV_8U)
    throw std::runtime_error("CElevationGridMap: '" + file + "' must be an 8- or 16-bit grey PNG");
  if (img.cols < 2 || img.rows < 2)
    throw std::runtime_error("CElevationGridMap: '" + file + "' is smaller than 2x2 pixels");
  resize(xMin, yMin, resolution, std::size_t(img.cols), std::size_t(img.rows));
  m_image = p;
  for (int r = 0; r < img.rows; ++r)
  {
    const std::size_t iy = std::size_t(img.rows - 1 - r);
    for (int c = 0; c < img.cols; ++c)
    {
      const int v = img.depth() == CV_16U ? img.at<uint16_t>(r, c) : img.at<uint8_t>(r, c);
      cell(std::size_t(c), iy) = v == p.unknown_value
                                     ? unknownHeight()
                                     : static_cast<float>(p.height_offset + v * p.height_scale);
    }
  }
}

CElevationGridMap::TImageParams CElevationGridMap::saveToPNG(const std::string& file) const
{
  if (isEmpty()) throw std::runtime_error("CElevationGridMap: cannot save an empty map");
  const auto [lo, hi] = knownHeightRange();
  TImageParams p;
  p.height_scale = 1e-4;  // 0.1 mm per unit
  p.height_offset = std::floor(double(lo) * 100.0) / 100.0 - 0.01;
  // with unknown cells, PNG value 0 marks them: the lowest height is 1 cm above the offset,
  // at value 100 or more
  if (unknownCells() > 0) p.unknown_value = 0;
  if ((hi - p.height_offset) / p.height_scale > 65535.0)
    p.height_scale = (double(hi) - p.height_offset) / 65535.0;
  cv::Mat img(int(m_ny), int(m_nx), CV_16UC1);
  for (std::size_t iy = 0; iy < m_ny; ++iy)
    for (std::size_t ix = 0; ix < m_nx; ++ix)
    {
      const float z = cell(ix, iy);
      const double v = std::round((double(z) - p.height_offset) / p.height_scale);
      img.at<uint16_t>(int(m_ny - 1 - iy), int(ix)) =
          isUnknown(z) ? uint16_t(0) : static_cast<uint16_t>(std::clamp(v, 1.0, 65535.0));
    }
  if (!cv::imwrite(file, img)) throw std::runtime_error("CElevationGridMap: cannot write " + file);
  return p;
}

void CElevationGridMap::saveWithIni(const std::string& dir, const std::string& name,
                                    MapFormat format) const
{
  const bool hmap = format == MapFormat::Hmap;
  TImageParams p;
  if (hmap)
    saveTiledHmap(dir + "/" + name + ".hmap");
  else
    p = saveToPNG(dir + "/" + name + ".png");
  std::ofstream f(dir + "/" + name + ".ini");
  if (!f) throw std::runtime_error("CElevationGridMap: cannot write " + dir + "/" + name + ".ini");
  f.precision(10);
  f << "# Prior elevation map M (2.5D), written by haptic-mcl.\n"
    << (hmap ? "# The binary map format: the grid, tiled, in " + name + ".hmap.\n"
             : "# Heights [m] = height_offset + PNG value * height_scale; row 0 of the PNG is y "
               "max.\n")
    << "[MAPS]\nelevationGridMap_count = 1\n\n"
    << "[MAPS_elevationGridMap_00_creationOpts]\n";
  writeGridKeys(f, name + (hmap ? ".hmap" : ".png"), hmap ? nullptr : &p,
                "[MAPS_elevationGridMap_00_likelihoodOpts]");
}

void CElevationGridMap::saveTiledHmap(const std::string& file) const
{
  if (isTiled()) return saveToHmap(file);
  // a copy of this map's own class (a class map tiles its classes too)
  std::unique_ptr<CElevationGridMap> t(static_cast<CElevationGridMap*>(clone()));
  t->makeTiled();
  t->saveToHmap(file);
}

void CElevationGridMap::writeGridKeys(std::ostream& f, const std::string& file,
                                      const TImageParams* image,
                                      const std::string& likelihoodHeader) const
{
  f << "file          = " << file << "\n";
  if (image)
  {
    const TImageParams& p = *image;
    f << "resolution    = " << m_res << "   // [m]\n"
      << "x_min         = " << m_xMin << "   // [m] x of column 0 (cell centre)\n"
      << "y_min         = " << m_yMin << "   // [m] y of the bottom row (cell centre)\n"
      << "height_scale  = " << p.height_scale << "   // [m per PNG unit]\n"
      << "height_offset = " << p.height_offset << "   // [m]\n"
      << (p.unknown_value >= 0 ? "unknown_value = " + std::to_string(p.unknown_value) +
                                     "   // PNG value of the cells never surveyed\n"
                               : std::string());
  }
  f << "\n"
    << likelihoodHeader << "\n"
    << "sigma_z = " << likelihoodOptions.sigma_z << "   // [m]\n"
    << "rho     = " << likelihoodOptions.rho << "   // [1/m] per-foot likelihood floor\n"
    << "foot_radius = " << likelihoodOptions.foot_radius
    << "   // [m] map averaged over the sole\n";
}

// ---------------------------------------------------------------------------------------
double CElevationGridMap::footContactsLogLikelihood(const hmcl::obs::CObservationFootContacts& o,
                                                    const mrpt::poses::CPose3D& robotPose) const
{
  const mrpt::poses::CPose3D sensorPose =
      isIdentityPose(o.sensorPose) ? robotPose : robotPose + o.sensorPose;
  double logLik = 0;
  for (const auto& f : o.feet)
  {
    if (!selects(likelihoodOptions.contacts, f)) continue;
    double gx, gy, gz, h;
    sensorPose.composePoint(f.position.x, f.position.y, f.position.z, gx, gy, gz);
    const double l = height(gx, gy, h) ? likelihoodOptions.footLikelihood(gz - h)
                                       : likelihoodOptions.outside_likelihood;
    logLik += std::log(l);
  }
  return logLik;
}

namespace
{
/** Any per-pose likelihood as a batch: pose by pose through `lik`. */
template <class F>
class PerPoseBatch : public IBatchLikelihood::Batch
{
 public:
  explicit PerPoseBatch(F lik) : m_lik(std::move(lik)) {}
  void addLogLikelihood(const TPoseBatch& P, double* out) const override
  {
    for (std::size_t i = 0; i < P.n; ++i)
      out[i] += m_lik(
          mrpt::poses::CPose3D(mrpt::math::CQuaternionDouble(P.qw[i], P.qx[i], P.qy[i], P.qz[i]),
                               P.x[i], P.y[i], P.z[i]));
  }

 private:
  F m_lik;
};
template <class F>
std::unique_ptr<const IBatchLikelihood::Batch> perPoseBatch(F lik)
{
  return std::make_unique<PerPoseBatch<F>>(std::move(lik));
}

class ElevationBatch : public IBatchLikelihood::Batch
{
 public:
  ElevationBatch(const hmcl::kernels::TElevationParams& k, std::shared_ptr<const void> hold)
      : m_k(k), m_hold(std::move(hold))
  {
  }
  void addLogLikelihood(const TPoseBatch& P, double* out) const override
  {
    hmcl::kernels::elevationLogLikelihood(m_k, P, out);
  }

 private:
  hmcl::kernels::TElevationParams m_k;
  std::shared_ptr<const void> m_hold;  ///< a tiled map's window, if the grid is one
};

/** Adds a constant to every pose. */
class ConstantBatch : public IBatchLikelihood::Batch
{
 public:
  explicit ConstantBatch(double c) : m_c(c) {}
  void addLogLikelihood(const TPoseBatch& P, double* out) const override
  {
    for (std::size_t i = 0; i < P.n; ++i) out[i] += m_c;
  }

 private:
  double m_c;
};
}  // namespace

std::unique_ptr<const IBatchLikelihood::Batch> IBatchLikelihood::constantBatch(double c)
{
  return std::make_unique<ConstantBatch>(c);
}

std::unique_ptr<const IBatchLikelihood::Batch> CElevationGridMap::prepareBatch(
    const mrpt::obs::CObservation& obs) const
{
  return prepareElevation(obs, nullptr);
}

std::unique_ptr<const IBatchLikelihood::Batch> CElevationGridMap::prepareBatchIn(
    const mrpt::obs::CObservation& obs, const TPoseRegion& region) const
{
  return prepareElevation(obs, &region);
}

std::unique_ptr<const IBatchLikelihood::Batch> CElevationGridMap::prepareElevation(
    const mrpt::obs::CObservation& obs, const TPoseRegion* r) const
{
  if (!IS_CLASS(obs, hmcl::obs::CObservationFootContacts)) return nullptr;
  const auto& o = static_cast<const hmcl::obs::CObservationFootContacts&>(obs);
  if (!isIdentityPose(o.sensorPose))
    // a sensor frame other than the base: the generic path, pose by pose
    return perPoseBatch([this, &o](const mrpt::poses::CPose3D& p)
                        { return footContactsLogLikelihood(o, p); });
  hmcl::kernels::TElevationParams k;
  k.grid = kernelGrid();
  for (const auto& ft : o.feet)
    if (selects(likelihoodOptions.contacts, ft))
    {
      auto& f = k.feet.p[k.feet.n++];
      f[0] = ft.position.x, f[1] = ft.position.y, f[2] = ft.position.z;
    }
  k.sigma = likelihoodOptions.sigma_z;
  k.rho = likelihoodOptions.rho;
  k.outsideLik = likelihoodOptions.outside_likelihood;
  // no grid: every selected foot is outside
  if (isEmpty()) return constantBatch(k.feet.n * std::log(k.outsideLik));
  if (!r || !m_tiles) return std::make_unique<ElevationBatch>(k, nullptr);
  // a tiled map: a dense window of the region the feet can reach
  double reach = 0;
  for (int f = 0; f < k.feet.n; ++f)
  {
    const double* p = k.feet.p[f];
    reach = std::max(reach, std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]));
  }
  auto view = kernelGridOver(r->x0 - reach, r->x1 + reach, r->y0 - reach, r->y1 + reach);
  k.grid = view.grid;
  return std::make_unique<ElevationBatch>(k, std::move(view.hold));
}

std::optional<IVerticalLikelihood::TVertical> CElevationGridMap::prepareVertical(
    const mrpt::obs::CObservation& obs, const TPoseRegion* r) const
{
  if (!weighsVertical() || !IS_CLASS(obs, hmcl::obs::CObservationFootContacts)) return std::nullopt;
  const auto& fc = static_cast<const hmcl::obs::CObservationFootContacts&>(obs);
  TVertical v;
  auto& vp = v.params;
  const auto& lo = likelihoodOptions;
  const bool ident = isIdentityPose(fc.sensorPose);
  double reach = 0;  // the farthest foot from the base
  for (const auto& f : fc.feet)
    if (selects(lo.contacts, f))
    {
      auto& p = vp.feet.p[vp.feet.n++];
      if (ident)
        p[0] = f.position.x, p[1] = f.position.y, p[2] = f.position.z;
      else
        fc.sensorPose.composePoint(f.position.x, f.position.y, f.position.z, p[0], p[1], p[2]);
      reach = std::max(reach, std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]));
    }
  if (r)
  {
    auto view = kernelGridOver(r->x0 - reach, r->x1 + reach, r->y0 - reach, r->y1 + reach);
    vp.grid = view.grid;
    v.hold = std::move(view.hold);
  }
  else
    vp.grid = kernelGrid();
  vp.sigma2 = lo.sigma_z * lo.sigma_z;
  vp.rho = lo.rho;
  vp.logRho = std::log(std::max(lo.rho, 1e-300));
  vp.logOutside = std::log(std::max(lo.outside_likelihood, 1e-300));
  return v;
}

TPoseRegion CElevationGridMap::extent() const
{
  if (isEmpty()) return {1, 0, 1, 0};
  return {m_xMin, xMax(), m_yMin, yMax()};
}

bool CElevationGridMap::samplePoses(const mrpt::obs::CObservation& obs, const TPoseRegion& region,
                                    std::size_t n, uint64_t seed, double* x, double* y, double* yaw,
                                    double* logq) const
{
  if (isEmpty() || !IS_CLASS(obs, hmcl::obs::CObservationFootContacts)) return false;
  const double x0 = std::max(region.x0, m_xMin), x1 = std::min(region.x1, xMax());
  const double y0 = std::max(region.y0, m_yMin), y1 = std::min(region.y1, yMax());
  if (!(x0 < x1 && y0 < y1)) return false;
  mrpt::random::CRandomGenerator rng(uint32_t(hmcl::kernels::mix64(seed)));
  // rejection on unknown cells, bounded: a region almost without heights keeps the last draws
  std::size_t tries = 0, accepted = 0;
  const std::size_t maxTries = 64 * n + 1024;
  for (std::size_t i = 0; i < n; ++i)
  {
    double h;
    do
    {
      x[i] = rng.drawUniform(x0, x1), y[i] = rng.drawUniform(y0, y1);
    } while (!height(x[i], y[i], h) && ++tries < maxTries);
    accepted += tries < maxTries;
    yaw[i] = rng.drawUniform(-M_PI, M_PI);
  }
  // uniform over the known part of the box: its area estimated from the acceptance rate
  const double known = (x1 - x0) * (y1 - y0) * double(std::max<std::size_t>(accepted, 1)) /
                       double(std::max<std::size_t>(accepted + tries, 1));
  for (std::size_t i = 0; i < n; ++i) logq[i] = -std::log(known * 2 * M_PI);
  return true;
}

std::size_t CElevationGridMap::contactResiduals(const hmcl::obs::CObservationFootContacts& o,
                                                const mrpt::poses::CPose3D& pose, double r[4],
                                                double J[4][3], std::size_t* outside) const
{
  std::size_t n = 0, out = 0;
  for (const auto& f : o.feet)
  {
    if (!selects(likelihoodOptions.contacts, f)) continue;
    double gx, gy, gz, h;
    pose.composePoint(f.position.x, f.position.y, f.position.z, gx, gy, gz);
    if (!height(gx, gy, h))
    {
      ++out;
      continue;
    }
    r[n] = gz - h;
    J[n][0] = 1;
    J[n][1] = gy - pose.y();
    J[n][2] = -(gx - pose.x());
    ++n;
  }
  if (outside) *outside = out;
  return n;
}

bool CElevationGridMap::internal_canComputeObservationLikelihood(
    const mrpt::obs::CObservation& obs) const
{
  return IS_CLASS(obs, hmcl::obs::CObservationFootContacts);
}

double CElevationGridMap::internal_computeObservationLikelihood(
    const mrpt::obs::CObservation& obs, const mrpt::poses::CPose3D& takenFrom) const
{
  // MRPT asks every map about every observation: unknown types contribute nothing.
  if (!IS_CLASS(obs, hmcl::obs::CObservationFootContacts)) return 0.0;
  return footContactsLogLikelihood(static_cast<const hmcl::obs::CObservationFootContacts&>(obs),
                                   takenFrom);
}

void CElevationGridMap::internal_clear()
{
  if (m_tiles)
    m_tiles = GridTiles::build(
        long(m_nx), long(m_ny), [](long, long) { return false; }, [](long, long) { return 0.0f; });
  else
    m_z.assign(m_z.size(), 0.0f);
}

bool CElevationGridMap::internal_insertObservation(const mrpt::obs::CObservation&,
                                                   const std::optional<const mrpt::poses::CPose3D>&)
{
  return false;  // a prior map: nothing is inserted at run time
}

void CElevationGridMap::saveMetricMapRepresentationToFile(const std::string& prefix) const
{
  const std::string dir = mrpt::system::extractFileDirectory(prefix);
  saveWithIni(dir.empty() ? "." : dir, mrpt::system::extractFileName(prefix));
}

std::string CElevationGridMap::asString() const
{
  std::ostringstream s;
  s << "CElevationGridMap " << m_nx << "x" << m_ny << " cells @ " << m_res << " m, x=[" << m_xMin
    << ", " << xMax() << "] y=[" << m_yMin << ", " << yMax() << "]";
  return s.str();
}

void CElevationGridMap::getVisualizationInto(mrpt::opengl::CSetOfObjects& outObj) const
{
  if (!genericMapParams.enableSaveAs3DObject || isEmpty()) return;
  auto pts = mrpt::opengl::CPointCloudColoured::Create();
  const auto [lo, hi] = knownHeightRange();
  const float span = std::max(1e-3f, hi - lo);
  const std::size_t step = std::max<std::size_t>(1, std::size_t(0.04 / m_res));
  for (std::size_t iy = 0; iy < m_ny; iy += step)
    for (std::size_t ix = 0; ix < m_nx; ix += step)
    {
      const float z = cell(ix, iy);
      if (isUnknown(z)) continue;
      float r, g, b;
      mrpt::img::colormap(mrpt::img::cmJET, (z - lo) / span, r, g, b);
      pts->push_back(float(m_xMin + double(ix) * m_res), float(m_yMin + double(iy) * m_res), z, r,
                     g, b);
    }
  outObj.insert(pts);
}

// ---------------------------------------------------------------------------------------
uint8_t CElevationGridMap::serializeGetVersion() const
{
  return 1;
}

void CElevationGridMap::serializeTo(mrpt::serialization::CArchive& out) const
{
  out << genericMapParams;
  out << m_xMin << m_yMin << m_res << uint64_t(m_nx) << uint64_t(m_ny);
  out << likelihoodOptions.sigma_z << likelihoodOptions.rho << likelihoodOptions.outside_likelihood
      << uint8_t(likelihoodOptions.contacts);
  out << m_image.height_scale << m_image.height_offset;
  out.WriteAs<uint8_t>(m_tiles ? 1 : 0);  // the layout
  if (m_tiles) return m_tiles->write(out);
  out.WriteAs<uint64_t>(m_z.size());
  if (!m_z.empty()) out.WriteBufferFixEndianness(m_z.data(), m_z.size());
}

void CElevationGridMap::serializeFrom(mrpt::serialization::CArchive& in, uint8_t version)
{
  switch (version)
  {
    case 0:
    case 1:
    {
      in >> genericMapParams;
      uint64_t nx, ny;
      in >> m_xMin >> m_yMin >> m_res >> nx >> ny;
      uint8_t sel;
      in >> likelihoodOptions.sigma_z >> likelihoodOptions.rho >>
          likelihoodOptions.outside_likelihood >> sel;
      if (sel > 2) throw std::runtime_error("CElevationGridMap: corrupt contact selection");
      likelihoodOptions.contacts = ContactSelection(sel);
      in >> m_image.height_scale >> m_image.height_offset;
      if (!(m_res >= 1e-4 && m_res <= 100) || !std::isfinite(m_xMin) || !std::isfinite(m_yMin))
        throw std::runtime_error("CElevationGridMap: corrupt grid geometry");
      m_tiles.reset();
      m_z = {};
      const uint8_t layout = version >= 1 ? in.ReadAs<uint8_t>() : 0;
      if (layout > 1) throw std::runtime_error("CElevationGridMap: corrupt layout");
      if (layout == 1)
      {
        GridTiles t;
        t.read(in);
        if (uint64_t(t.nx()) != nx || uint64_t(t.ny()) != ny)
          throw std::runtime_error("CElevationGridMap: corrupt tiled grid size");
        m_nx = nx;
        m_ny = ny;
        m_tiles = std::move(t);
        break;
      }
      const auto n = in.ReadAs<uint64_t>();
      if (n != nx * ny || n > (uint64_t(1) << 32))
        throw std::runtime_error("CElevationGridMap: corrupt grid size");
      m_nx = nx;
      m_ny = ny;
      hmcl::obs::readGrowing(in, m_z, n);
    }
    break;
    default:
      MRPT_THROW_UNKNOWN_SERIALIZATION_VERSION(version);
  }
}

// ---------------------------------------------------------------------------------------
bool CElevationGridMap::isHmapFile(const std::string& file)
{
  return file.size() > 5 && file.compare(file.size() - 5, 5, ".hmap") == 0;
}

void CElevationGridMap::saveToHmap(const std::string& file) const
{
  mrpt::io::CFileOutputStream f;
  if (!f.open(file)) throw std::runtime_error("cannot write map file '" + file + "'");
  auto a = mrpt::serialization::archiveFrom(f);
  a << *this;
}

void CElevationGridMap::loadFromHmap(const std::string& file)
{
  if (!mrpt::system::fileExists(file))
    throw std::runtime_error("map file not found: '" + file + "'");
  mrpt::io::CFileInputStream f;
  if (!f.open(file)) throw std::runtime_error("cannot open map file '" + file + "'");
  mrpt::serialization::CSerializable::Ptr obj;
  try
  {
    auto a = mrpt::serialization::archiveFrom(f);
    obj = a.ReadObject();
  }
  catch (const std::exception& e)
  {
    std::string what = e.what();
    // MRPT's messages carry a stack trace: its first line says what went wrong
    if (const auto nl = what.find('\n'); nl != std::string::npos) what.resize(nl);
    throw std::runtime_error("map file '" + file + "' is truncated or corrupt: " + what);
  }
  if (!obj || obj->GetRuntimeClass() != GetRuntimeClass())
    throw std::runtime_error(
        "map file '" + file + "' holds a " +
        (obj ? std::string(obj->GetRuntimeClass()->className) : "null object") + ", not a " +
        GetRuntimeClass()->className);
  if (f.getPosition() != f.getTotalBytesCount())
    throw std::runtime_error("map file '" + file + "' has " +
                             std::to_string(f.getTotalBytesCount() - f.getPosition()) +
                             " bytes after the map");
  assignFrom(dynamic_cast<const CElevationGridMap&>(*obj));
}

}  // namespace hmcl::maps
