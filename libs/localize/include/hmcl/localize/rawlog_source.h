// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CObservationRobotPose.h>
#include <mrpt/obs/CSensoryFrame.h>

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace hmcl::localize
{
/** One step of a rawlog in MRPT's actions + sensory-frame format. */
struct RawlogStep
{
  mrpt::obs::CActionCollection::Ptr acts;  ///< may be empty (no motion)
  mrpt::obs::CSensoryFrame::Ptr sf;
};

/** Reads every step of a rawlog. Throws std::runtime_error naming the file and the
 *  entry on a missing, truncated or corrupt file, an unregistered class (missing
 *  plugin) or an observation-only rawlog. Never returns a silently shortened log.
 *  MRPT's rawlog-grabber writes an empty sensory frame first and no frame for its last
 *  action: such a file is read, and the dangling action reported on `log`. */
std::vector<RawlogStep> read_rawlog(const std::string& file, std::ostream* log = nullptr);

/** The CObservationRobotPose with this sensor label in `sf`, or nullptr. */
mrpt::obs::CObservationRobotPose::Ptr find_pose(const mrpt::obs::CSensoryFrame& sf,
                                                const std::string& label);

/** The ground truth of a step: the pose labelled `ground_truth`, taken out of `sf` (the
 *  filter's update weighs every observation of its frame; the ground truth serves the start
 *  and the evaluation only). nullopt when the frame has none. */
std::optional<mrpt::poses::CPose3D> take_ground_truth(mrpt::obs::CSensoryFrame& sf);

/** Checks every value of a step (odometry mean and covariance, foot contacts) is finite
 *  and well formed; throws "rawlog F, step k: ...". */
void validate_step(const RawlogStep& s, const std::string& file, std::size_t k);

}  // namespace hmcl::localize
