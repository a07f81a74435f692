// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/localize/evaluation.h>

#include <string>
#include <utility>

namespace hmcl::localize
{
void evaluate(TLocalizeResult& res, const TEvaluationOptions& ev)
{
  if (!res.has_ground_truth) return;
  const std::pair<const char*, const hmcl::eval::Trajectory*> named[] = {
      {"estimate", &res.estimate}, {"best", &res.best}, {"odometry", &res.odometry}};
  for (const auto& [name, traj] : named)
  {
    res.ate[name] = hmcl::eval::compute_ate(res.ground_truth, *traj);
    for (const auto& [rn, box] : ev.regions)
      res.ate[std::string(name) + "@" + rn] = hmcl::eval::compute_ate(
          res.ground_truth, *traj, 0.05,
          [b = box](const mrpt::poses::CPose3D& q) { return b.contains(q.x(), q.y()); });
  }
  res.target = ev.target;
  if (ev.target && !res.estimate.empty())
  {
    // The foot goes where the estimate says the target is; it lands relative to truth.
    const auto inBase = (-res.estimate.back().pose).composePoint(*ev.target);
    const auto actual = res.ground_truth.back().pose.composePoint(inBase);
    res.target_error = actual.distanceTo(*ev.target);
  }
}

}  // namespace hmcl::localize
