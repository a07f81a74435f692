// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/sim/OdometryDrift.h>
#include <hmcl/sim/Simulator.h>
#include <mrpt/math/TPoint3D.h>

#include <iosfwd>
#include <optional>
#include <string>

namespace hmcl::sim
{
/** The paper's Experiment 2 (Sec. 6.3): a room with a wall in front of the robot and an
 *  obstacle to its right; the robot walks sideways (toward -y) in lateral steps, probing
 *  forward and to the right with its right front foot after each, then presses a button on
 *  the front wall. Everything is read from config_ini/exp2_sim.ini. */
struct TProbingOptions
{
  // [Room]
  double front_wall_x = 1.0;    ///< the front wall is the plane x = this [m]
  double right_wall_y = -1.55;  ///< the obstacle's face is the plane y = this [m]
  double right_wall_x_min = 0.3, right_wall_x_max = 1.0;  ///< its extent along x [m]
  double wall_height = 1.2;                               ///< [m]
  double room_y_min = -2.5, room_y_max = 1.0;             ///< front wall extent [m]
  mrpt::math::TPoint3D button{1.0, -1.0, 0.4};            ///< on the front wall [m]
  double cloud_spacing = 0.02;                            ///< survey point spacing [m]
  double cloud_noise = 0.003;                             ///< survey noise per point [m]
  // [Motion]
  double start_x = 0.35, start_y = 0.0;  ///< true start of the base (facing +x) [m]
  int lateral_steps = 5;                 ///< walks lateral_steps x lateral_step to the right
  double lateral_step = 0.2;             ///< [m]
  double probe_reach = 0.45;  ///< how far the probing foot can move from its foothold [m]
  double probe_height = 0.3;  ///< height of the probing contact above the floor [m]
  double step_period = 1.0;   ///< [s] per touchdown or probe
  TRobotOptions robot;
  TOdometryDriftOptions odometry;
  TReportedCovOptions reported_cov;
  uint32_t survey_seed = 7;
  TSurveyErrors survey_errors;  ///< [Survey]: registration and outliers apply to the room cloud
  double gt_noise_xyz = 0, gt_noise_deg = 0;  ///< [GroundTruth], as in TSimulationOptions
  // [Probe]: how a real room and a real probing leg differ from the ideal ones
  double wall_roughness = 0;    ///< std of the walls' deviation from their planes [m]
  double wall_tilt_deg = 0;     ///< the walls lean by this much from vertical [deg]
  double probe_overshoot = 0;   ///< mean of how far past the surface the contact is read [m] ...
  double probe_compliance = 0;  ///< ... and its std (the foot stops early or late) [m]
  double probe_kin_scale = 1;   ///< kinematic error of the outstretched leg / a standing one's

  void loadFromConfigFile(const mrpt::config::CConfigFileBase& c);
  void dumpToTextStream(std::ostream& o) const;
};

struct TProbingSummary
{
  std::size_t steps = 0, probes = 0, probe_contacts = 0;
};

/** Writes DIR/run.rawlog, ground_truth.tum, odometry.tum, the floor map
 *  (map_elevation.png/.ini), the room cloud (map_room.txt) and maps.ini declaring both. */
class ProbingSimulator
{
 public:
  ProbingSimulator(const TProbingOptions& o, uint32_t seed) : m_o(o), m_seed(seed) {}
  TProbingSummary run(const std::string& outDir) const;

 private:
  TProbingOptions m_o;
  uint32_t m_seed;
};

}  // namespace hmcl::sim
