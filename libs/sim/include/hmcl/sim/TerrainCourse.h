// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/maps/CElevationGridMap.h>
#include <hmcl/maps/CTerrainClassGridMap.h>
#include <mrpt/maps/CSimplePointsMap.h>
#include <mrpt/random/RandomGenerators.h>

#include <cstdint>
#include <string>
#include <vector>

namespace hmcl::sim
{
/** How a real survey differs from the terrain (doc/simulator.md, "Imperfect prior maps"):
 *  the scan registered to the world with a small rigid error, heights smoothed across
 *  edges, a few wrong cells; a class map drawn with its tile boundaries a little off and a
 *  share of cells mislabelled. All zero: an exact survey (up to its noise). */
struct TSurveyErrors
{
  double registration_xy = 0;       ///< std of the map's offset, per axis [m]
  double registration_yaw_deg = 0;  ///< std of its rotation about z [deg]
  int edge_smoothing = 0;           ///< cells across a step edge averaged over 3x3 (0/1)
  double edge_step = 0.02;          ///< [m] a height difference to a neighbour that is an edge
  double outlier_share = 0;         ///< share of cells with a wrong height ...
  double outlier_std = 0.03;        ///< ... off by N(0, this) [m]
  double class_shift = 0;           ///< std of the class layer's own offset, per axis [m]
  double class_mislabel_share = 0;  ///< share of cells labelled with a random other class
  bool any() const
  {
    return registration_xy > 0 || registration_yaw_deg > 0 || edge_smoothing > 0 ||
           outlier_share > 0 || class_shift > 0 || class_mislabel_share > 0;
  }
};

/** The survey's registration error (TSurveyErrors::registration_*): a rigid offset and a
 *  rotation about z, drawn from `rng` (offset x, y, then yaw), about the point (cx, cy). A
 *  map point m is the world point toWorld(m); with no error both maps are the identity. */
struct SurveyRegistration
{
  SurveyRegistration(const TSurveyErrors& e, mrpt::random::CRandomGenerator& rng, double cx = 0,
                     double cy = 0);
  void toWorld(double& x, double& y) const;
  void toMap(double& x, double& y) const;

 private:
  double m_ox = 0, m_oy = 0, m_c = 1, m_s = 0, m_cx = 0, m_cy = 0;
  bool m_identity = true;
};

/** A terrestrial laser scan of the course (TerrainCourse::scan): the survey as the
 *  scanner sees it, before any gridding. */
struct TScanOptions
{
  /** Scan positions: the corners of the surveyed bounds moved `inset` inwards, then the
   *  middles of the two sides along x, then of the two along y (up to 8). */
  int stations = 6;
  double inset = 0.0;             ///< [m] from the bounds towards the centre
  double head_height = 1.5;       ///< [m] the scanner's optical centre above the ground
  double angular_step_deg = 0.2;  ///< between neighbouring beams, azimuth and elevation
  double max_range = 15;          ///< [m]
  double range_noise = 0.004;     ///< [m] per point along the beam (BLK360: 4 mm at 10 m)
  double outlier_share = 0.002;   ///< mixed pixels: a share of points moved along the beam ...
  double outlier_range = 0.3;     ///< ... by up to this much [m]
};

/** A terrain course as data: a list of height primitives read from a course file,
 *  applied in order over flat ground (height 0). The true terrain is the exact
 *  piecewise function; the prior map is a rasterized survey of it.
 *
 *  Course file (one primitive per line, '#' comments, lengths in metres):
 *  \code
 *  bounds      xmin xmax ymin ymax        # extent of the surveyed map
 *  resolution  r                          # survey grid resolution
 *  region NAME xmin xmax ymin ymax        # a named evaluation region (e.g. course)
 *  walk        x1 y1 x2 y2 ...            # optional: the course's own closed loop of goals
 *                                         # (haptic-simulate --course walks it)
 *  ramp        x0 x1 ymin ymax z0 z1      # set: plane rising linearly from z0 at x0 to z1 at x1
 *  box         xmin xmax ymin ymax z      # set: height z
 *  addbox      xmin xmax ymin ymax dz     # add dz
 *  polygon     z  x1 y1 x2 y2 ...         # set: height z inside the polygon
 *  addpolygon  dz x1 y1 x2 y2 ...         # add dz inside the polygon
 *  classes     NAME1 NAME2 ...            # terrain classes (materials), in map order
 *  colors      RRGGBB RRGGBB ...          # optional: their colours in the class map image
 *  material    NAME                       # the class of the whole ground ...
 *  material    NAME xmin xmax ymin ymax   # ... or of a box (later lines win)
 *  material    NAME polygon x1 y1 x2 y2 ... # ... or of a polygon
 *  \endcode */
class TerrainCourse
{
 public:
  struct Region
  {
    std::string name;
    double x_min, x_max, y_min, y_max;
  };

