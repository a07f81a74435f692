// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/eval/trajectory.h>
#include <mrpt/math/TPoint3D.h>

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace hmcl::localize
{
/** What the terrain classifier did in a run. */
struct TClassifierCounts
{
  std::size_t classified = 0;       ///< steps given a class observation
  std::size_t classifiedAhead = 0;  ///< of them, classified before their step was due
  double seconds = 0;               ///< spent classifying [s]
};

/** What a localization run gives (Pipeline::finish). */
struct TLocalizeResult
{
  std::size_t steps = 0;
  /** One pose a step, at the step's time (the odometry from the start pose; the best
   *  trajectory X*_K at the end, aligned to the steps' last poses). */
  hmcl::eval::Trajectory estimate, best, odometry, ground_truth;
  bool has_ground_truth = false;
  std::map<std::string, hmcl::eval::AteResult>
      ate;  ///< "estimate", "odometry", "best", "estimate@course", ...
  double seconds = 0;
  std::optional<mrpt::math::TPoint3D> target;  ///< [Evaluation] target
  double target_error = -1;                    ///< [m], when [Evaluation] target is set
  std::size_t resamplings = 0, zonly = 0;
  std::optional<TClassifierCounts> classifier;  ///< with a classifier ([TerrainClassifier])
  /** Class estimates compared with the class map under the true foot, agreeing ones. */
  std::size_t class_checked = 0, class_agree = 0;
  double class_agreement = -1;     ///< class_agree / class_checked, when any was checked
  std::vector<double> latency_ms;  ///< live: per step, touchdown datagram to POSE
};

}  // namespace hmcl::localize
