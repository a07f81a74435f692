// SPDX-License-Identifier: BSD-3-Clause
// hmcl-site: writes a synthetic site map (bench/site.h) as DIR/site.hmap and DIR/maps.ini,
// for the map benchmarks and for haptic-localize --maps-ini at site scale:
//   hmcl-site --size 200 --coverage 0.1 --embed-ini config_ini/exp3_hlgc.ini --out-dir DIR
#include <hmcl/common/ini.h>
#include <hmcl/maps/load_maps.h>
#include <mrpt/3rdparty/tclap/CmdLine.h>
#include <mrpt/system/filesystem.h>

#include <chrono>
#include <fstream>
#include <iostream>

#include "site.h"

int main(int argc, char** argv)
{
  try
  {
    TCLAP::CmdLine cmd("hmcl-site: a synthetic site map at the scale robots inspect", ' ', "1.0");
    TCLAP::ValueArg<double> size("", "size", "side of the square site [m]", false, 200, "M", cmd);
    TCLAP::ValueArg<double> coverage("", "coverage", "share surveyed, in corridors (1 = all)",
                                     false, 0.1, "F", cmd);
    TCLAP::ValueArg<double> res("", "resolution", "cell size [m]", false, 0.02, "M", cmd);
    TCLAP::ValueArg<unsigned> seed("", "seed", "terrain texture and materials", false, 1, "N", cmd);
    TCLAP::ValueArg<std::string> embed(
        "", "embed-ini",
        "a localizer ini whose class map is embedded at its coordinates; its likelihood "
        "sections go into maps.ini",
        false, "", "INI", cmd);
    TCLAP::ValueArg<double> patch("", "patch", "side of a material patch [m]", false, 5, "M", cmd);
    TCLAP::SwitchArg png("", "png", "also the dense PNG map, DIR/site.{png,ini}", cmd);
    TCLAP::ValueArg<std::string> out("o", "out-dir", "output directory", true, "", "DIR", cmd);
    cmd.parse(argc, argv);
    if (!(size.getValue() > 1 && size.getValue() <= 5000))
      throw std::runtime_error("--size must be in (1, 5000] m");
    if (!(coverage.getValue() > 0 && coverage.getValue() <= 1))
      throw std::runtime_error("--coverage must be in (0, 1]");
    if (!(res.getValue() >= 0.005 && res.getValue() <= 1))
      throw std::runtime_error("--resolution must be in [0.005, 1] m");
    const std::string dir = out.getValue();
    if (!mrpt::system::directoryExists(dir) && !mrpt::system::createDirectory(dir))
      throw std::runtime_error("cannot create directory " + dir);
    hmcl::bench::TSiteOptions o;
    o.size = size.getValue(), o.coverage = coverage.getValue(), o.resolution = res.getValue();
    o.seed = seed.getValue();
    o.patch = patch.getValue();
    if (!(o.patch > 0)) throw std::runtime_error("--patch must be > 0");
    const std::string sec = "MAPS_terrainClassGridMap_00";
    mrpt::maps::CMultiMetricMap::Ptr embedded;
    if (!embed.getValue().empty())
    {
      // the course's survey heights as they are (the loader smooths the site)
      const hmcl::common::IniFile ini(embed.getValue(), {sec + "_likelihoodOpts.foot_radius=0"});
      embedded = hmcl::maps::load_maps(ini);
      o.embed = embedded->mapByClass<hmcl::maps::CTerrainClassGridMap>().get();
      if (!o.embed) throw std::runtime_error(embed.getValue() + ": no terrainClassGridMap");
    }
    const auto t0 = std::chrono::steady_clock::now();
    const auto site = hmcl::bench::makeSite(o);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto known = site->sizeX() * site->sizeY() - site->unknownCells();
    std::cout << "hmcl-site: " << site->sizeX() << " x " << site->sizeY() << " cells, " << known
              << " surveyed (" << 100.0 * double(known) / double(site->sizeX() * site->sizeY())
              << " %), " << site->tiles()->storedTiles() << " tiles, palette "
              << site->paletteSize() << " entries, " << double(site->gridBytes()) / double(known)
              << " bytes per surveyed cell; built in " << dt << " s\n";
    site->saveToHmap(dir + "/site.hmap");
    std::ofstream f(dir + "/maps.ini");
    f << "# A synthetic site (hmcl-site), " << o.size << " m, " << 100 * o.coverage
      << " % surveyed\n[MAPS]\nterrainClassGridMap_count = 1\n\n[" << sec
      << "_creationOpts]\nfile = site.hmap\n";
    if (!embed.getValue().empty())
    {
      const hmcl::common::IniFile ini(embed.getValue());
      for (const char* s : {"_likelihoodOpts", "_classLikelihoodOpts"})
      {
        f << "\n[" << sec << s << "]\n";
        std::vector<std::string> keys;
        ini.getAllKeys(sec + s, keys);
        for (const auto& k : keys) f << k << " = " << ini.read_string(sec + s, k, "") << "\n";
      }
    }
    std::cout << "Wrote " << dir << "/site.hmap and " << dir << "/maps.ini\n";
    if (png.getValue())
    {
      site->makeDense();
      site->saveWithIni(dir, "site");
      std::cout << "Wrote " << dir << "/site.{png,ini}, site_classes.png (dense)\n";
    }
    return 0;
  }
  catch (const std::exception& e)
  {
    std::cerr << "hmcl-site: " << hmcl::common::errorMessage(e) << "\n";
    return 1;
  }
}
