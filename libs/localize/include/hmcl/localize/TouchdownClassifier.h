// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/localize/LocalizeConfig.h>
#include <hmcl/localize/LocalizeResult.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <mrpt/maps/CMultiMetricMap.h>
#include <mrpt/obs/CSensoryFrame.h>

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

namespace hmcl::terrain
{
class TerrainClassifier;
}

namespace hmcl::localize
{
/** The terrain classifier on the touchdown signals of the steps: each step's signal is
 *  classified and its CObservationTerrainClass put into the step in place of any the step
 *  carries. A live run classifies a signal as soon as it ends (preclassify()), while it
 *  waits for the step the signal rides on. */
class TouchdownClassifier
{
 public:
  /** Loads the network of `o` (o.model not empty); throws "file INI, section
   *  [TerrainClassifier], key 'model': ..." when it cannot. */
  TouchdownClassifier(const TClassifierOptions& o, const std::string& iniPath);
  ~TouchdownClassifier();

  const std::vector<std::string>& classes() const;

  /** Classifies a signal that has ended and waits for its step (foot, the onset stamp of
   *  its observations, the samples). */
  void preclassify(int foot, mrpt::Clock::time_point onset,
                   const std::vector<hmcl::obs::TFTSample>& signal);
  /** The class observation of the touchdown signal of `sf`'s foot contacts, in `sf` in place
   *  of the class observations it holds; nothing when `sf` has no touchdown signal. A signal
   *  classified ahead (the same network on the same samples) is not classified again. */
  void classify(mrpt::obs::CSensoryFrame& sf);
  /** libtorch's first inferences of the usual signal lengths and the class tables of the
   *  maps (`maps`' batch likelihoods), done before a live run's first touchdown. */
  void warmUp(const mrpt::maps::CMultiMetricMap& maps);

  const TClassifierCounts& counts() const { return m_counts; }

 private:
  std::unique_ptr<hmcl::terrain::TerrainClassifier> m_net;
  /** Class probabilities of signals classified ahead of their step, by (foot, onset,
   *  length). */
  std::map<std::tuple<int, int64_t, std::size_t>, std::vector<float>> m_ahead;
  TClassifierCounts m_counts;
};

}  // namespace hmcl::localize
