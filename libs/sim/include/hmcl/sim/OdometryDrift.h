// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/obs/increment_cov.h>
#include <mrpt/config/CLoadableOptions.h>
#include <mrpt/math/CMatrixFixed.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/random/RandomGenerators.h>

namespace hmcl::sim
{
/** Hidden error model of a TSIF-like leg-inertial odometry (doc/simulator.md):
 *  - yaw: gyro bias (constant per run, plus a slow random walk) and white rate noise;
 *  - xy: the true displacement rotated by the current yaw error, a scale error and a
 *    random walk growing with distance;
 *  - z: upward drift proportional to distance walked plus a random walk;
 *  - roll/pitch: observable from gravity, so only a small bounded (Gauss-Markov) error. */
struct TOdometryDriftOptions : public mrpt::config::CLoadableOptions
{
  double gyro_bias_deg_s = 0.01;       ///< turn-on gyro bias [deg/s] (per trial override)
  double gyro_bias_rw_deg_s = 0.0005;  ///< bias random walk [deg/s per sqrt(s)]
  double yaw_rw_deg = 0.05;            ///< yaw angle random walk [deg per sqrt(s)]
  double xy_scale_error = 0.01;        ///< relative error of walked distance
  double xy_rw = 0.01;                 ///< xy random walk [m per sqrt(m walked)]
  double z_drift_per_m = 0.015;        ///< upward drift [m per m walked]
  double z_drift_per_s = 0.0;          ///< upward drift [m/s] (impacts while turning)
  double z_rw = 0.005;                 ///< z random walk [m per sqrt(m walked)]
  double rollpitch_std_deg = 0.3;      ///< bounded roll/pitch error [deg]
  double rollpitch_tau_s = 20.0;       ///< its correlation time [s]
  double slip_error_gain = 0.5;        ///< fraction of a foot slip that enters the odometry

  void loadFromConfigFile(const mrpt::config::CConfigFileBase& c, const std::string& s) override;
  void dumpToTextStream(std::ostream& out) const override;
};

/** The covariance the odometry *reports* per step (what an estimator would claim,
 *  blind to its own biases), in MRPT order x y z yaw pitch roll, increment frame. */
struct TReportedCovOptions : public mrpt::config::CLoadableOptions,
                             public hmcl::obs::TIncrementCovModel
{
  void loadFromConfigFile(const mrpt::config::CConfigFileBase& c, const std::string& s) override;
  void dumpToTextStream(std::ostream& out) const override;
};

/** Integrates the true trajectory into a drifting odometry trajectory. */
class OdometryDrift
{
 public:
  OdometryDrift(const TOdometryDriftOptions& o, uint32_t seed);
  /** Starts the odometry at the true pose (the paper initializes from motion capture). */
  void reset(const mrpt::poses::CPose3D& truePose);
  /** Advances by one step of `dt` seconds to the new true pose; `slip` is an extra
   *  spurious world-frame displacement the leg odometry picked up (foot slip). */
  const mrpt::poses::CPose3D& step(const mrpt::poses::CPose3D& truePose, double dt,
                                   double slipX = 0, double slipY = 0);
  /** The robot is carried to `truePose` (a kidnapping): the odometry does not see it; its
   *  pose stays, and later steps are integrated in its own, now wrong, frame. */
  void carry(const mrpt::poses::CPose3D& truePose);
  const mrpt::poses::CPose3D& pose() const { return m_odo; }

 private:
  TOdometryDriftOptions m_o;
  mrpt::random::CRandomGenerator m_rng;
  mrpt::poses::CPose3D m_prevTrue, m_odo;
  double m_yawErr = 0, m_bias = 0, m_rollErr = 0, m_pitchErr = 0;
};

}  // namespace hmcl::sim
