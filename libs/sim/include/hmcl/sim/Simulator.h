// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/sim/OdometryDrift.h>
#include <hmcl/sim/TerrainCourse.h>
#include <mrpt/config/CConfigFileBase.h>
#include <mrpt/math/TPoint2D.h>

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace hmcl::sim
{
/** Robot geometry and statically stable crawl gait (ANYmal-B-like; doc/simulator.md). */
struct TRobotOptions : public mrpt::config::CLoadableOptions
{
  double foot_x = 0.34;            ///< nominal |x| of the feet in the base frame [m]
  double foot_y = 0.25;            ///< nominal |y| [m]
  double base_height = 0.45;       ///< base above the mean foot height [m]
  double step_length = 0.065;      ///< base advance per touchdown [m] (stride = 4x)
  double turn_per_step_deg = 6.0;  ///< in-place turning per touchdown at corners [deg]
  double foothold_search = 0.05;   ///< half-width of the foothold search around nominal [m]
  double kin_noise = 0.01;         ///< leg-model error per axis, drawn per stance [m]
  double kin_jitter = 0.002;       ///< encoder jitter per axis and step [m]
  double kin_leg_bias = 0;         ///< per-leg calibration error per axis, fixed for a run [m]
  /** The sole sinks into the ground under its stance load by the material's static
   *  sinkage (TMaterial::staticSinkage): measured feet below the surveyed surface. */
  bool sinkage = false;
  double contact_outlier_prob = 0.01;       ///< chance a contact is off (edge, soft contact)
  double contact_outlier_std = 0.04;        ///< its z error [m]
  double slip_prob = 0.05;                  ///< chance the landing foot slips on slopes > 5 deg
  double slip_min = 0.02, slip_max = 0.06;  ///< slip distance downhill [m]
  double force_std = 8.0;                   ///< foot force noise [N]
  double mass = 30.4;                       ///< [kg]

  void loadFromConfigFile(const mrpt::config::CConfigFileBase& c, const std::string& s) override;
  void dumpToTextStream(std::ostream& out) const override;
};

/** One simulated trial: the walk's length and duration (Table 1 style). */
struct TTrialOptions
{
  int id = 1;
  double distance = 60;            ///< [m] walked (translation only)
  double duration = 500;           ///< [s]
  TOdometryDriftOptions odometry;  ///< drift model for this trial
};

/** Everything `haptic-simulate --config F --trial N` reads from F. */
struct TSimulationOptions
{
  std::string course_file;                      ///< resolved path
  std::vector<mrpt::math::TPoint2D> waypoints;  ///< closed loop, walked repeatedly
  TRobotOptions robot;
  TReportedCovOptions reported_cov;
  double survey_noise = 0.003;  ///< survey (prior map) noise per cell [m]
  uint32_t survey_seed = 7;     ///< the survey is one fixed scan of the course
  TSurveyErrors survey_errors;  ///< [Survey]: how the survey differs from the terrain
  /** Also write survey.ply, the course as a laser scanner sees it ([SurveyScan]). */
  bool write_scan = false;
  TScanOptions scan;
  /** [GroundTruth]: motion-capture noise on the recorded true pose (std per axis [m], of
   *  each angle [deg]); the simulation itself uses the exact pose. */
  double gt_noise_xyz = 0, gt_noise_deg = 0;
  /** [Touchdown] materials_file: contact models of the course's classes; when set (and the
   *  course has a material layer) every landing foot records a touchdown F/T signal. */
  std::string materials_file;
  double signal_rate_hz = 400;
  TTrialOptions trial;
  /** A kidnapping (haptic-simulate --kidnap-at, --kidnap): at `step` the robot is carried
   *  by (dx, dy) [m, world] and dyaw_deg about its base; the odometry does not see it. */
  struct TKidnap
  {
    std::size_t step = 0;
    double dx = 0, dy = 0, dyaw_deg = 0;
  };
  std::optional<TKidnap> kidnap;

  /** Loads [Experiment], [Robot], [Odometry], [ReportedCovariance], [Survey] and the
   *  [Trial<N>] section (which may override [Odometry] keys). Throws naming file/key. */
  void loadFromConfigFile(const mrpt::config::CConfigFileBase& c, int trial);
  void dumpToTextStream(std::ostream& out) const;
};

/** Summary printed by haptic-simulate. */
struct TSimulationSummary
{
  std::size_t steps = 0;
  double distance = 0, duration = 0;
  double odometry_ate = 0;  ///< ATE of the odometry against ground truth [m]
  double odometry_final_error = 0;
};

/** Simulates an Experiment-1/3-style run and writes DIR/run.rawlog, ground_truth.tum,
 *  odometry.tum and the survey map (map_elevation.png + .ini; with a material layer also
 *  the class map map_class.png, map_class_classes.png + .ini). */
class Simulator
{
 public:
  Simulator(const TSimulationOptions& o, uint32_t seed);
  TSimulationSummary run(const std::string& outDir, std::ostream* progress) const;

 private:
  TSimulationOptions m_o;
  uint32_t m_seed;
};

}  // namespace hmcl::sim
