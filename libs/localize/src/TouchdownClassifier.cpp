// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/localize/TouchdownClassifier.h>
#include <hmcl/maps/BatchLikelihood.h>
#include <hmcl/obs/CObservationTerrainClass.h>
#include <hmcl/terrain/TerrainClassifier.h>

#include <chrono>
#include <stdexcept>

namespace hmcl::localize
{
namespace
{
double secondsSince(std::chrono::steady_clock::time_point t0)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

TouchdownClassifier::TouchdownClassifier(const TClassifierOptions& o, const std::string& iniPath)
{
  try
  {
    m_net = std::make_unique<hmcl::terrain::TerrainClassifier>(o.model, o.threads);
  }
  catch (const std::exception& e)
  {
    throw std::runtime_error("file " + iniPath +
                             ", section [TerrainClassifier], key 'model': " + e.what());
  }
}

TouchdownClassifier::~TouchdownClassifier() = default;

const std::vector<std::string>& TouchdownClassifier::classes() const
{
  return m_net->classes();
}

void TouchdownClassifier::preclassify(int foot, mrpt::Clock::time_point onset,
                                      const std::vector<hmcl::obs::TFTSample>& signal)
{
  if (signal.empty()) return;
  const auto key = std::make_tuple(foot, int64_t(onset.time_since_epoch().count()), signal.size());
  if (m_ahead.count(key)) return;
  const auto t0 = std::chrono::steady_clock::now();
  m_ahead[key] = m_net->classify(hmcl::terrain::TerrainClassifier::flatten(signal), signal.size());
  m_counts.seconds += secondsSince(t0);
}

void TouchdownClassifier::classify(mrpt::obs::CSensoryFrame& sf)
{
  const auto fc = sf.getObservationByClass<hmcl::obs::CObservationFootContacts>();
  if (!fc) return;
  const auto t0 = std::chrono::steady_clock::now();
  hmcl::obs::CObservationTerrainClass::Ptr tc;
  const auto key =
      std::make_tuple(int(fc->signalFoot), int64_t(fc->signalOnset.time_since_epoch().count()),
                      fc->touchdownSignal.size());
  if (auto it = m_ahead.find(key); fc->signalFoot >= 0 && it != m_ahead.end())
  {
    // the same network on the same samples: a replay of the step classifies it alike
    tc = m_net->observation(*fc, std::move(it->second));
    m_ahead.erase(it);
    ++m_counts.classifiedAhead;
  }
  else
    tc = m_net->classify(*fc);
  if (tc)
  {
    while (auto old = sf.getObservationByClass<hmcl::obs::CObservationTerrainClass>())
      sf.eraseByLabel(old->sensorLabel);
    sf.insert(tc);
    ++m_counts.classified;
  }
  m_counts.seconds += secondsSince(t0);
}

void TouchdownClassifier::warmUp(const mrpt::maps::CMultiMetricMap& maps)
{
  // libtorch's first inferences of a shape allocate and pick kernels (tens of ms)
  for (std::size_t len : {100, 300, 600})
    m_net->classify(std::vector<float>(len * m_net->numChannels(), 0.0f), len);
  // the maps' tables for class observations (built on their first use)
  hmcl::obs::CObservationTerrainClass tc;
  tc.classNames = m_net->classes();
  tc.probabilities[0].assign(tc.classNames.size(), 1.0f / float(tc.classNames.size()));
  for (const auto& m : maps.maps)
    if (const auto* b = dynamic_cast<const hmcl::maps::IBatchLikelihood*>(m.get()))
      b->prepareBatch(tc);
}

}  // namespace hmcl::localize
