// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/terrain/TerrainClassifier.h>
#include <mrpt/system/filesystem.h>
#include <torch/torch.h>

#include <sstream>
#include <stdexcept>

namespace hmcl::terrain
{
namespace
{
std::vector<std::string> words(const std::string& s)
{
  std::vector<std::string> out;
  std::istringstream is(s);
  for (std::string w; is >> w;) out.push_back(w);
  return out;
}
}  // namespace

TerrainClassifier::TerrainClassifier(const std::string& modelFile, int threads)
{
  if (threads > 0) torch::set_num_threads(threads);
  const std::string meta = modelFile + ".ini";  // written beside it by terrain-train
  if (!mrpt::system::fileExists(modelFile))
    throw std::runtime_error("terrain model '" + modelFile + "' not found");
  const hmcl::common::IniFile ini(meta);
  hmcl::common::checkKnownKeys(ini, "Model", {"preset", "channels", "classes", "mean", "std"});
  for (const char* k : {"preset", "channels", "classes", "mean", "std"})
    hmcl::common::requireKey(ini, "Model", k);
  const auto channels = words(ini.read_string("Model", "channels", ""));
  m_classes = words(ini.read_string("Model", "classes", ""));
  for (const auto& v : words(ini.read_string("Model", "mean", ""))) m_mean.push_back(std::stof(v));
  for (const auto& v : words(ini.read_string("Model", "std", ""))) m_std.push_back(std::stof(v));
  if (channels.empty() || m_mean.size() != channels.size() || m_std.size() != channels.size() ||
      m_classes.size() < 2)
    throw std::runtime_error("file " + meta +
                             ", section [Model]: channels, mean, std must have "
                             "the same length and classes at least 2 names");
  m_net = std::make_unique<TerrainNet>(TNetConfig::preset(
      ini.read_string("Model", "preset", ""), int(channels.size()), int(m_classes.size())));
  m_net->load(modelFile);
  m_net->train(false);
}

TerrainClassifier::~TerrainClassifier() = default;

std::vector<float> TerrainClassifier::classify(const std::vector<float>& s, std::size_t length)
{
  const std::size_t C = numChannels();
  if (length == 0 || s.size() != length * C)
    throw std::invalid_argument("TerrainClassifier: signal is not L x " + std::to_string(C));
  std::vector<float> x(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) x[i] = (s[i] - m_mean[i % C]) / m_std[i % C];
  return m_net->predict({x}, {length}).front();
}

std::vector<float> TerrainClassifier::flatten(const std::vector<hmcl::obs::TFTSample>& signal)
{
  std::vector<float> s;
  s.reserve(signal.size() * 6);
  for (const auto& r : signal) s.insert(s.end(), r.begin(), r.end());
  return s;
}

hmcl::obs::CObservationTerrainClass::Ptr TerrainClassifier::observation(
    const hmcl::obs::CObservationFootContacts& fc, std::vector<float> probabilities) const
{
  const int foot = fc.signalFootIndex();
  if (foot < 0) return nullptr;
  if (probabilities.size() != m_classes.size())
    throw std::invalid_argument("TerrainClassifier: " + std::to_string(probabilities.size()) +
                                " probabilities for " + std::to_string(m_classes.size()) +
                                " classes");
  auto o = hmcl::obs::CObservationTerrainClass::Create();
  o->timestamp = fc.timestamp;
  o->sensorLabel = "terrain_class";
  o->classNames = m_classes;
  o->sensorPose = fc.sensorPose;
  const auto f = std::size_t(foot);
  o->probabilities[f] = std::move(probabilities);
  o->footPositions[f] = fc.signalContact();
  return o;
}

hmcl::obs::CObservationTerrainClass::Ptr TerrainClassifier::classify(
    const hmcl::obs::CObservationFootContacts& fc)
{
  if (fc.signalFootIndex() < 0 || fc.touchdownSignal.empty()) return nullptr;
  if (numChannels() != 6)
    throw std::runtime_error("TerrainClassifier: the model takes " + std::to_string(numChannels()) +
                             " channels, touchdown signals have 6");
  return observation(fc, classify(flatten(fc.touchdownSignal), fc.touchdownSignal.size()));
}
}  // namespace hmcl::terrain
