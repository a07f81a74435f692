// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/eval/trajectory.h>

#include <string>
#include <utility>
#include <vector>

namespace hmcl::eval
{
struct NamedTrajectory
{
  std::string name;
  Trajectory traj;
};

/** An image under the top view (e.g. a class map, paper Fig. 12): an RGB PNG whose
 *  pixels are cells of size `cell` [m], the centre of the bottom-left one at (x0, y0). */
struct TopViewBackground
{
  std::string png;
  double x0 = 0, y0 = 0, cell = 0.02;
};

/** x, y, z and yaw against time (paper Fig. 9) and a top view (Fig. 8), as PNG files
 *  `<prefix>_xyz_yaw.png` and `<prefix>_top.png`, drawn with gnuplot. The first
 *  trajectory is the ground truth. Returns the files written; throws if gnuplot fails. */
std::vector<std::string> plot_trajectories(const std::string& prefix,
                                           const std::vector<NamedTrajectory>& trajs,
                                           const std::string& title,
                                           const TopViewBackground* background = nullptr);

/** Translation error against time for each estimate vs the ground truth (first). */
std::string plot_errors(const std::string& prefix, const std::vector<NamedTrajectory>& trajs,
                        const std::string& title);

/** The particle filter over time from localizers' stats.csv files (name, path): the number
 *  of modes of the particle set and the particle count (log scale) against the step, as
 *  `<prefix>_modes.png`. Throws naming a file that lacks the `step`, `modes` or
 *  `particles` column or has a malformed row. */
std::string plot_filter_stats(const std::string& prefix,
                              const std::vector<std::pair<std::string, std::string>>& stats,
                              const std::string& title);
}  // namespace hmcl::eval
