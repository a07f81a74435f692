// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/viewer/ViewerRun.h>
#include <mrpt/img/CImage.h>
#include <mrpt/img/TColor.h>
#include <mrpt/opengl/CCamera.h>
#include <mrpt/opengl/COpenGLScene.h>
#include <mrpt/opengl/CSetOfObjects.h>

#include <string>
#include <utility>
#include <vector>

namespace hmcl::viewer
{
/** What the viewer shows, besides the step. */
struct TViewState
{
  std::size_t step = 0;
  bool classColours = false;  ///< the class map in its classes' colours, else heights
  bool follow = true;         ///< the camera follows the robot
  bool particles = true;
  bool help = false;  ///< the help overlay (keys)
  bool playing = false;
  double speed = 1;       ///< x kBaseRate steps per second
  bool windowed = false;  ///< in the window (play state, the controls' corner), not headless
  static constexpr double kBaseRate = 5;
};

/** Where the camera looks from (MRPT's orbit camera). */
struct TCamera
{
  double x = 0, y = 0, z = 0;  ///< point looked at [m]
  double azimuth_deg = -115, elevation_deg = 50, distance = 4;
};

/** The colours of the legend (RGB 0-255); trajectories and particles keep off the jet
 *  colormap's curve (the particles') and the map's grey-blue heights. */
namespace colours
{
const mrpt::img::TColor kTruth{0, 255, 0}, kOdometry{255, 255, 255}, kEstimate{255, 0, 255},
    kBest{255, 150, 205}, kBackground{26, 26, 31};
}

/** The keys of the window, as the help overlay and --help list them. */
const std::vector<std::pair<std::string, std::string>>& keyHelp();

/** The viewer's scene for a run: the 3D view (map, point cloud, trajectories up to the
 *  step, particles, modes' ellipses, robot), the plots column beside it and the class
 *  bars, as one mrpt::opengl scene that the window and the headless renderer
 *  (CFBORender) draw alike. */
class ViewerScene
{
 public:
  explicit ViewerScene(const ViewerRun& run);

  mrpt::opengl::COpenGLScene::Ptr scene() const { return m_scene; }
  /** Rebuilds what changes with the step and the view for a window of w x h pixels. */
  void update(const TViewState& s, int w, int h);
  /** The camera looking at the robot at `step` (follow), or over the whole run. */
  TCamera camera(std::size_t step, bool follow) const;
  /** `c` as MRPT's camera (headless rendering: CFBORender::setCamera). */
  static void toCamera(const TCamera& c, mrpt::opengl::CCamera& cam);

  /** Width of the plots column, as a share of the window. */
  static constexpr double kPlotsShare = 0.3;
  /** The class bars' inset in the 3D view [share of the window]: x, y (from the bottom),
   *  width, height. */
  static constexpr double kBars[4] = {0.005, 0.01, 0.2, 0.2};

 private:
  const ViewerRun& m_run;
  mrpt::opengl::COpenGLScene::Ptr m_scene;
  mrpt::opengl::CSetOfObjects::Ptr m_heightMesh, m_classMesh, m_dyn;
  /** Class colours by name (from the class map), for the bars. */
  std::vector<std::pair<std::string, mrpt::img::TColor>> m_classColours;
  double m_hLo = 0, m_hHi = 0;     ///< the map's height range [m]
  double m_box[4] = {0, 0, 0, 0};  ///< x0 x1 y0 y1 of the trajectories [m]

  void buildMaps();
  void buildDynamic(const TViewState& s);
  mrpt::img::CImage plots(const TViewState& s, int w, int h) const;
  mrpt::img::CImage classBars(const TStepView& v, int w, int h) const;
  void texts(const TViewState& s, double width3d);
};

}  // namespace hmcl::viewer
