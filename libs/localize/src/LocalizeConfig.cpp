// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/hwdrivers/CQuadrupedStateSensor.h>
#include <hmcl/localize/LocalizeConfig.h>

#include <sstream>
#include <stdexcept>

namespace hmcl::localize
{
void TClassifierOptions::loadFromConfigFile(const hmcl::common::IniFile& ini)
{
  const std::string s = "TerrainClassifier";
  model.clear();
  if (!ini.sectionExists(s)) return;
  hmcl::common::checkKnownKeys(ini, s, {"model", "threads"});
  hmcl::common::requireKey(ini, s, "model");
  const std::string m = ini.read_string(s, "model", "");
  if (m == "none") return;
  threads = int(hmcl::common::readDoubleInRange(ini, s, "threads", 0, 0, 256));
  model = hmcl::common::resolvePath(hmcl::common::configBaseDir(ini), m);
}

void TEvaluationOptions::loadFromConfigFile(const hmcl::common::IniFile& ini)
{
  const std::string s = "Evaluation";
  std::vector<std::string> keys;
  if (ini.sectionExists(s)) ini.getAllKeys(s, keys);
  for (const auto& k : keys)
  {
    if (k == "target")
    {
      std::istringstream ts(ini.read_string(s, k, ""));
      double v[3];
      char c1 = ',', c2 = ',';
      if (!(ts >> v[0] >> c1 >> v[1] >> c2 >> v[2]) || c1 != ',' || c2 != ',')
        throw std::runtime_error("file " + ini.path() +
                                 ", section [Evaluation]: key 'target' must be x,y,z [m]");
      target = mrpt::math::TPoint3D(v[0], v[1], v[2]);
      continue;
    }
    if (k.rfind("region_", 0) != 0)
      throw std::runtime_error("file " + ini.path() + ", section [Evaluation]: unknown key '" + k +
                               "' (expected region_<name> = xmin,xmax,ymin,ymax)");
    try
    {
      regions[k.substr(7)] = hmcl::eval::parse_box(ini.read_string(s, k, ""));
    }
    catch (const std::exception& e)
    {
      throw std::runtime_error("file " + ini.path() + ", section [Evaluation], key '" + k +
                               "': " + e.what());
    }
  }
}

void TLiveInputOptions::loadFromConfigFile(const hmcl::common::IniFile& ini)
{
  if (ini.sectionExists("LiveInput"))
    hmcl::hwdrivers::CQuadrupedStateSensor::loadInputOptions(ini, "LiveInput", {}, segmentation,
                                                             queue_size);
}

void TLocalizeConfig::load(const std::string& path, const std::vector<std::string>& overrides,
                           bool withFilter)
{
  ini = std::make_unique<hmcl::common::IniFile>(path, overrides);
  if (withFilter) filter.loadFromConfigFile(*ini);
  evaluation.loadFromConfigFile(*ini);
  classifier.loadFromConfigFile(*ini);
  liveInput.loadFromConfigFile(*ini);
}

}  // namespace hmcl::localize
