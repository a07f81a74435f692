// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/obs/robot_pose.h>

namespace hmcl::obs
{
mrpt::obs::CObservationRobotPose::Ptr robotPose(const std::string& label,
                                                const mrpt::poses::CPose3D& pose,
                                                mrpt::Clock::time_point stamp)
{
  auto rp = mrpt::obs::CObservationRobotPose::Create();
  rp->timestamp = stamp;
  rp->sensorLabel = label;
  rp->pose.mean = pose;
  rp->pose.cov.setIdentity();
  rp->pose.cov *= 1e-8;
  return rp;
}
}  // namespace hmcl::obs
