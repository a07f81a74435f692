// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/localize/Pipeline.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <mrpt/maps/CMultiMetricMap.h>
#include <mrpt/poses/CPose3D.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <iosfwd>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace hmcl::viewer
{
/** A mode of the particle set at a step: its weight and x-y Gaussian (hypotheses.csv). */
struct TMode
{
  double weight = 0;
  double x = 0, y = 0;
  Eigen::Matrix2d cov_xy = Eigen::Matrix2d::Zero();
};

/** The particles of a step (at most TRunOptions::max_particles of them, an evenly strided
 *  subset) and each one's colour value in [0, 1]: its log-weight, or, when the step
 *  resampled (all weights equal), the log-likelihood its pose earned from the step's
 *  observations; 0 at the set's 2 % quantile (or kWeightSpanNats below the largest, if
 *  higher), 1 at the largest. */
struct TParticleCloud
{
  std::vector<float> x, y, z, value;
  std::size_t total = 0;        ///< particles in the filter
  bool fromLikelihood = false;  ///< value is the step's likelihood, not the weight
  static constexpr double kWeightSpanNats = 12;
};

/** Everything the viewer draws at one step. */
struct TStepView
{
  double t = 0;  ///< [s] the foot-contact stamp (the step index when there is none)
  std::optional<mrpt::poses::CPose3D> truth, odometry, estimate, best;
  std::array<hmcl::obs::TFootState, hmcl::obs::kNumFeet> feet{};
  bool hasFeet = false;
  int touchdownFoot = -1;
  /** The foot of the step's terrain-class estimate (-1: none), its classes and
   *  probabilities. */
  int classFoot = -1;
  std::vector<std::string> classNames;
  std::vector<float> classProb;
  /** Filter statistics (NaN when unknown): from --localize or the run's stats.csv. */
  double ess = std::numeric_limits<double>::quiet_NaN();
  double std_x = std::numeric_limits<double>::quiet_NaN();
  double std_y = std::numeric_limits<double>::quiet_NaN();
  double particles = std::numeric_limits<double>::quiet_NaN();
  bool resampled = false;
  std::vector<TMode> modes;
  TParticleCloud cloud;  ///< --localize only
};

/** What to open (haptic-viewer's command line). */
struct TRunOptions
{
  std::string config;    ///< ini with [MAPS] (and the filter's sections for localize)
  std::string maps_ini;  ///< read [MAPS] from this ini instead (optional)
  std::string rawlog;    ///< empty with `listen`
  std::string run_dir;   ///< a haptic-localize output directory (optional)
  std::string listen;    ///< HOST:PORT of a live localizer's POSE stream (instead of a rawlog)
  bool localize = false;
  uint32_t seed = 1;
  /** --localize: the filter's initial pose "x y z yaw pitch roll" [m, deg] over the ini's
   *  [Initialization] (as haptic-localize --initial-pose); empty: none. */
  std::string initial_pose;
  std::size_t max_particles = 4000;  ///< drawn per step (--localize)
  bool quiet = false;                ///< no progress line
};

/** A run opened for viewing: the prior maps, every step of the rawlog with what was known
 *  at it, and the trajectories. Loading reads and checks everything first; any bad input
 *  throws std::runtime_error naming the file. */
class ViewerRun
{
 public:
  void load(const TRunOptions& o, std::ostream& log);
  /** A live run: the maps only; its steps come from addLive(). */
  void loadLive(const TRunOptions& o, std::ostream& log);
  /** Appends a live localizer's step (a POSE datagram, doc/protocol.md): the estimate, the
   *  particles' variances in x and y [m^2] (an axis-aligned mode), the normalized ESS. */
  void addLive(double t, const mrpt::poses::CPose3D& estimate, double var_x, double var_y,
               double ess, bool resampled);

  const TRunOptions& options() const { return m_o; }
  mrpt::maps::CMultiMetricMap::Ptr maps;
  std::vector<TStepView> steps;
  /** What the steps hold for the whole run. */
  bool hasTruth = false, hasOdometry = false, hasFeet = false, hasEstimate = false, hasBest = false,
       hasStats = false, hasParticles = false, hasClasses = false;
  /** Per step: the estimate's translation error against the truth [m] (NaN: unknown),
   *  and the odometry's. */
  std::vector<double> errEstimate, errOdometry;
  /** A line naming what was opened, for the window title and the screenshots. */
  std::string title;

 private:
  TRunOptions m_o;
  hmcl::localize::TPipelineParams pipelineParams() const;
  /** Every step through the pipeline (observed, or with --localize filtered). */
  void replay(hmcl::localize::Pipeline& pipeline, std::vector<hmcl::localize::RawlogStep>& raw);
  void loadMaps(std::ostream& log);
  void loadRunDir(std::ostream& log);
  void computeErrors();
};

}  // namespace hmcl::viewer
