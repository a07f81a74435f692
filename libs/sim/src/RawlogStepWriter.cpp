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
RawlogStepWriter::RawlogStepWriter(const std::string& rawlogFile, const TReportedCovOptions& c)
    : m_cov(c)
{
  if (!m_out.open(rawlogFile)) throw std::runtime_error("cannot write '" + rawlogFile + "'");
}

void RawlogStepWriter::write(double t, const hmcl::obs::CObservationFootContacts::Ptr& feet,
                             const mrpt::poses::CPose3D& truth, const mrpt::poses::CPose3D& odom)
{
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
