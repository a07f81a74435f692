// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <mrpt/poses/CPose3D.h>

#include <fstream>
#include <functional>
#include <string>
#include <vector>

namespace hmcl::eval
{
/** One pose of a trajectory, with its time stamp [s]. */
struct StampedPose
{
  double t = 0;
  mrpt::poses::CPose3D pose;
};
using Trajectory = std::vector<StampedPose>;

/** Writes "t x y z qx qy qz qw" lines (TUM RGB-D format). Throws naming the file. */
void save_tum(const std::string& file, const Trajectory& traj);

/** A TUM file written pose by pose (the format of save_tum), flushed after each pose when
 *  asked (a live run's estimate is readable while it runs). */
class TumWriter
{
 public:
  explicit TumWriter(const std::string& file, bool flushEachPose = false);
  void write(const StampedPose& p);
  void close();

 private:
  std::string m_file;
  bool m_flush;
  std::ofstream m_out;
};
/** Reads a TUM file ('#' comments allowed). Throws "file:line: reason" on bad input. */
Trajectory load_tum(const std::string& file);

/** Mean absolute translation error (paper Sec. 6.1): mean over matched poses of
 *  ||trans(T_i^-1 * That_i)||, with no alignment; plus per-axis mean absolute errors. */
struct AteResult
{
  double ate = 0;                          ///< [m]
  double ate_x = 0, ate_y = 0, ate_z = 0;  ///< mean |error| per world axis [m]
  double ate_xy = 0;                       ///< mean horizontal error [m]
  double yaw_deg = 0;                      ///< mean |yaw error| [deg]
  double max = 0;                          ///< largest translation error [m]
  std::size_t matched = 0;
};

/** Matches each estimate to the ground-truth pose with the nearest time stamp (within
 *  `max_dt` seconds); `keep` (optional) selects which ground-truth poses count. */
AteResult compute_ate(const Trajectory& gt, const Trajectory& est, double max_dt = 0.05,
                      const std::function<bool(const mrpt::poses::CPose3D&)>& keep = {});

/** Axis-aligned xy box, e.g. the footprint of a terrain course. */
struct Box2D
{
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  bool contains(double x, double y) const
  {
    return x >= x_min && x <= x_max && y >= y_min && y <= y_max;
  }
};
/** Parses "xmin,xmax,ymin,ymax"; throws on bad input. */
Box2D parse_box(const std::string& s);

}  // namespace hmcl::eval
