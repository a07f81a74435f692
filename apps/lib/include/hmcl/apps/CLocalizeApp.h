// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/eval/trajectory.h>
#include <hmcl/pf/CHapticLocalizer.h>

#include <iosfwd>
#include <map>
#include <string>
#include <vector>

namespace hmcl::apps
{
/** Results of one offline localization run. */
struct TLocalizeResult
{
  std::size_t steps = 0;
  hmcl::eval::Trajectory estimate, best, odometry, ground_truth;
  bool has_ground_truth = false;
  std::map<std::string, hmcl::eval::AteResult>
      ate;  ///< "estimate", "odometry", "best", "estimate@course", ...
  double seconds = 0;
  double target_error = -1;        ///< [m], when [Evaluation] target is set
  double class_agreement = -1;     ///< share of class estimates matching the map at the true foot
  std::vector<double> latency_ms;  ///< live: per step, touchdown datagram to POSE
};

/** haptic-localize: runs the haptic filter as configured by an ini file over the steps of
 *  a rawlog or, with TParams::listen, of the live robot (step_source.h): one step loop,
 *  a source of steps, the filter step and the outputs. */
class CLocalizeApp
{
 public:
  struct TParams
  {
    std::string config, rawlog, out_dir, maps_ini;
    uint32_t seed = 1;
    int particles = 0;  ///< > 0 overrides [PF_options] sampleSize
    int threads = 0;    ///< > 0 overrides [Execution] threads
    bool quiet = false;
    std::vector<std::string> overrides;  ///< "Section.key=value", applied over --config
    std::vector<int> snapshots;          ///< steps to render (-1 = last)
    /** Steps at which a recovery burst is forced (a false alarm on purpose: what would
     *  recovery do here?); needs [Recovery] enabled. */
    std::vector<int> bursts;
    /** Steps after whose update the filter restarts around their ground-truth pose (the
     *  [InitialPose] spread, no offset): a reference run that knows where a carried robot
     *  went. */
    std::vector<int> restarts;
    /** "x y z yaw pitch roll" [m, deg]: the initial pose, over the ini's [Initialization]. */
    std::string initial_pose;
    // live input (rawlog empty): listen on HOST:PORT, POSE to reply_to, end after idle_exit
    std::string listen, reply_to;
    double idle_exit = 0;  ///< [s], 0 = run until SIGINT / SIGTERM
  };

  explicit CLocalizeApp(TParams p);
  ~CLocalizeApp();
  /** Runs and writes the outputs into out_dir; throws on bad input. */
  TLocalizeResult run(std::ostream& log);

 private:
  struct Session;
  TParams m_p;
};

}  // namespace hmcl::apps
