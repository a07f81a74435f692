// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/obs/CObservationTerrainClass.h>
#include <hmcl/terrain/TerrainNet.h>

#include <memory>
#include <string>
#include <vector>

namespace hmcl::terrain
{
/** A trained terrain classifier: the network saved by terrain-train (model.pt) and its
 *  metadata (model.ini beside it: preset, channels, classes, per-channel normalization). */
class TerrainClassifier
{
 public:
  /** Loads DIR/model.pt given the path of model.pt; throws naming the file. `threads` > 0
   *  sets libtorch's intra-op threads (a process-wide setting); 0 keeps libtorch's default. */
  explicit TerrainClassifier(const std::string& modelFile, int threads = 0);
  ~TerrainClassifier();

  const std::vector<std::string>& classes() const { return m_classes; }
  std::size_t numChannels() const { return m_mean.size(); }

  /** Class probabilities of one L x C signal (row-major). */
  std::vector<float> classify(const std::vector<float>& signal, std::size_t length);

  /** The observation for a step: probabilities for the foot of the step's touchdown signal
   *  at its contact (signalFootIndex(), signalContact(); empty for the other feet); nullptr
   *  if the step has no touchdown signal. */
  hmcl::obs::CObservationTerrainClass::Ptr classify(const hmcl::obs::CObservationFootContacts& fc);
  /** The observation classify(fc) returns, from probabilities computed beforehand (the live
   *  localizer classifies a signal as soon as it completes, before its step is due). */
  hmcl::obs::CObservationTerrainClass::Ptr observation(
      const hmcl::obs::CObservationFootContacts& fc, std::vector<float> probabilities) const;
  /** A touchdown signal as the L x 6 row-major input of classify(signal, L). */
  static std::vector<float> flatten(const std::vector<hmcl::obs::TFTSample>& signal);

 private:
  std::unique_ptr<TerrainNet> m_net;
  std::vector<std::string> m_classes;
  std::vector<float> m_mean, m_std;
};
}  // namespace hmcl::terrain
