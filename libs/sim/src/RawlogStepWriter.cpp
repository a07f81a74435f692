// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/obs/robot_pose.h>
#include <hmcl/sim/RawlogStepWriter.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/obs/CObservationRobotPose.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/serialization/CArchive.h>

#include <stdexcept>

namespace hmcl::sim
{
RawlogStepWriter::RawlogStepWriter(const std::string& rawlogFile, const TReportedCovOptions& c,
                                   double gtNoiseXyz, double gtNoiseDeg, uint32_t seed)
    : m_cov(c), m_gtXyz(gtNoiseXyz), m_gtRad(gtNoiseDeg * M_PI / 180), m_gtRng(seed)
{
  if (!m_out.open(rawlogFile)) throw std::runtime_error("cannot write '" + rawlogFile + "'");
}

void RawlogStepWriter::write(double t, const hmcl::obs::CObservationFootContacts::Ptr& feet,
                             const mrpt::poses::CPose3D& exactTruth,
                             const mrpt::poses::CPose3D& odom)
{
  // what a motion-capture system records of the true pose
  mrpt::poses::CPose3D truth = exactTruth;
  if (m_gtXyz > 0 || m_gtRad > 0)
  {
    auto g = [&](double s) { return s * m_gtRng.drawGaussian1D_normalized(); };
    const double dx = g(m_gtXyz), dy = g(m_gtXyz), dz = g(m_gtXyz);
    const double dyaw = g(m_gtRad), dpitch = g(m_gtRad), droll = g(m_gtRad);
    truth = mrpt::poses::CPose3D(exactTruth.x() + dx, exactTruth.y() + dy, exactTruth.z() + dz,
                                 exactTruth.yaw() + dyaw, exactTruth.pitch() + dpitch,
                                 exactTruth.roll() + droll);
  }
  const bool first = m_gt.empty();
  const auto stamp = mrpt::Clock::fromDouble(t);
  mrpt::obs::CActionCollection acts;
  mrpt::obs::CActionRobotMovement3D mv;
  mv.timestamp = stamp;
  mv.estimationMethod = mrpt::obs::CActionRobotMovement3D::emOdometry;
  const mrpt::poses::CPose3D inc = first ? mrpt::poses::CPose3D() : odom - m_prevOdo;
  mv.poseChange.mean = inc;
  mv.poseChange.cov = m_cov.covariance(first ? 0.0 : inc.norm());
  if (first) mv.poseChange.cov *= 1e-6;
  acts.insert(mv);
  m_prevOdo = odom;

  mrpt::obs::CSensoryFrame sf;
  feet->timestamp = stamp;
  sf.insert(feet);
  sf.insert(hmcl::obs::robotPose("ground_truth", truth, stamp));
  sf.insert(hmcl::obs::robotPose("odometry", odom, stamp));
  auto arch = mrpt::serialization::archiveFrom(m_out);
  arch << acts << sf;
  m_gt.push_back({t, truth});
  m_odo.push_back({t, odom});
}

void RawlogStepWriter::finish(const std::string& outDir)
{
  m_out.close();
  hmcl::eval::save_tum(outDir + "/ground_truth.tum", m_gt);
  hmcl::eval::save_tum(outDir + "/odometry.tum", m_odo);
}
}  // namespace hmcl::sim
