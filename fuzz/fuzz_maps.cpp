// SPDX-License-Identifier: BSD-3-Clause
// Target: the prior maps of an ini's [MAPS] section through load_maps (libs/maps), as
// haptic-localize loads them: the ini and the files it names, a bundle (fuzz_common.h) of
// maps.ini then the map files: height and class PNGs, .hmap files, point clouds (.txt, .xyz,
// .ply, .bin). Each loaded map then weighs one observation, so a map that loads but cannot
// be used is found too.
#include <hmcl/common/ini.h>
#include <hmcl/maps/load_maps.h>
#include <hmcl/maps/registration.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/obs/CObservationTerrainClass.h>
#include <mrpt/poses/CPose3D.h>

#include <cstdlib>

#include "fuzz_common.h"
#include "map_seeds.h"

namespace
{
using hmcl::fuzz::Bundle;

// No decoded image larger than 2^20 pixels (OpenCV reads the limit once, at its first image):
// real maps that size load, only slowly.
[[maybe_unused]] const bool kImageLimit = setenv("OPENCV_IO_MAX_IMAGE_PIXELS", "1048576", 1) == 0;
using hmcl::maps::CElevationGridMap;

const char* kCloudIni =
    "[MAPS]\ncontactPointCloudMap_count = 1\n\n"
    "[MAPS_contactPointCloudMap_00_creationOpts]\nfile = %s\nstructure = %s\n"
    "field_resolution = 0.05\nfield_max_distance = 0.3\n\n"
    "[MAPS_contactPointCloudMap_00_likelihoodOpts]\nsigma_z = 0.01\ncontacts = probe\n";

std::string cloudIni(const std::string& file, const char* structure)
{
  char buf[512];
  std::snprintf(buf, sizeof buf, kCloudIni, file.c_str(), structure);
  return buf;
}

/** False if a value of the ini names a file outside the bundle (an absolute path or one
 *  with ".."): the target reads only its own input. */
bool staysInBundle(const std::string& ini)
{
  mrpt::config::CConfigFileMemory c;
  try
  {
    c.setContent(ini);
  }
  catch (const std::exception&)
  {
    return true;  // unreadable: IniFile reports it, and no file is read
  }
  std::vector<std::string> sections, keys;
  c.getAllSections(sections);
  for (const auto& s : sections)
  {
    c.getAllKeys(s, keys);
    for (const auto& k : keys)
    {
      const std::string v = c.read_string(s, k, "");
      if (v.find('/') != std::string::npos || v.find("..") != std::string::npos) return false;
    }
  }
  return true;
}

void weigh(const mrpt::maps::CMultiMetricMap& mm)
{
  hmcl::obs::CObservationFootContacts fc;
  for (std::size_t f = 0; f < hmcl::obs::kNumFeet; ++f)
  {
    fc.feet[f].position = {f < 2 ? 0.3f : -0.3f, f % 2 ? -0.2f : 0.2f, -0.5f};
    fc.feet[f].contact = true;
    fc.feet[f].probe = f == 3;
  }
  hmcl::obs::CObservationTerrainClass tc;
  tc.classNames = {"a", "b"};
  tc.probabilities[0] = {0.25f, 0.75f};
  for (const auto& m : mm.maps)
  {
    std::vector<mrpt::poses::CPose3D> poses = {{0, 0, 0.5, 0, 0, 0}};
    if (const auto* g = dynamic_cast<const CElevationGridMap*>(m.get()))
      poses.emplace_back((g->xMin() + g->xMax()) / 2, (g->yMin() + g->yMax()) / 2, 0.5, 0.3, 0, 0);
    for (const auto& p : poses)
    {
      m->computeObservationLikelihood(fc, p);
      m->computeObservationLikelihood(tc, p);
    }
  }
}
}  // namespace

std::vector<hmcl::fuzz::Seed> hmcl::fuzz::seeds()
{
  hmcl::maps::registerAllClasses();
  std::vector<Seed> s;
  const auto elev = smallElevationMap();
  const auto cls = smallClassMap();
  s.emplace_back("elevation_png",
                 joinBundle(savedBundle(elev, "m", CElevationGridMap::MapFormat::Png)));
  s.emplace_back("elevation_hmap",
                 joinBundle(savedBundle(elev, "m", CElevationGridMap::MapFormat::Hmap)));
  s.emplace_back("class_png", joinBundle(savedBundle(cls, "c", CElevationGridMap::MapFormat::Png)));
  s.emplace_back("class_hmap",
                 joinBundle(savedBundle(cls, "c", CElevationGridMap::MapFormat::Hmap)));
  for (const auto& [name, bytes] : cloudFiles())
    for (const char* structure : {"kdtree", "distance_field"})
    {
      if (std::string(structure) == "distance_field" && name != "room_ascii.ply") continue;
      Bundle b;
      b.first = cloudIni(name, structure);
      b.files = {{name, bytes}};
      s.emplace_back("cloud_" + name + "_" + structure, joinBundle(b));
    }
  // Experiment 2's pair: a floor for standing feet and the walls for probes
  Bundle both = savedBundle(elev, "floor", CElevationGridMap::MapFormat::Png);
  const std::string cloud = cloudIni("room.txt", "kdtree");
  both.first += cloud.substr(cloud.find("\n\n"));
  both.first.insert(both.first.find("\n", both.first.find("[MAPS]") + 7) + 1,
                    "contactPointCloudMap_count = 1\n");
  both.files.push_back(cloudFiles().front());
  s.emplace_back("floor_and_walls", joinBundle(both));
  return s;
}

int hmcl::fuzz::testOneInput(const uint8_t* data, std::size_t size)
{
  hmcl::maps::registerAllClasses();
  Bundle b;
  if (!hmcl::fuzz::splitBundle(data, size, b, {"maps.ini"}) || !staysInBundle(b.first))
  {
    hmcl::fuzz::note("skipped: not a bundle or a path out of it");
    return 0;
  }
  hmcl::fuzz::clearScratch();
  const std::string ini = hmcl::fuzz::writeScratch("maps.ini", b.first);
  for (const auto& [name, bytes] : b.files)
    if (name != "maps.ini") hmcl::fuzz::writeScratch(name, bytes);
  try
  {
    const hmcl::common::IniFile cfg(ini);
    const auto mm = hmcl::maps::load_maps(cfg);
    weigh(*mm);
    hmcl::fuzz::note("loaded " + std::to_string(mm->maps.size()) + " maps");
  }
  catch (const std::exception& e)
  {
    hmcl::fuzz::expectNamed(e, hmcl::fuzz::scratchDir());
  }
  return 0;
}
