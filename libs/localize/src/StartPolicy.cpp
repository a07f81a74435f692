// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/localize/StartPolicy.h>
#include <hmcl/localize/rawlog_source.h>

#include <cmath>
#include <ostream>
#include <sstream>
#include <stdexcept>

namespace hmcl::localize
{
mrpt::poses::CPose3D parseInitialPose(const std::string& s)
{
  std::istringstream in(s);
  double v[6];
  for (double& x : v)
    if (!(in >> x))
      throw std::runtime_error("--initial-pose: '" + s +
                               "' is not 'x y z yaw pitch roll' [m, deg]");
  std::string rest;
  if (in >> rest) throw std::runtime_error("--initial-pose: '" + s + "' has more than six numbers");
  for (double x : v)
    if (!std::isfinite(x)) throw std::runtime_error("--initial-pose: '" + s + "' is not finite");
  const double d2r = M_PI / 180;
  return mrpt::poses::CPose3D(v[0], v[1], v[2], v[3] * d2r, v[4] * d2r, v[5] * d2r);
}

StartPolicy::StartPolicy(const hmcl::pf::TInitOptions& init,
                         std::optional<mrpt::poses::CPose3D> given, std::string config,
                         std::string source)
    : m_init(init),
      m_given(std::move(given)),
      m_config(std::move(config)),
      m_source(std::move(source))
{
}

mrpt::poses::CPose3D StartPolicy::start(hmcl::pf::CHapticLocalizer& loc,
                                        const mrpt::obs::CSensoryFrame& first,
                                        std::ostream& log) const
{
  if (m_init.mode == hmcl::pf::TInitOptions::Mode::Uniform && !m_given)
  {
    // a global start: nothing about the pose is known; the odometry's trajectory (an output
    // for comparison) starts at the ground truth when there is one
    loc.initializeUniform(first);
    const auto gt0 = find_pose(first, "ground_truth");
    log << "Uniform start: " << loc.particles().size() << " particles\n";
    return gt0 ? gt0->pose.mean : loc.particles().lastStats().mean;
  }
  const auto x0 = gaussianPose(first);
  loc.initialize(x0);
  return x0;
}

mrpt::poses::CPose3D StartPolicy::gaussianPose(const mrpt::obs::CSensoryFrame& first) const
{
  if (m_given) return *m_given;  // the pose as given, no offsets
  mrpt::poses::CPose3D x0 = m_init.pose();
  if (m_init.from_ground_truth)
  {
    const auto gt0 = find_pose(first, "ground_truth");
    if (!gt0)
      throw std::runtime_error(
          "file " + m_config + ", section [Initialization]: from_ground_truth=true but " +
          (m_source.empty() ? std::string("no MOCAP pose had arrived by the first step")
                            : "step 0 of '" + m_source + "' has no ground_truth pose") +
          "; give x, y, z, yaw_deg or --initial-pose instead");
    x0 = gt0->pose.mean;
  }
  return m_init.withOffset(x0);
}

}  // namespace hmcl::localize
