// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/maps/CElevationGridMap.h>
#include <hmcl/obs/CObservationTerrainClass.h>

#include <array>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

namespace hmcl::maps
{
/** Which terms the class map contributes (the paper's HL-G, HL-GC and HL-C). */
enum class HapticMode : uint8_t
{
  Geometry = 0,       ///< HL-G: elevation likelihood only
  GeometryClass = 1,  ///< HL-GC: elevation x class (paper eq. 8)
  Class = 2           ///< HL-C: class likelihood only (z, roll, pitch left to odometry)
};
HapticMode parseHapticMode(const std::string& s, const std::string& where);
const char* toString(HapticMode m);

/** How a class estimate is turned into a likelihood. */
enum class ClassVariant : uint8_t
{
  Argmax = 0,  ///< paper eqs. 6-7: the most likely class only
  Soft = 1     ///< sum over classes of p(c) times the class-c likelihood
};

/** Options of the terrain-class likelihood (paper eqs. 6-8). */
struct TClassLikelihoodOptions : public mrpt::config::CLoadableOptions
{
  HapticMode mode = HapticMode::GeometryClass;
  /** Soft by default: measured better than the paper's argmax on every Experiment 3 trial
   *  (doc/results.md). */
  ClassVariant variant = ClassVariant::Soft;
  /** Std. dev. of the distance to the nearest cell of the detected class [m]; paper 5 cm. */
  double sigma_c = 0.05;
  /** Floor of the per-foot class likelihood [1/m], as rho for the heights: a wrong class
   *  estimate must not zero a particle. Default N(3 sigma_c; 0, sigma_c). */
  double rho_c = 0.08864;
  /** Per-foot class likelihood [1/m] outside the grid or where the map has no class. */
  double outside_likelihood = 0.08864;

  void loadFromConfigFile(const mrpt::config::CConfigFileBase& c, const std::string& s) override;
  void dumpToTextStream(std::ostream& out) const override;
  /** Likelihood of a foot whose nearest cell of the detected class is `dist` metres away
   *  (0 when the foot stands on it): N(dist; 0, sigma_c) up to floorRadius(), 0 beyond,
   *  where the floor rho_c takes over: so a class map needs each class's distances only
   *  up to that radius. */
  double classLikelihood(double dist) const;
  /** The distance where N(d; 0, sigma_c) falls to rho_c (3 sigma_c for the default
   *  rho_c); +inf when rho_c = 0. */
  double floorRadius() const;
};

/** Prior map Mc: a 2.5D grid with an elevation (as CElevationGridMap, whose likelihood it
 *  keeps) and a terrain class per cell. It weighs CObservationTerrainClass with the
 *  paper's class likelihood; the distance to the nearest cell of each class, nc(Mc, d),
 *  is a per-class distance transform computed at load (cv::distanceTransform), so a
 *  lookup is O(1).
 *
 *  Class image: an RGB PNG on the same grid as the height PNG (row 0 = y max), each
 *  pixel one of the colours named in the ini; any other colour is an error.
 *  \code
 *  [MAPS]
 *  terrainClassGridMap_count = 1
 *  [MAPS_terrainClassGridMap_00_creationOpts]
 *  file         = map_class.png          // 16-bit heights, as elevationGridMap
 *  class_file   = map_class_classes.png  // RGB, one colour per class
 *  classes      = gum carpet pvc          // class names ...
 *  class_colors = 9467bd ff7f0e 7f7f7f    // ... and their colours (hex RGB)
 *  resolution = 0.02
 *  x_min = 0
 *  y_min = 0
 *  height_scale = 0.0001
 *  height_offset = -0.01
 *  [MAPS_terrainClassGridMap_00_likelihoodOpts]
 *  sigma_z = 0.01       // elevation term, as elevationGridMap
 *  [MAPS_terrainClassGridMap_00_classLikelihoodOpts]
 *  mode    = HL-GC      // HL-G | HL-GC | HL-C
 *  variant = soft       // soft | argmax
 *  sigma_c = 0.05
 *  \endcode */
class CTerrainClassGridMap : public CElevationGridMap
{
  DEFINE_SERIALIZABLE(CTerrainClassGridMap, hmcl::maps)

 public:
  static constexpr uint8_t kNoClass = 255;

  CTerrainClassGridMap() = default;
  /** A flat grid at z0 whose cells all have class `cls`. */
  CTerrainClassGridMap(double xMin, double yMin, double resolution, std::size_t nx, std::size_t ny,
                       std::vector<std::string> classes, uint8_t cls = 0);

  TClassLikelihoodOptions classOptions;

