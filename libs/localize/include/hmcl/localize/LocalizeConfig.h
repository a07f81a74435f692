// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/common/ini.h>
#include <hmcl/eval/trajectory.h>
#include <hmcl/hwdrivers/TouchdownSegmenter.h>
#include <hmcl/pf/CHapticLocalizer.h>
#include <mrpt/math/TPoint3D.h>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace hmcl::localize
{
/** [TerrainClassifier]: the network run on every touchdown signal. */
struct TClassifierOptions
{
  /** model = FILE (relative to the ini): the network's class observation replaces any the
   *  step carries; model = none: the class observations the rawlog carries are used
   *  (terrain-classify's output). Resolved against the ini's folder; empty for none (and
   *  without the section). */
  std::string model;
  int threads = 0;  ///< libtorch's intra-op threads (0: libtorch's default)

  /** Reads the section of `ini` (its keys checked); throws naming file, section and key. */
  void loadFromConfigFile(const hmcl::common::IniFile& ini);
};

/** [Evaluation]: what a run with ground truth reports beside the ATE. */
struct TEvaluationOptions
{
  /** region_<name> = xmin,xmax,ymin,ymax [m]: the ATE also inside each box
   *  ("estimate@<name>"). */
  std::map<std::string, hmcl::eval::Box2D> regions;
  /** target = x,y,z [m]: a map point the robot reaches with a foot using its final
   *  estimate; the distance by which it misses is reported. */
  std::optional<mrpt::math::TPoint3D> target;

  /** Reads the section of `ini`; throws naming file, section and key. */
  void loadFromConfigFile(const hmcl::common::IniFile& ini);
};

/** [LiveInput]: the touchdown segmentation of a live run (CQuadrupedStateSensor's keys). */
struct TLiveInputOptions
{
  hmcl::hwdrivers::TSegmenterOptions segmentation;
  std::size_t queue_size = 16384;  ///< steps waiting for the filter, at most

  void loadFromConfigFile(const hmcl::common::IniFile& ini);
};

/** Everything a localization run reads from its ini file, each section's keys checked
 *  (a misspelt key is an error naming the file, the section and the key, with a
 *  did-you-mean). The prior maps ([MAPS]) are loaded by the pipeline (Pipeline::setup). */
struct TLocalizeConfig
{
  std::unique_ptr<hmcl::common::IniFile> ini;  ///< the file with the overrides applied
  /** The filter's sections ([PF_options], [MotionModel], [Initialization], [Estimate],
   *  [KLD_options], [Recovery], [Execution]): read when asked for (load(withFilter)). */
  hmcl::pf::TLocalizerOptions filter;
  TClassifierOptions classifier;
  TEvaluationOptions evaluation;
  TLiveInputOptions liveInput;

  /** Reads `path` with the `Section.key=value` `overrides` applied over it; throws on a
   *  missing file, a malformed override or a bad key or value. */
  void load(const std::string& path, const std::vector<std::string>& overrides, bool withFilter);
};

}  // namespace hmcl::localize
