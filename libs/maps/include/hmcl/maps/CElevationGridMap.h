// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/maps/BatchLikelihood.h>
#include <hmcl/maps/GridTiles.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <mrpt/config/CLoadableOptions.h>
#include <mrpt/maps/CMetricMap.h>

#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace hmcl::maps
{
/** Which foot contacts a map weighs. */
enum class ContactSelection : uint8_t
{
  Standing = 0,  ///< contact && !probe (floor maps)
  Probe = 1,     ///< contact && probe (3D maps)
  All = 2        ///< every contact
};
ContactSelection parseContactSelection(const std::string& s, const std::string& where);
const char* toString(ContactSelection s);
inline bool selects(ContactSelection s, const hmcl::obs::TFootState& f)
{
  return f.contact && (s == ContactSelection::All || (s == ContactSelection::Probe) == f.probe);
}

/** True for the identity pose (an observation's sensor frame is the base frame): the
 *  maps then skip composing it with each particle's pose. */
inline bool isIdentityPose(const mrpt::poses::CPose3D& p)
{
  return p.x() == 0 && p.y() == 0 && p.z() == 0 && p.yaw() == 0 && p.pitch() == 0 && p.roll() == 0;
}

/** Options of the 2.5D foot-contact likelihood (paper eqs. 2-3 with the rho floor). */
struct TElevationLikelihoodOptions : public mrpt::config::CLoadableOptions
{
  /** Std. dev. of the height residual z = d_z - M(d_x, d_y) [m]. Paper: 1 cm. */
  double sigma_z = 0.01;
  /** Floor of the per-foot likelihood [1/m]: p = max(rho, N(z; 0, sigma_z)). The paper
   *  writes min(), but describes a floor: a bad contact must not zero a particle.
   *  Default = N(3 sigma; 0, sigma) for sigma = 1 cm. */
  double rho = 0.4432;
  /** Per-foot likelihood [1/m] when the foot falls outside the grid. Default: rho. */
  double outside_likelihood = 0.4432;
  /** Which contacts this map weighs. */
  ContactSelection contacts = ContactSelection::Standing;
  /** Radius of the foot sole [m]: at load, heights are averaged over a disc of this
   *  radius, the surface a foot actually feels (0 = use the raw cells). It also filters
   *  the survey's per-cell noise, which the filter would otherwise fit as texture. */
  double foot_radius = 0.031;  // ANYmal sole radius

  void loadFromConfigFile(const mrpt::config::CConfigFileBase& source,
                          const std::string& section) override;
  void dumpToTextStream(std::ostream& out) const override;
  /** Per-foot likelihood for a height residual z [m]. */
  double footLikelihood(double z) const;
};

/** Prior map M: a 2.5D elevation grid (heights at cell centres, bilinear lookup) that
 *  weighs `CObservationFootContacts` with the paper's height likelihood.
 *
 *  Grid convention: cell (ix, iy) has its centre at (x_min + ix*res, y_min + iy*res).
 *  Image convention (PNG IO): column = ix, row 0 = the highest iy (a top view, north up);
 *  height = height_offset + pixel * height_scale, pixel in a 16-bit grey PNG.
 *
 *  Declared in ini files like any MRPT map:
 *  \code
 *  [MAPS]
 *  elevationGridMap_count = 1
 *  [MAPS_elevationGridMap_00_creationOpts]
 *  file = elevation.png     ; relative to the ini's directory
 *  resolution = 0.02        ; [m]
 *  x_min = -3.0             ; centre of column 0 [m]
 *  y_min = -8.0             ; centre of the bottom row [m]
 *  height_scale = 0.0001    ; [m per PNG unit]
 *  height_offset = -0.5     ; [m] height of PNG value 0
 *  [MAPS_elevationGridMap_00_likelihoodOpts]
 *  sigma_z = 0.01
 *  \endcode */
class CElevationGridMap : public mrpt::maps::CMetricMap,
                          public IBatchLikelihood,
                          public IVerticalLikelihood,
                          public IPoseSampler
{
  DEFINE_SERIALIZABLE(CElevationGridMap, hmcl::maps)

 public:
  CElevationGridMap() = default;
  /** A flat grid of nx x ny cells at height z0. */
  CElevationGridMap(double xMin, double yMin, double resolution, std::size_t nx, std::size_t ny,
                    float z0 = 0.0f);

  TElevationLikelihoodOptions likelihoodOptions;

  /** PNG IO parameters, kept from the last load (used again by save). */
  struct TImageParams
  {
    double height_scale = 1e-4;
    double height_offset = 0.0;
    /** PNG value of an unknown cell (never surveyed: a foot there weighs as outside the
     *  map), or -1: every value is a height. */
    int unknown_value = -1;
  };

  // --- grid -------------------------------------------------------------------------
  void resize(double xMin, double yMin, double resolution, std::size_t nx, std::size_t ny,
              float z0 = 0.0f);
  std::size_t sizeX() const { return m_nx; }
  std::size_t sizeY() const { return m_ny; }
  double resolution() const { return m_res; }
  double xMin() const { return m_xMin; }
  double yMin() const { return m_yMin; }
  double xMax() const { return m_xMin + double(m_nx - 1) * m_res; }
  double yMax() const { return m_yMin + double(m_ny - 1) * m_res; }
  /** A cell to write (the dense layout only). */
  float& cell(std::size_t ix, std::size_t iy)
  {
    if (m_tiles) throw std::logic_error("CElevationGridMap: cells of a tiled map are read-only");
    return m_z[iy * m_nx + ix];
  }
  float cell(std::size_t ix, std::size_t iy) const
  {
    return m_tiles ? m_tiles->height(long(ix), long(iy)) : m_z[iy * m_nx + ix];
  }
  /** The dense layout's heights (empty when tiled). */
  const std::vector<float>& data() const { return m_z; }
  /** The grid as the vectorized kernels take it (valid while the map is unchanged). */
  hmcl::kernels::TGrid kernelGrid() const
  {
    return {m_z.data(),
            long(m_nx),
            long(m_ny),
            m_xMin,
            m_yMin,
            m_res,
            m_tiles ? &m_tiles->view() : nullptr};
  }

  /** kernelGrid() for lookups within [x0, x1] x [y0, y1] only: a tiled map gives a dense
   *  window of its heights there (the same heights; a lookup's coordinates, relative to
   *  the window's origin, may round differently in the last bit), kept while later regions
   *  fall inside it, so a filter's compact cloud decodes its tiles once; or its tiles when
   *  the window would exceed kMaxWindowCells. `hold` keeps the window alive. Thread-safe. */
  struct TGridView
  {
    hmcl::kernels::TGrid grid;
    std::shared_ptr<const void> hold;
  };
  TGridView kernelGridOver(double x0, double x1, double y0, double y1) const;
  static constexpr std::size_t kMaxWindowCells = std::size_t(1) << 22;  // 16 MB of floats

  // --- layout -------------------------------------------------------------------------
  /** Whether the grid is stored as sparse tiles (GridTiles) rather than dense. */
  bool isTiled() const { return m_tiles.has_value(); }
  const GridTiles* tiles() const { return m_tiles ? &*m_tiles : nullptr; }
  /** To the tiled layout: only tiles with a known cell are kept, heights quantized to
   *  GridTiles::scale(). */
  virtual void makeTiled();
  /** Replaces the grid by `tiles` (tiled layout) with its cell (0, 0) centred at
   *  (xMin, yMin): maps as large as a site, built tile by tile (GridTiles::build). */
  void setTiles(double xMin, double yMin, double resolution, GridTiles tiles);
  /** To the dense layout (the tiled heights, exactly). */
  virtual void makeDense();
  /** Bytes the grid holds (heights, and for class maps the class data). */
  virtual std::size_t gridBytes() const;

  /** Replaces each height by its mean over the known cells of a disc of `radius` metres
   *  (edges replicate); unknown cells stay unknown. */
  void smoothDisc(double radius);

  /** An unknown cell's height: NaN (isUnknown). */
  static float unknownHeight() { return std::numeric_limits<float>::quiet_NaN(); }
  static bool isUnknown(float z) { return z != z; }
  /** Number of unknown cells. */
  std::size_t unknownCells() const;
  /** Lowest and highest known height (0, 0 when every cell is unknown). */
  std::pair<float, float> knownHeightRange() const;

  /** Bilinear height at (x, y); false when outside the grid or next to an unknown cell. */
  bool height(double x, double y, double& z) const;

  // --- IO ---------------------------------------------------------------------------
  /** Loads a 16-bit (or 8-bit) grey PNG. Throws std::runtime_error naming the file. */
  void loadFromPNG(const std::string& file, double resolution, double xMin, double yMin,
                   const TImageParams& p);
  /** Saves a 16-bit PNG; the scale/offset are chosen to cover the height range unless
   *  given. Returns the parameters used. */
  TImageParams saveToPNG(const std::string& file) const;
  /** Map file formats: PNG images (+ the grid keys in the ini), or the binary .hmap. */
  enum class MapFormat : uint8_t
  {
    Png = 0,
    Hmap = 1
  };
  /** Writes `<dir>/<name>.png` (or `.hmap`, the tiled layout) and `<dir>/<name>.ini` with a
   *  [MAPS] section that declares this map (so haptic-localize can read it). */
  void saveWithIni(const std::string& dir, const std::string& name,
                   MapFormat format = MapFormat::Png) const;
  /** saveToHmap of the tiled layout (of a tiled copy of a dense map). */
  void saveTiledHmap(const std::string& file) const;
  /** The binary map format (`.hmap`): this map object in MRPT's serialization, with its
   *  layout; heights as stored (a loader smooths them by its foot_radius). */
  void saveToHmap(const std::string& file) const;
  /** Reads a `.hmap` file holding a map of exactly this class; throws std::runtime_error
   *  naming the file on a missing, truncated or corrupt one. */
  void loadFromHmap(const std::string& file);
  /** *this = o, o of this map's class (loadFromHmap). */
  virtual void assignFrom(const CElevationGridMap& o) { *this = o; }
  /** Whether `file` names a binary map (ends in .hmap). */
  static bool isHmapFile(const std::string& file);

  // --- likelihood -------------------------------------------------------------------
  /** Sum over selected feet of log max(rho, N(z; 0, sigma_z)). */
  double footContactsLogLikelihood(const hmcl::obs::CObservationFootContacts& obs,
                                   const mrpt::poses::CPose3D& robotPose) const;

  /** Linearized contact model for the filter's contact proposal: for each selected foot
   *  inside the map, the height residual r = d_z - M(d_x, d_y) at `robotPose` and its
   *  derivatives w.r.t. a world-frame correction (dz, rotation about world x, rotation
   *  about world y through the base origin): J = [1, d_y - p_y, -(d_x - p_x)].
   *  Returns the number of feet written (at most 4); `outside` (optional) receives the
   *  number of selected feet that fell outside the grid. */
  std::size_t contactResiduals(const hmcl::obs::CObservationFootContacts& obs,
                               const mrpt::poses::CPose3D& robotPose, double r[4], double J[4][3],
                               std::size_t* outside = nullptr) const;

  /** Batch form of footContactsLogLikelihood (IBatchLikelihood). */
  std::unique_ptr<const Batch> prepareBatch(const mrpt::obs::CObservation& obs) const override;
  std::unique_ptr<const Batch> prepareBatchIn(const mrpt::obs::CObservation& obs,
                                              const TPoseRegion& region) const override;

  /** Whether this map's foot-height likelihood is in use (a class map in HL-C mode
   *  keeps its heights for display only); the filter marginalizes z, roll and pitch
   *  against the first map that provides geometry. */
  virtual bool providesGeometry() const { return true; }

  // --- IVerticalLikelihood: the standing feet's heights, marginalized by the filter --------
  bool weighsVertical() const override { return providesGeometry() && !isEmpty(); }
  /** For a CObservationFootContacts: its selected feet in the base frame and this map's
   *  height model (sigma_z, rho, outside likelihood). */
  std::optional<TVertical> prepareVertical(const mrpt::obs::CObservation& obs,
                                           const TPoseRegion* region) const override;
  bool floorHeight(double x, double y, double& z) const override { return height(x, y, z); }

  // --- IPoseSampler -----------------------------------------------------------------
  TPoseRegion extent() const override;
  /** For a CObservationFootContacts: uniform over the cells of `region` whose height is
   *  known (by rejection), yaw uniform. */
  bool samplePoses(const mrpt::obs::CObservation& obs, const TPoseRegion& region, std::size_t n,
                   uint64_t seed, double* x, double* y, double* yaw, double* logq) const override;

  // --- CMetricMap -------------------------------------------------------------------
  bool isEmpty() const override { return m_z.empty() && !m_tiles; }
  void saveMetricMapRepresentationToFile(const std::string& filNamePrefix) const override;
  std::string asString() const override;
  void getVisualizationInto(mrpt::opengl::CSetOfObjects& outObj) const override;

  /** Shared by the grid maps' ini IO: reads the grid and image keys (resolution, x_min,
   *  y_min, height_scale, height_offset) of a `_creationOpts` section. */
  static void readGridKeys(const mrpt::config::CConfigFileBase& src, const std::string& section,
                           double& resolution, double& x_min, double& y_min, TImageParams& image);
  /** Writes `file = <file>` and, for a PNG (`image` given), the grid and image keys, then
   *  (after `likelihoodHeader`) the elevation likelihood keys. */
  void writeGridKeys(std::ostream& f, const std::string& file, const TImageParams* image,
                     const std::string& likelihoodHeader) const;
  /** Loads the heights from a PNG and averages them over the foot sole (foot_radius). */
  void loadHeights(const std::string& file, double resolution, double x_min, double y_min,
                   const TImageParams& image, const TElevationLikelihoodOptions& lo);
  /** Grid layout asked for in a map definition: as the file has it (dense for PNG), or
   *  converted. */
  enum class Layout : uint8_t
  {
    AsStored = 0,
    Dense = 1,
    Tiled = 2
  };
  /** Reads `layout` (dense | tiled) of a `_creationOpts` section and checks that a .hmap
   *  `file` comes without the grid keys it holds itself. */
  static Layout readLayoutKey(const mrpt::config::CConfigFileBase& src, const std::string& section,
                              const std::string& file);
  /** After a load: the likelihood options, the foot-sole smoothing (PNG maps are smoothed
   *  while dense), the layout asked for. */
  void finishLoad(const TElevationLikelihoodOptions& lo, Layout layout, bool smoothed);

  MAP_DEFINITION_START(CElevationGridMap)
  std::string file;  ///< resolved path of the PNG or .hmap
  Layout layout = Layout::AsStored;
  double resolution = 0.02, x_min = 0, y_min = 0;
  TImageParams image;
  TElevationLikelihoodOptions likelihoodOpts;
  MAP_DEFINITION_END(CElevationGridMap)

 protected:
  std::optional<GridTiles> m_tiles;  ///< set: the tiled layout (m_z empty)
  /** A dense window of per-cell values of a tiled map: cells [ix0, ix0 + nx) x
   *  [iy0, iy0 + ny) of the tiles of a given version. */
  template <class T>
  struct TWindow
  {
    std::vector<T> v;
    long ix0 = 0, iy0 = 0, nx = 0, ny = 0;
    uint64_t version = 0;
  };
  /** The last window, shared with the batches using it; a copy of the map starts without. */
  template <class T>
  struct TWindowCache
  {
    std::shared_ptr<const TWindow<T>> w;
    std::mutex m;
    TWindowCache() = default;
    TWindowCache(const TWindowCache&) {}
    TWindowCache& operator=(const TWindowCache&)
    {
      w.reset();
      return *this;
    }
  };
  /** The cache's window covering the region (built with `value(ix, iy)` if it does not),
   *  or nullptr for a region too large for a window. Locks the cache. */
  template <class T, class F>
  std::shared_ptr<const TWindow<T>> windowOver(TWindowCache<T>& cache, double x0, double x1,
                                               double y0, double y1, const F& value) const
  {
    long ix0, ix1, iy0, iy1, a0, a1, b0, b1;
    if (!m_tiles || !regionCells(x0, x1, y0, y1, ix0, ix1, iy0, iy1)) return nullptr;
    std::lock_guard<std::mutex> lock(cache.m);
    const auto& w = cache.w;
    if (w && w->version == m_tiles->version() && ix0 >= w->ix0 && iy0 >= w->iy0 &&
        ix1 < w->ix0 + w->nx && iy1 < w->iy0 + w->ny)
      return w;
    if (!windowCells(ix0, ix1, iy0, iy1, a0, a1, b0, b1)) return nullptr;
    auto n = std::make_shared<TWindow<T>>();
    n->ix0 = a0, n->iy0 = b0, n->nx = a1 - a0 + 1, n->ny = b1 - b0 + 1;
    n->version = m_tiles->version();
    n->v.resize(std::size_t(n->nx * n->ny));
    for (long iy = 0; iy < n->ny; ++iy)
      for (long ix = 0; ix < n->nx; ++ix)
        n->v[std::size_t(iy * n->nx + ix)] = value(a0 + ix, b0 + iy);
    cache.w = n;
    return n;
  }
  /** The cells [ix0, ix1] x [iy0, iy1] around a region, clipped to the grid (two cells at
   *  least each way); false for an empty region. */
  bool regionCells(double x0, double x1, double y0, double y1, long& ix0, long& ix1, long& iy0,
                   long& iy1) const;
  /** A window for cells [ix0, ix1] x [iy0, iy1] with room for the cloud to move (half its
   *  size each way, 1 m at least), clipped to the grid: cells [a0, a1] x [b0, b1]; false
   *  when it would exceed kMaxWindowCells. */
  bool windowCells(long ix0, long ix1, long iy0, long iy1, long& a0, long& a1, long& b0,
                   long& b1) const;
  /** prepareBatch, for poses within `region` if given. */
  std::unique_ptr<const Batch> prepareElevation(const mrpt::obs::CObservation& obs,
                                                const TPoseRegion* region) const;
  /** Frees the dense heights (once m_tiles holds them). */
  void dropDenseHeights() { m_z = {}; }

 private:
  double m_xMin = 0, m_yMin = 0, m_res = 0.02;
  std::size_t m_nx = 0, m_ny = 0;
  std::vector<float> m_z;
  TImageParams m_image;
  mutable TWindowCache<float> m_window;  ///< kernelGridOver's heights

  void internal_clear() override;
  bool internal_insertObservation(
      const mrpt::obs::CObservation& obs,
      const std::optional<const mrpt::poses::CPose3D>& robotPose) override;
  double internal_computeObservationLikelihood(
      const mrpt::obs::CObservation& obs, const mrpt::poses::CPose3D& takenFrom) const override;
  bool internal_canComputeObservationLikelihood(const mrpt::obs::CObservation& obs) const override;
};

}  // namespace hmcl::maps
