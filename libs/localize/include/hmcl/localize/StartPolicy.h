// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/pf/CHapticLocalizer.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose3D.h>

#include <iosfwd>
#include <optional>
#include <string>

namespace hmcl::localize
{
/** "x y z yaw pitch roll" [m, deg] (--initial-pose); throws naming the option. */
mrpt::poses::CPose3D parseInitialPose(const std::string& s);

/** How the filter's first belief is formed, from [Initialization], a pose given by the
 *  user and the run's first step:
 *  - a uniform start (mode = uniform, no pose given): the particles over the maps;
 *  - else around the given pose (as given, the section's offsets not applied), or the first
 *    step's ground truth (from_ground_truth = true) or the section's pose, with its offsets;
 *    the section's std_* spread the particles. */
class StartPolicy
{
 public:
  /** `config` and `source` (the rawlog; "" on a live run) name the inputs in errors. */
  StartPolicy(const hmcl::pf::TInitOptions& init, std::optional<mrpt::poses::CPose3D> given,
              std::string config, std::string source);
  /** Initializes `loc` from the first step `first` as read (its ground truth still in it).
   *  Returns the pose the odometry's trajectory starts at: the start pose, or on a uniform
   *  start the ground truth (the particles' mean without one). Throws when
   *  from_ground_truth = true and `first` has no ground truth. */
  mrpt::poses::CPose3D start(hmcl::pf::CHapticLocalizer& loc, const mrpt::obs::CSensoryFrame& first,
                             std::ostream& log) const;

 private:
  mrpt::poses::CPose3D gaussianPose(const mrpt::obs::CSensoryFrame& first) const;

  hmcl::pf::TInitOptions m_init;
  std::optional<mrpt::poses::CPose3D> m_given;
  std::string m_config, m_source;
};

}  // namespace hmcl::localize
