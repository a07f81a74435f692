// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/apps/apps.h>
#include <hmcl/apps/run_program.h>
#include <hmcl/common/ini.h>
#include <hmcl/eval/plots.h>
#include <hmcl/eval/trajectory.h>
#include <mrpt/3rdparty/tclap/CmdLine.h>
#include <mrpt/system/filesystem.h>

#include <iomanip>
#include <iostream>

namespace hmcl::apps
{
int eval_main(int argc, char** argv)
{
  return run_program(
      "haptic-eval",
      [&]() -> int
      {
        TCLAP::CmdLine cmd("haptic-eval: ATE of trajectories against ground truth, with plots", ' ',
                           "0.1");
        TCLAP::ValueArg<std::string> gt("g", "gt", "ground truth (TUM)", true, "", "FILE", cmd);
        TCLAP::MultiArg<std::string> est("e", "est", "estimate (TUM); repeat for several", true,
                                         "FILE", cmd);
        TCLAP::MultiArg<std::string> label("l", "label", "name of each --est, in order", false,
                                           "NAME", cmd);
        TCLAP::ValueArg<std::string> region(
            "", "region",
            "also report ATE inside xmin,xmax,ymin,ymax (ground-truth "
            "position)",
            false, "", "BOX", cmd);
        TCLAP::ValueArg<std::string> plot("p", "plot-prefix",
                                          "write <prefix>_xyz_yaw.png, _top.png and _error.png",
                                          false, "", "PREFIX", cmd);
        TCLAP::ValueArg<std::string> title("", "title", "plot title", false, "haptic-mcl", "TEXT",
                                           cmd);
        TCLAP::ValueArg<std::string> bgMap(
            "", "class-map",
            "draw the top view over this class map (the map_class.ini haptic-simulate writes)",
            false, "", "INI", cmd);
        TCLAP::ValueArg<double> maxDt("", "max-dt", "time-stamp matching tolerance [s]", false,
                                      0.05, "S", cmd);
        TCLAP::MultiArg<std::string> statsCsv(
            "", "stats",
            "a localizer's stats.csv (repeat, in the order of --est): with --plot-prefix, also "
            "<prefix>_modes.png, the particle set's modes and count against the step",
            false, "FILE", cmd);
        if (!cmd.parse(argc, argv)) return 2;  // MRPT's TCLAP prints the error and returns false

        std::vector<hmcl::eval::NamedTrajectory> all;
        all.push_back({"ground truth", hmcl::eval::load_tum(gt.getValue())});
        if (all.front().traj.empty())
          throw std::runtime_error("ground truth '" + gt.getValue() + "' is empty");
        const auto& labels = label.getValue();
        for (std::size_t i = 0; i < est.getValue().size(); ++i)
        {
          const auto& f = est.getValue()[i];
          all.push_back({i < labels.size() ? labels[i] : mrpt::system::extractFileName(f),
                         hmcl::eval::load_tum(f)});
        }
        std::optional<hmcl::eval::Box2D> box;
        if (!region.getValue().empty()) box = hmcl::eval::parse_box(region.getValue());

        std::cout << std::left << std::setw(18) << "trajectory" << std::right << std::setw(9)
                  << "ATE" << std::setw(8) << "x" << std::setw(8) << "y" << std::setw(8) << "z"
                  << std::setw(9) << "yaw[deg]" << std::setw(8) << "max" << std::setw(7) << "n";
        if (box) std::cout << std::setw(12) << "ATE@region";
        std::cout << "\n" << std::fixed << std::setprecision(3);
        for (std::size_t i = 1; i < all.size(); ++i)
        {
          const auto a = hmcl::eval::compute_ate(all[0].traj, all[i].traj, maxDt.getValue());
          if (a.matched == 0)
            throw std::runtime_error("no pose of '" + all[i].name +
                                     "' matches the ground truth in time");
          std::cout << std::left << std::setw(18) << all[i].name << std::right << std::setw(9)
                    << a.ate << std::setw(8) << a.ate_x << std::setw(8) << a.ate_y << std::setw(8)
                    << a.ate_z << std::setw(9) << a.yaw_deg << std::setw(8) << a.max << std::setw(7)
                    << a.matched;
          if (box)
          {
            const auto b = hmcl::eval::compute_ate(all[0].traj, all[i].traj, maxDt.getValue(),
                                                   [&](const mrpt::poses::CPose3D& p)
                                                   { return box->contains(p.x(), p.y()); });
            std::cout << std::setw(12) << b.ate;
          }
          std::cout << "\n";
        }
        if (!plot.getValue().empty())
        {
          std::optional<hmcl::eval::TopViewBackground> bg;
          if (!bgMap.getValue().empty())
          {
            // the class image and its grid, from the map's ini
            const hmcl::common::IniFile mi(bgMap.getValue());
            const std::string s = "MAPS_terrainClassGridMap_00_creationOpts";
            if (!mi.sectionExists(s))
              throw std::runtime_error("--class-map " + bgMap.getValue() + ": no section [" + s +
                                       "]");
            for (const char* k : {"class_file", "x_min", "y_min", "resolution"})
              hmcl::common::requireKey(mi, s, k);
            bg = hmcl::eval::TopViewBackground{
                hmcl::common::resolvePath(hmcl::common::configBaseDir(mi),
                                          mi.read_string(s, "class_file", "")),
                mi.read_double(s, "x_min", 0), mi.read_double(s, "y_min", 0),
                mi.read_double(s, "resolution", 0.02)};
          }
          auto files = hmcl::eval::plot_trajectories(plot.getValue(), all, title.getValue(),
                                                     bg ? &*bg : nullptr);
          files.push_back(hmcl::eval::plot_errors(plot.getValue(), all, title.getValue()));
          if (!statsCsv.getValue().empty())
          {
            std::vector<std::pair<std::string, std::string>> st;
            for (std::size_t i = 0; i < statsCsv.getValue().size(); ++i)
              st.push_back({i + 1 < all.size() ? all[i + 1].name : statsCsv.getValue()[i],
                            statsCsv.getValue()[i]});
            files.push_back(hmcl::eval::plot_filter_stats(plot.getValue(), st, title.getValue()));
          }
          std::cout << "Plots:";
          for (const auto& f : files) std::cout << " " << f;
          std::cout << "\n";
        }
        return 0;
      });
}
}  // namespace hmcl::apps
