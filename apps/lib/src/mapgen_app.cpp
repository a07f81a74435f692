// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/apps/apps.h>
#include <hmcl/apps/run_program.h>
#include <hmcl/common/ini.h>
#include <hmcl/maps/mapgen.h>
#include <hmcl/sim/TerrainCourse.h>
#include <mrpt/3rdparty/tclap/CmdLine.h>
#include <mrpt/system/filesystem.h>

#include <iomanip>
#include <iostream>
#include <set>
#include <sstream>

namespace hmcl::apps
{
int mapgen_main(int argc, char** argv)
{
  return run_program(
      "haptic-mapgen",
      [&]() -> int
      {
        TCLAP::CmdLine cmd(
            "haptic-mapgen: prior maps from a registered point cloud (a site survey): the "
            "elevation grid M, the class map Mc (given where each material is) and the "
            "point cloud M3, with DIR/maps.ini declaring them for haptic-localize --maps-ini",
            ' ', "0.1");
        TCLAP::ValueArg<std::string> cloudArg("c", "cloud",
                                              "the survey: .ply (ascii or binary) "
                                              "or .txt/.xyz (x y z per line)",
                                              true, "", "FILE", cmd);
        TCLAP::ValueArg<double> res("r", "resolution", "grid cell size [m]", false, 0.02, "M", cmd);
        TCLAP::ValueArg<std::string> classes(
            "", "classes",
            "where each material is: a course file's 'classes', 'colors' and 'material' lines "
            "(boxes or 'material NAME polygon x1 y1 ...'; the course's other lines are ignored)",
            false, "", "FILE", cmd);
        TCLAP::ValueArg<std::string> kind(
            "k", "kind",
            "maps to write, comma list of elevation, class, cloud (default: class with "
            "--classes, else elevation)",
            false, "", "LIST", cmd);
        TCLAP::ValueArg<std::string> out("o", "out-dir", "output directory", true, "", "DIR", cmd);
        TCLAP::ValueArg<std::string> classImage(
            "", "class-image",
            "the class layer from a label image aligned to the grid (RGB PNG, row 0 = y max, "
            "one pixel per cell, colours as --classes FILE's 'colors' line names them) "
            "instead of its material lines",
            false, "", "PNG", cmd);
        TCLAP::ValueArg<std::string> format(
            "", "format",
            "grid map files: png (images + ini keys) or hmap (binary, tiled: only surveyed "
            "tiles, fast to load; for large sites)",
            false, "png", "png|hmap", cmd);
        TCLAP::ValueArg<std::string> bounds(
            "", "bounds",
            "grid extent (cell centres) xmin,xmax,ymin,ymax [m] (default: the cloud's)", false, "",
            "XMIN,XMAX,YMIN,YMAX", cmd);
        TCLAP::ValueArg<double> maxHole("", "max-hole",
                                        "fill holes up to this size across [m]; larger stay "
                                        "unknown (a foot there weighs as outside the map)",
                                        false, 0.10, "M", cmd);
        TCLAP::ValueArg<double> layerGap("", "layer-gap",
                                         "a height gap that splits a cell's points into layers "
                                         "(overhangs); the lowest is the ground [m]",
                                         false, 0.10, "M", cmd);
        TCLAP::ValueArg<double> voxel("", "voxel", "voxel size of the point cloud map M3 [m]",
                                      false, 0.01, "M", cmd);
        if (!cmd.parse(argc, argv)) return 2;

        std::set<std::string> kinds;
        {
          std::string k = kind.getValue();
          if (k.empty()) k = classes.getValue().empty() ? "elevation" : "class";
          std::stringstream s(k);
          for (std::string w; std::getline(s, w, ',');)
          {
            if (w != "elevation" && w != "class" && w != "cloud")
              throw std::runtime_error("--kind: unknown map kind '" + w +
                                       "' (use elevation, class, cloud)");
            kinds.insert(w);
          }
        }
        if (kinds.count("elevation") && kinds.count("class"))
          throw std::runtime_error("--kind: elevation or class, not both (Mc holds the heights)");
        if (kinds.count("class") && classes.getValue().empty())
          throw std::runtime_error("--kind class needs --classes FILE");
        if (!classImage.getValue().empty() && classes.getValue().empty())
          throw std::runtime_error(
              "--class-image needs --classes FILE (the class names and colours)");
        hmcl::maps::TElevationFromCloudOptions eo;
        eo.resolution = res.getValue();
        eo.max_hole = maxHole.getValue();
        eo.layer_gap = layerGap.getValue();
        if (!(eo.resolution > 0 && eo.resolution <= 10))
          throw std::runtime_error("--resolution must be in (0, 10] m");
        if (eo.max_hole < 0 || !(eo.layer_gap > 0) || !(voxel.getValue() > 0))
          throw std::runtime_error("--max-hole must be >= 0, --layer-gap and --voxel > 0");
        if (!bounds.getValue().empty())
        {
          std::vector<double> b;
          std::stringstream s(bounds.getValue());
          for (std::string w; std::getline(s, w, ',');)
          {
            const auto v = hmcl::common::parseNumber(w);
            if (!v) throw std::runtime_error("--bounds: '" + w + "' is not a number");
            b.push_back(*v);
          }
          if (b.size() != 4 || !(b[1] > b[0]) || !(b[3] > b[2]))
            throw std::runtime_error(
                "--bounds needs xmin,xmax,ymin,ymax with xmin < xmax, ymin < ymax");
          eo.x_min = b[0], eo.x_max = b[1], eo.y_min = b[2], eo.y_max = b[3];
        }
        if (format.getValue() != "png" && format.getValue() != "hmap")
          throw std::runtime_error("--format: '" + format.getValue() + "' is not png or hmap");
        const auto fmt = format.getValue() == "hmap"
                             ? hmcl::maps::CElevationGridMap::MapFormat::Hmap
                             : hmcl::maps::CElevationGridMap::MapFormat::Png;
        const std::string ext = format.getValue() == "hmap" ? "hmap" : "png";
        const std::string dir = out.getValue();
        if (!mrpt::system::directoryExists(dir) && !mrpt::system::createDirectory(dir))
          throw std::runtime_error("cannot create directory " + dir);

        const auto cloud = hmcl::maps::loadCloud(cloudArg.getValue());
        std::cout << "haptic-mapgen: " << cloud.size() << " points from " << cloudArg.getValue()
                  << "\n";
        std::string gridIni;
        if (kinds.count("elevation") || kinds.count("class"))
        {
          hmcl::maps::TMapgenStats st;
          const auto grid = hmcl::maps::elevationFromCloud(cloud, eo, &st, &std::cerr);
          std::cout << "Grid " << grid.sizeX() << " x " << grid.sizeY() << " cells at "
                    << eo.resolution << " m: " << st.surveyed << " surveyed, " << st.filled
                    << " filled (holes up to " << eo.max_hole << " m), " << st.unknown
                    << " unknown, " << st.overhang_cells << " with an overhang; " << st.outliers
                    << " outlier points of " << st.points_in_grid << "\n";
          if (kinds.count("elevation"))
          {
            grid.saveWithIni(dir, "map_elevation", fmt);
            gridIni = "map_elevation.ini";
            std::cout << "Wrote " << dir << "/map_elevation.{" << ext << ",ini}\n";
          }
          else
          {
            const auto course = hmcl::sim::TerrainCourse::load(classes.getValue());
            if (course.classes().empty())
              throw std::runtime_error(classes.getValue() + ": no 'classes' line");
            std::vector<uint8_t> cls;
            if (classImage.getValue().empty())
              cls = hmcl::maps::rasterizeClasses(
                  grid, [&](double x, double y) { return course.materialAt(x, y); });
            else
            {
              // the label image on the grid, in the colours the classes file names
              auto labels = course.classMap(
                  grid, std::vector<uint8_t>(grid.sizeX() * grid.sizeY(),
                                             hmcl::maps::CTerrainClassGridMap::kNoClass));
              labels.loadClassPNG(classImage.getValue(), labels.classes(), labels.colors());
              cls.resize(grid.sizeX() * grid.sizeY());
              for (std::size_t iy = 0; iy < grid.sizeY(); ++iy)
                for (std::size_t ix = 0; ix < grid.sizeX(); ++ix)
                  cls[iy * grid.sizeX() + ix] = labels.classCell(ix, iy);
            }
            const auto mc = course.classMap(grid, cls);
            const auto none = std::size_t(std::count(cls.begin(), cls.end(), uint8_t(255)));
            std::cout << "Classes: " << course.classes().size() << " from " << classes.getValue()
                      << "; " << none << " cells with no material\n";
            mc.saveWithIni(dir, "map_class", fmt);
            gridIni = "map_class.ini";
            std::cout << "Wrote " << dir << "/map_class.{" << ext << ",ini}"
                      << (ext == "png" ? ", map_class_classes.png" : "") << "\n";
          }
        }
        std::string cloudFile;
        if (kinds.count("cloud"))
        {
          auto m3 = hmcl::maps::voxelDownsample(cloud, voxel.getValue());
          if (!m3.saveToPlyFile(dir + "/map_cloud.ply", true))
            throw std::runtime_error("cannot write " + dir + "/map_cloud.ply");
          std::cout << "Point cloud map: " << m3.size() << " points (voxel " << voxel.getValue()
                    << " m); wrote " << dir << "/map_cloud.ply\n";
          cloudFile = "map_cloud.ply";
        }
        hmcl::maps::writeMapsIni(dir, gridIni, cloudFile, "the survey, voxel-downsampled");
        std::cout << "Wrote " << dir << "/maps.ini (haptic-localize --maps-ini " << dir
                  << "/maps.ini)\n";
        return 0;
      });
}
}  // namespace hmcl::apps
