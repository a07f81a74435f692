// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/localize/ClassAgreement.h>
#include <hmcl/localize/LocalizeConfig.h>
#include <hmcl/localize/LocalizeResult.h>
#include <hmcl/localize/OutputWriter.h>
#include <hmcl/localize/StartPolicy.h>
#include <hmcl/localize/TouchdownClassifier.h>
#include <hmcl/localize/rawlog_source.h>
#include <hmcl/pf/CHapticLocalizer.h>
#include <mrpt/maps/CMultiMetricMap.h>

#include <chrono>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace hmcl::localize
{
/** What a localization pipeline is asked to do. */
struct TPipelineParams
{
  std::string config;                  ///< the ini (filter, classifier, evaluation, maps)
  std::vector<std::string> overrides;  ///< "Section.key=value", applied over `config`
  std::string maps_ini;                ///< read [MAPS] from this ini instead (optional)
  /** The outputs' folder (created; OutputWriter); empty: no file is written. */
  std::string out_dir;
  std::string program = "haptic-localize";  ///< names the run in the log
  std::string source;                       ///< the steps' rawlog, named in errors
  /** A live run: estimate.tum flushed at every pose; the ground truth comes from MOCAP. */
  bool live = false;
  /** false: the steps are only observed (observe()): no filter, its sections not read. */
  bool filter = true;
  uint32_t seed = 1;
  int particles = 0;  ///< > 0 overrides [PF_options] sampleSize
  int threads = 0;    ///< > 0 overrides [Execution] threads
  /** "x y z yaw pitch roll" [m, deg]: the initial pose, over [Initialization]'s (StartPolicy);
   *  empty: none. */
  std::string initial_pose;
  /** Steps at which a recovery burst is forced (a false alarm on purpose: what would
   *  recovery do here?); needs [Recovery] enabled. */
  std::vector<int> bursts;
  /** Steps after whose update the filter starts again at the step's ground truth (an error
   *  at a step without one). */
  std::vector<int> restarts;
};

/** What a step says before the filter sees it. */
struct TObservedStep
{
  double t = 0;  ///< [s] the foot contacts' stamp (the step index when there are none)
  std::size_t contacts = 0, probes = 0;       ///< feet in contact, of them probing
  std::optional<mrpt::poses::CPose3D> truth;  ///< the ground truth, out of the step's frame
};

/** A step through the pipeline. */
struct TStepOutcome
{
  TObservedStep observed;
  hmcl::pf::TStepResult r;
};

/** The localization pipeline of one run, whatever the steps' source (a rawlog, the live
 *  robot, a program's own loop): the ini read and checked, the prior maps, the terrain
 *  classifier on the touchdown signals, the ground truth kept out of the filter, the start
 *  policy, the filter step and the outputs. setup() once, step() for every step in order,
 *  finish() at the end. */
class Pipeline
{
 public:
  /** `log` gets the configuration at setup() and what happens at the start. */
  Pipeline(TPipelineParams p, std::ostream& log);
  ~Pipeline();

  /** Reads the ini (every section's keys checked), loads the classifier and the maps,
   *  creates the output folder; throws naming the file, section and key of bad input. */
  void setup();
  /** Makes the filter and warms the classifier up, so that the first step does not wait
   *  for memory or libtorch (a live run calls it before its first step). Optional. */
  void prepare();
  /** The step's touchdown signal classified into its frame, and its ground truth taken out
   *  of the frame. */
  TObservedStep observe(RawlogStep& s, std::size_t k);
  /** Step k (0, 1, ... in order): at the first one the start policy, then observe(), the
   *  filter's prediction and update, the outputs. */
  TStepOutcome step(RawlogStep& s, std::size_t k);
  /** Closes the per-step files, evaluates the run against its ground truth, writes the
   *  run's files; the result. */
  TLocalizeResult finish();

  const TPipelineParams& params() const { return m_p; }
  const TLocalizeConfig& config() const { return m_config; }
  std::shared_ptr<mrpt::maps::CMultiMetricMap> maps() const { return m_maps; }
  /** nullptr without a classifier ([TerrainClassifier] model = none or no section). */
  TouchdownClassifier* classifier() { return m_classifier.get(); }
  /** The filter; only once a step has run (or prepare()). */
  const hmcl::pf::CHapticLocalizer& localizer() const { return *m_loc; }

 private:
  void loadMaps();
  void makeLocalizer();
  void start(const RawlogStep& first);
  void restartAt(std::size_t k, const std::optional<mrpt::poses::CPose3D>& truth);
  void record(std::size_t k, const TStepOutcome& o);

  TPipelineParams m_p;
  std::ostream& m_log;
  TLocalizeConfig m_config;
  std::optional<mrpt::poses::CPose3D> m_initialPose;
  std::unique_ptr<TouchdownClassifier> m_classifier;
  std::shared_ptr<mrpt::maps::CMultiMetricMap> m_maps;
  std::unique_ptr<ClassAgreement> m_agreement;
  std::unique_ptr<hmcl::pf::CHapticLocalizer> m_loc;
  std::unique_ptr<OutputWriter> m_out;
  bool m_started = false;
  mrpt::poses::CPose3D m_odometry;
  TLocalizeResult m_res;
  /** X*_k of the steps up to the last restart, one pose a step (the restarted filter's
   *  past is its own) */
  std::vector<mrpt::poses::CPose3D> m_bestBeforeRestart;
  std::chrono::steady_clock::time_point m_t0 = std::chrono::steady_clock::now();
};

}  // namespace hmcl::localize
