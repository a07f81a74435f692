// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/maps/BatchLikelihood.h>
#include <hmcl/maps/load_maps.h>
#include <hmcl/maps/registration.h>
#include <mrpt/maps/TMetricMapInitializer.h>
#include <mrpt/maps/TMetricMapTypesRegistry.h>

#include <cstdio>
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
  const auto& registry = mrpt::maps::internal::TMetricMapTypesRegistry::Instance();
  std::set<std::string> allowed;
  for (const auto& kv : registry.getAllRegistered())
  {
    std::string name = kv.first;
    const auto pos = name.rfind("::");
    if (pos != std::string::npos) name = name.substr(pos + 2);
    allowed.insert(name + "_count");
    allowed.insert(kv.first + "_count");
  }
  hmcl::common::checkKnownKeys(cfg, section, allowed);

  // The declarations, as TSetOfMetricMapInitializers::loadFromConfigFile reads them (every
  // registered name in the registry's order, "<section>_<name>_<NN>" sections), but with
  // the counts checked and no definition leaked when one throws (MRPT's loop holds them in
  // raw pointers until they are read).
  constexpr long long kMaxMapsPerType = 100;
  mrpt::maps::TSetOfMetricMapInitializers inits;
  for (const auto& kv : registry.getAllRegistered())
  {
    const std::string key = kv.first + "_count";
    if (!cfg.keyExists(section, key)) continue;
    const std::string v = cfg.read_string(section, key, "");
    const auto n = hmcl::common::parseInteger(v, 0, kMaxMapsPerType);
    if (!n)
      throw std::runtime_error(where + ": key '" + key + "' must be a count from 0 to " +
                               std::to_string(kMaxMapsPerType) + ", not '" + v + "'");
    for (long long i = 0; i < *n; ++i)
    {
      mrpt::maps::TMetricMapInitializer::Ptr def(registry.factoryMapDefinition(kv.first));
      if (!def) throw std::runtime_error(where + ": map type '" + kv.first + "' has no definition");
      char prefix[24];
      std::snprintf(prefix, sizeof prefix, "_%02lld", i);
      try
      {
        def->loadFromConfigFile(cfg, section + "_" + kv.first + prefix);
      }
      catch (const std::exception& e)
      {
        throw std::runtime_error(where + ": " + hmcl::common::errorMessage(e));
      }
      inits.push_back(def);
    }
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
TMapSet mapSet(const mrpt::maps::CMetricMap* map)
{
  TMapSet set;
  if (!map) return set;
  std::vector<const mrpt::maps::CMetricMap*> maps;
  if (const auto* mm = dynamic_cast<const mrpt::maps::CMultiMetricMap*>(map))
    for (const auto& m : mm->maps) maps.push_back(m.get());
  else
    maps.push_back(map);
  for (const auto* m : maps)
  {
    set.maps.push_back(
        {m, dynamic_cast<const IBatchLikelihood*>(m), dynamic_cast<const IPoseSampler*>(m)});
    const auto* v = dynamic_cast<const IVerticalLikelihood*>(m);
    if (!set.vertical && v && v->weighsVertical()) set.vertical = v, set.verticalMap = m;
  }
  return set;
}

TPoseRegion TMapSet::extent() const
{
  TPoseRegion e{1, 0, 1, 0};
  for (const auto& m : maps)
    if (m.sampler)
    {
      const TPoseRegion r = m.sampler->extent();
      if (r.x0 > r.x1) continue;
      if (e.x0 > e.x1)
        e = r;
      else
        e = {std::min(e.x0, r.x0), std::max(e.x1, r.x1), std::min(e.y0, r.y0),
             std::max(e.y1, r.y1)};
    }
  return e;
}

}  // namespace hmcl::maps