  const std::vector<std::string>& classes() const { return m_classes; }
  /** Class index of a cell (kNoClass if none). */
  uint8_t classCell(std::size_t ix, std::size_t iy) const
  {
    if (!tiles()) return m_cls[iy * sizeX() + ix];
    ensurePalette();
    return paletteClass(tiles()->paletteEntry(long(ix), long(iy)));
  }
  /** Whether the map has a class layer. */
  bool hasClasses() const { return !m_cls.empty() || tiles(); }
  /** Sets the whole class layer (size sizeX() x sizeY(), values < classes().size() or
   *  kNoClass) and recomputes the distance transforms. */
  void setClassLayer(const std::vector<uint8_t>& cls);
  /** Takes heights from an elevation map on the same grid. */
  void setElevation(const CElevationGridMap& e);

  /** Class index at (x, y) (nearest cell), or -1 outside the grid / unclassified. */
  int classAt(double x, double y) const;
  /** Distance [m] from (x, y) to the centre of the nearest cell of class c (0 on it);
   *  +inf if the map has no such cell or (x, y) is outside. O(1). A tiled map keeps the
   *  distances up to classOptions.floorRadius() only (+inf beyond), and none from an
   *  unclassified cell. */
  double distanceToClass(double x, double y, std::size_t c) const;

  /** Sum over feet with an estimate of log max(rho_c, class likelihood). */
  double terrainClassLogLikelihood(const hmcl::obs::CObservationTerrainClass& obs,
                                   const mrpt::poses::CPose3D& robotPose) const;

  /** Batch form of both likelihoods (IBatchLikelihood). */
  std::unique_ptr<const Batch> prepareBatch(const mrpt::obs::CObservation& obs) const override;
  std::unique_ptr<const Batch> prepareBatchIn(const mrpt::obs::CObservation& obs,
                                              const TPoseRegion& region) const override;

  /** For a CObservationTerrainClass (and a class likelihood in use): poses that put a
   *  classified foot on a cell of the class it felt. Per draw: a foot with an estimate,
   *  a class c ~ (1 - 0.1) p(c) + 0.1 / K (a wrong estimate must not exclude the true
   *  place), a cell of class c within `region` uniformly, the foot uniformly within it, a
   *  yaw uniformly, the base where that puts it. log q is the mixture's density over all
   *  feet with an estimate. Any other observation: as CElevationGridMap. */
  bool samplePoses(const mrpt::obs::CObservation& obs, const TPoseRegion& region, std::size_t n,
                   uint64_t seed, double* x, double* y, double* yaw, double* logq) const override;
  /** Whether the elevation term is used (HL-G, HL-GC). */
  bool providesGeometry() const override { return classOptions.mode != HapticMode::Class; }

  /** The tiled layout keeps, per cell, an entry of a palette of the distinct class
   *  neighbourhoods (a class and the distances to the others up to the floor radius):
   *  2 bytes a cell instead of a distance per class. Tiles with a known height or a class
   *  are kept. */
  void makeTiled() override;
  /** A tiled class map: heights from `tiles` (as CElevationGridMap::setTiles), the class of
   *  each cell of its stored tiles from `cls` (kNoClass: none). */
  void setTiles(double xMin, double yMin, double resolution, GridTiles tiles,
                std::vector<std::string> classes, const std::function<uint8_t(long, long)>& cls);
  void makeDense() override;
  std::size_t gridBytes() const override;
  /** Number of palette entries (tiled layout; entry 0 is "no class"): the distinct class
   *  neighbourhoods of the map. */
  std::size_t paletteSize() const { return m_pal.cls.size(); }
  void assignFrom(const CElevationGridMap& o) override
  {
    *this = dynamic_cast<const CTerrainClassGridMap&>(o);
  }
  // --- IO ---------------------------------------------------------------------------
  /** Default palette (one colour per class, cycling). */
  static std::array<uint8_t, 3> defaultColor(std::size_t i);
  /** A hex RGB colour ("ff8000" or "#ff8000"); throws naming `where` otherwise. */
  static std::array<uint8_t, 3> parseColor(const std::string& hex, const std::string& where);
  const std::vector<std::array<uint8_t, 3>>& colors() const { return m_colors; }
  void setColors(std::vector<std::array<uint8_t, 3>> c);
  /** Loads the RGB class image; throws naming the file, the pixel and its colour. */
  void loadClassPNG(const std::string& file, const std::vector<std::string>& classes,
                    const std::vector<std::array<uint8_t, 3>>& colors);
  /** Writes the class layer as an RGB PNG (unclassified cells black). */
  void saveClassPNG(const std::string& file) const;
  /** Writes `<dir>/<name>.png` (heights), `<dir>/<name>_classes.png` (or `<dir>/<name>.hmap`,
   *  tiled) and `<dir>/<name>.ini` declaring this map. */
  void saveWithIni(const std::string& dir, const std::string& name,
                   MapFormat format = MapFormat::Png) const;

