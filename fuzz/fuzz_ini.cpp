// SPDX-License-Identifier: BSD-3-Clause
// Target: an ini file through the strict reading of libs/common (IniFile with
// `Section.key=value` overrides, checkKnownKeys, readDoubleInRange, parseInteger,
// parseNumber, errorMessage) and the option structs of the libraries built here (the maps'
// likelihood options, the live path's segmenter options), each over every section, and the
// localization pipeline's reading of the whole file (TLocalizeConfig: the filter's sections,
// [TerrainClassifier], [Evaluation], [LiveInput]).
// A bundle (fuzz_common.h): the ini, then files whose contents are overrides.
#include <hmcl/common/ini.h>
#include <hmcl/hwdrivers/TouchdownSegmenter.h>
#include <hmcl/localize/LocalizeConfig.h>
#include <hmcl/maps/CContactPointCloudMap.h>
#include <hmcl/maps/CElevationGridMap.h>
#include <hmcl/maps/CTerrainClassGridMap.h>

#include <filesystem>
#include <sstream>

#include "fuzz_common.h"

namespace
{
/** Runs `f`; an error must name the ini file. */
template <class F>
void expectClear(const std::string& path, F&& f)
{
  try
  {
    f();
  }
  catch (const std::exception& e)
  {
    hmcl::fuzz::expectNamed(e, path);
  }
}
}  // namespace

std::vector<hmcl::fuzz::Seed> hmcl::fuzz::seeds()
{
  std::vector<Seed> s;
  std::vector<std::filesystem::path> files;
  for (const char* dir : {"config_ini", "config_ini/presets"})
    for (const auto& e :
         std::filesystem::directory_iterator(std::string(HMCL_SOURCE_DIR) + "/" + dir))
      if (e.path().extension() == ".ini") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& p : files)
    s.emplace_back(p.parent_path().filename().string() + "_" + p.filename().string(),
                   sourceFile(std::filesystem::relative(p, HMCL_SOURCE_DIR).string()));
  Bundle o;
  o.first = s.front().second;
  o.files = {{"o1", "PF_options.sampleSize=500"}, {"o2", "MAPS.elevationGridMap_count=2"}};
  s.emplace_back("with_overrides", joinBundle(o));
  return s;
}

int hmcl::fuzz::testOneInput(const uint8_t* data, std::size_t size)
{
  hmcl::fuzz::Bundle b;
  if (!hmcl::fuzz::splitBundle(data, size, b, {"in.ini"})) return 0;
  hmcl::fuzz::clearScratch();
  const std::string path = hmcl::fuzz::writeScratch("in.ini", b.first);
  std::vector<std::string> overrides;
  for (const auto& f : b.files) overrides.push_back(f.second);
  std::unique_ptr<hmcl::common::IniFile> ini;
  try
  {
    ini = std::make_unique<hmcl::common::IniFile>(path, overrides);
  }
  catch (const std::exception& e)
  {
    // a malformed override names itself, not the file
    hmcl::fuzz::expectNamedAny(e, {path, "override"});
    return 0;
  }
  std::vector<std::string> sections, keys;
  ini->getAllSections(sections);
  for (const auto& s : sections)
  {
    ini->getAllKeys(s, keys);
    std::set<std::string> some;
    for (std::size_t i = 0; i < keys.size(); i += 2) some.insert(keys[i] + (i % 4 ? "x" : ""));
    expectClear(path, [&] { hmcl::common::checkKnownKeys(*ini, s, some); });
    for (const auto& k : keys)
    {
      const std::string v = ini->read_string(s, k, "");
      hmcl::common::parseInteger(v, -1000000, 1000000);
      hmcl::common::parseNumber(v);
      hmcl::common::closestMatch(v, some);
      expectClear(path, [&] { hmcl::common::readDoubleInRange(*ini, s, k, 0, -1e6, 1e6); });
    }
    expectClear(path,
                [&] { hmcl::maps::TElevationLikelihoodOptions().loadFromConfigFile(*ini, s); });
    expectClear(path, [&] { hmcl::maps::TClassLikelihoodOptions().loadFromConfigFile(*ini, s); });
    expectClear(path,
                [&] { hmcl::maps::TPointCloudLikelihoodOptions().loadFromConfigFile(*ini, s); });
    expectClear(path, [&] { hmcl::hwdrivers::TSegmenterOptions().loadFromConfigFile(*ini, s); });
  }
  expectClear(path, [&] { hmcl::localize::TLocalizeConfig().load(path, overrides, true); });
  // an MRPT exception's text as errorMessage unpacks it, and any other text unchanged
  const std::string text(b.first.substr(0, 4096));
  if (hmcl::common::errorMessage(std::runtime_error(text)).size() > text.size())
    hmcl::fuzz::fail("errorMessage made a message longer");
  return 0;
}
