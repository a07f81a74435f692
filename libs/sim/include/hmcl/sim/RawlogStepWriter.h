// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/eval/trajectory.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/sim/OdometryDrift.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/random/RandomGenerators.h>

#include <string>

namespace hmcl::sim
{
/** Writes simulated steps in the rawlog schema (doc/rawlog.md): per step the odometry
 *  increment with the covariance the estimator reports, the foot contacts, and the
 *  ground-truth and odometry poses; keeps both trajectories for the TUM files. */
class RawlogStepWriter
{
 public:
  /** `gtNoiseXyz` [m] and `gtNoiseDeg` [deg] > 0: the recorded ground truth carries
   *  motion-capture noise (drawn from `seed`), in the rawlog and in ground_truth.tum. */
  RawlogStepWriter(const std::string& rawlogFile, const TReportedCovOptions& reportedCov,
                   double gtNoiseXyz = 0, double gtNoiseDeg = 0, uint32_t seed = 0);
  /** One step at time t [s]; the first step carries a zero increment. */
  void write(double t, const hmcl::obs::CObservationFootContacts::Ptr& feet,
             const mrpt::poses::CPose3D& truth, const mrpt::poses::CPose3D& odometry);
  /** Closes the rawlog and writes DIR/ground_truth.tum and DIR/odometry.tum. */
  void finish(const std::string& outDir);

  const hmcl::eval::Trajectory& groundTruth() const { return m_gt; }
  const hmcl::eval::Trajectory& odometry() const { return m_odo; }

 private:
  mrpt::io::CFileGZOutputStream m_out;
  TReportedCovOptions m_cov;
  double m_gtXyz = 0, m_gtRad = 0;
  mrpt::random::CRandomGenerator m_gtRng;
  mrpt::poses::CPose3D m_prevOdo;
  hmcl::eval::Trajectory m_gt, m_odo;
};
}  // namespace hmcl::sim