  std::string asString() const override;
  void getVisualizationInto(mrpt::opengl::CSetOfObjects& outObj) const override;
  void saveMetricMapRepresentationToFile(const std::string& filNamePrefix) const override;

  MAP_DEFINITION_START(CTerrainClassGridMap)
  std::string file, class_file;  ///< resolved paths
  Layout layout = Layout::AsStored;
  std::vector<std::string> classes;
  std::vector<std::array<uint8_t, 3>> class_colors;
  double resolution = 0.02, x_min = 0, y_min = 0;
  TImageParams image;
  TElevationLikelihoodOptions likelihoodOpts;
  TClassLikelihoodOptions classLikelihoodOpts;
  MAP_DEFINITION_END(CTerrainClassGridMap)

 private:
  std::vector<std::string> m_classes;
  std::vector<std::array<uint8_t, 3>> m_colors;
  std::vector<uint8_t> m_cls;
  /** Per class: distance [m] from each cell centre to the nearest cell of that class
   *  (+inf if the class is absent). */
  std::vector<std::vector<float>> m_dist;
  void computeDistanceTransforms();
  /** Per cell, per class: classLikelihood(distance) as float, for the batch path; built on
   *  first use and again when sigma_c or the class layer changes (thread-safe). (The step's
   *  memo of log-likelihoods per cell belongs to the prepared batch.) */
  struct TLikTable
  {
    std::vector<float> v;
    double sigma = -1, rho = -1;
    std::mutex m;
    TLikTable() = default;
    TLikTable(const TLikTable& o) : v(o.v), sigma(o.sigma), rho(o.rho) {}
    TLikTable& operator=(const TLikTable& o)
    {
      v = o.v, sigma = o.sigma, rho = o.rho;
      return *this;
    }
  };
  mutable TLikTable m_lik;
  /** Tiled layout: the palette of class neighbourhoods, built for the class options it
   *  records (rebuilt when they change), and the class bytes a .hmap brought, per stored
   *  tile, until the palette is built from them. */
  struct TPalette
  {
    std::vector<uint8_t> cls;  ///< per entry: its class (kNoClass for entry 0)
    std::vector<float> dist;   ///< per entry, per class: distance [m], +inf beyond the floor
    std::vector<float> lik;    ///< per entry, per class: classLikelihood(dist)
    double sigma = -1, rho = -1;
    std::vector<uint8_t> pending;
    std::mutex m;
    TPalette() = default;
    TPalette(const TPalette& o)
        : cls(o.cls), dist(o.dist), lik(o.lik), sigma(o.sigma), rho(o.rho), pending(o.pending)
    {
    }
    TPalette& operator=(const TPalette& o)
    {
      cls = o.cls, dist = o.dist, lik = o.lik, sigma = o.sigma, rho = o.rho, pending = o.pending;
      return *this;
    }
  };
  mutable TPalette m_pal;
  mutable TWindowCache<uint32_t> m_entryWindow;  ///< palette entries of a region
  std::unique_ptr<const Batch> prepareClass(const mrpt::obs::CObservation& obs,
                                            const TPoseRegion* region) const;
  uint8_t paletteClass(uint32_t e) const { return e < m_pal.cls.size() ? m_pal.cls[e] : kNoClass; }
  /** Builds the palette and the tiles' entries from the class of each cell of the stored
   *  tiles. */
  void buildPalette(const std::function<uint8_t(long ix, long iy)>& cls) const;
  /** Builds the palette if it is missing or stale (class options changed). */
  void ensurePalette() const;
  /** The likelihood table (built if needed). */
  const std::vector<float>& likelihoodTable() const;
  /** The observation's class indices mapped to this map's (-1: unknown), by name; empty
   *  when the observation lists exactly this map's classes (the identity, the usual case:
   *  no mapping is built per particle). */
  std::vector<int> classIndexMap(const hmcl::obs::CObservationTerrainClass& o) const;
  /** One foot's estimate `p` as weights over this map's classes (w, classes().size()
   *  entries) plus the returned constant: L = constant + sum_c w[c] classLikelihood(d_c).
   *  Soft: w = the probabilities of the classes the map knows, constant = the rest x rho_c;
   *  argmax: w = 1 for the most probable class, or constant = rho_c if the map lacks it. */
  double classWeights(const std::vector<float>& p, const std::vector<int>& toMap, double* w) const;
  /** log max(rho_c, L) of one foot's estimate `p` at world (gx, gy); `toMap` as returned
   *  by classIndexMap(). */
  double footClassLogLikelihood(const std::vector<float>& p, const std::vector<int>& toMap,
                                double gx, double gy) const;

  double internal_computeObservationLikelihood(
      const mrpt::obs::CObservation& obs, const mrpt::poses::CPose3D& takenFrom) const override;
  bool internal_canComputeObservationLikelihood(const mrpt::obs::CObservation& obs) const override;
};

}  // namespace hmcl::maps
