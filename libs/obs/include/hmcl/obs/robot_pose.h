// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <mrpt/obs/CObservationRobotPose.h>
#include <mrpt/poses/CPose3D.h>

#include <string>

namespace hmcl::obs
{
/** The rawlog schema's pose observation (doc/rawlog.md): `label` "ground_truth" (the true
 *  base pose) or "odometry" (the odometry's absolute pose), with a negligible covariance. */
mrpt::obs::CObservationRobotPose::Ptr robotPose(const std::string& label,
                                                const mrpt::poses::CPose3D& pose,
                                                mrpt::Clock::time_point stamp);
}  // namespace hmcl::obs
