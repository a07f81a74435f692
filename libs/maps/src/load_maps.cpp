// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/maps/load_maps.h>
#include <hmcl/maps/registration.h>
#include <mrpt/maps/TMetricMapInitializer.h>
#include <mrpt/maps/TMetricMapTypesRegistry.h>

#include <ostream>
#include <set>
#include <stdexcept>

namespace hmcl::maps
{
mrpt::maps::CMultiMetricMap::Ptr load_maps(const mrpt::config::CConfigFileBase& cfg,
                                           const std::string& section, std::ostream* log)
{
  registerAllClasses();
  const std::string where =
      "file " + hmcl::common::configFileName(cfg) + ", section [" + section + "]";
  if (!cfg.sectionExists(section)) throw std::runtime_error(where + ": section not found");

  // MRPT silently ignores a misspelt "<map>_count" key: check each against the registry.
  std::set<std::string> allowed;
  for (const auto& kv :
       mrpt::maps::internal::TMetricMapTypesRegistry::Instance().getAllRegistered())
  {
    std::string name = kv.first;
    const auto pos = name.rfind("::");
    if (pos != std::string::npos) name = name.substr(pos + 2);
    allowed.insert(name + "_count");
    allowed.insert(kv.first + "_count");
  }
  hmcl::common::checkKnownKeys(cfg, section, allowed);

  mrpt::maps::TSetOfMetricMapInitializers inits;
  try
  {
    inits.loadFromConfigFile(cfg, section);
  }
  catch (const std::exception& e)
  {
    throw std::runtime_error(where + ": " + hmcl::common::errorMessage(e));
  }
  if (inits.size() == 0) throw std::runtime_error(where + ": declares no maps");
  if (log)
  {
    *log << "[" << section << "] from " << hmcl::common::configFileName(cfg) << "\n";
    inits.dumpToTextStream(*log);
  }
  auto mm = mrpt::maps::CMultiMetricMap::Create();
  try
  {
    mm->setListOfMaps(inits);
  }
  catch (const std::exception& e)
  {
    throw std::runtime_error(where + ": cannot build the maps: " + hmcl::common::errorMessage(e));
  }
  if (mm->maps.empty()) throw std::runtime_error(where + ": no map could be created");
  return mm;
}
}  // namespace hmcl::maps