  /** Parses a course file; throws "file:line: reason". */
  static TerrainCourse load(const std::string& file);
  /** Parses course text (`origin` names it in error messages). */
  static TerrainCourse parse(const std::string& text, const std::string& origin);

  /** Exact terrain height at (x, y). */
  double height(double x, double y) const;
  /** Max minus min height within `radius` of (x, y) (sampled), for foothold choice. */
  double roughness(double x, double y, double radius) const;

  /** The survey: heights at cell centres plus N(0, noise_std) per cell (seeded), with the
   *  errors of a real survey when `e` sets them. */
  hmcl::maps::CElevationGridMap survey(double noise_std, uint32_t seed,
                                       const TSurveyErrors& e = {}) const;

  /** The point cloud a laser scanner records from `o.stations` positions: the first
   *  surface along each beam (so blocks and ridges cast shadows), range noise, a few
   *  outliers, in the survey's frame (registered with the errors `e`, as survey()).
   *  Seeded by `seed` (the survey's). */
  mrpt::maps::CSimplePointsMap scan(const TScanOptions& o, uint32_t seed,
                                    const TSurveyErrors& e = {}) const;
  /** The class map Mc on the grid of `heights`: this course's classes and colours, the
   *  class layer `cls` (as CTerrainClassGridMap::setClassLayer takes it). */
  hmcl::maps::CTerrainClassGridMap classMap(const hmcl::maps::CElevationGridMap& heights,
                                            const std::vector<uint8_t>& cls) const;
  /** Terrain classes of the course (empty: no material layer). */
  const std::vector<std::string>& classes() const { return m_classes; }
  /** Hex RGB colours of the classes (empty: the map's default palette). */
  const std::vector<std::string>& classColors() const { return m_colors; }
  /** Index into classes() of the material at (x, y), or -1 (no material layer). */
  int materialAt(double x, double y) const;
  /** The class layer on the survey's grid (cell centres), row-major from the bottom row,
   *  with the errors of a hand-labelled class map when `e` sets them. */
  std::vector<uint8_t> classSurvey(const TSurveyErrors& e = {}, uint32_t seed = 0) const;

  double x_min = -1, x_max = 1, y_min = -1, y_max = 1, resolution = 0.02;
  std::vector<Region> regions;
  const Region* region(const std::string& name) const;
  /** The course's own loop of goals (`walk`; empty: none). */
  struct Goal
  {
    double x, y;
  };
  std::vector<Goal> walk;

 private:
  enum class Kind
  {
    Ramp,
    Box,
    Polygon
  };
  struct Primitive
  {
    Kind kind;
    bool add;
    double x0, x1, y0, y1, z0, z1;  // bbox (and ramp ends)
    std::vector<double> px, py;     // polygon
    bool inside(double x, double y) const;
    double value(double x) const;
  };
  std::vector<Primitive> m_prims;
  struct MaterialBox
  {
    int cls;
    double x0, x1, y0, y1;       // the box, or the polygon's bounding box
    std::vector<double> px, py;  // a polygon (empty: the box)
  };
  std::vector<std::string> m_classes, m_colors;
  std::vector<MaterialBox> m_materials;
};

}  // namespace hmcl::sim
