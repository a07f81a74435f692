// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/apps/apps.h>
#include <hmcl/apps/run_program.h>
#include <hmcl/common/ini.h>
#include <hmcl/sim/ProbingSimulator.h>
#include <hmcl/sim/Simulator.h>
#include <hmcl/sim/TerrainCourse.h>
#include <hmcl/sim/TouchdownSynthesizer.h>
#include <mrpt/3rdparty/tclap/CmdLine.h>
#include <mrpt/config/CConfigFile.h>
#include <mrpt/system/filesystem.h>

#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace hmcl::apps
{
namespace
{
std::vector<std::string> preset_overrides(const std::string& config, const std::string& name)
{
  if (name.empty()) return {};
  const std::string dir = mrpt::system::extractFileDirectory(config);
  const std::string file = (dir.empty() ? std::string(".") : dir) + "/presets/" + name + ".ini";
  if (!mrpt::system::fileExists(file))
    throw std::runtime_error("--preset " + name + ": no preset file '" + file + "'");
  const hmcl::common::IniFile preset(file);
  std::vector<std::string> out, sections, keys;
  preset.getAllSections(sections);
  for (const auto& sec : sections)
  {
    keys.clear();
    preset.getAllKeys(sec, keys);
    for (const auto& k : keys) out.push_back(sec + "." + k + "=" + preset.read_string(sec, k, ""));
  }
  return out;
}

/** --course FILE: [Experiment] course_file and waypoints from the course file and its walk. */
std::vector<std::string> course_overrides(const std::string& file)
{
  const auto c = hmcl::sim::TerrainCourse::load(file);
  if (c.walk.empty())
    throw std::runtime_error("--course " + file + ": the course has no 'walk' line");
  std::ostringstream w;
  w.precision(17);
  for (const auto& g : c.walk) w << g.x << " " << g.y << " ";
  return {"Experiment.course_file=" + mrpt::system::toAbsolutePath(file),
          "Experiment.waypoints=" + w.str()};
}
}  // namespace

std::unique_ptr<hmcl::common::IniFile> simulation_ini(const std::string& config,
                                                      const std::string& preset,
                                                      const std::vector<std::string>& sets)
{
  auto overrides = preset_overrides(config, preset);
  overrides.insert(overrides.end(), sets.begin(), sets.end());
  return std::make_unique<hmcl::common::IniFile>(config, overrides);
}

void simulate_run(const hmcl::common::IniFile& ini, int trial, unsigned seed, double distance,
                  const std::string& outDir, std::ostream& out, bool surveyPly,
                  const std::optional<hmcl::sim::TSimulationOptions::TKidnap>& kidnap)
{
  if (ini.sectionExists("Room"))
  {
    if (kidnap) throw std::runtime_error("--kidnap-at: Experiments 1 and 3 only");
    if (surveyPly)
      throw std::runtime_error(
          "--survey-ply: Experiments 1 and 3 only (Experiment 2 writes its room scan, "
          "map_room.txt)");
    // Experiment 2: 3D haptic probing in a room.
    hmcl::sim::TProbingOptions po;
    po.loadFromConfigFile(ini);
    out << "haptic-simulate: config " << ini.path() << " (3D probing), seed " << seed << "\n";
    po.dumpToTextStream(out);
    const auto s = hmcl::sim::ProbingSimulator(po, seed).run(outDir);
    out << "Simulated " << s.steps << " steps, " << s.probes << " probes (" << s.probe_contacts
        << " touched)\nWrote " << outDir
        << "/{run.rawlog, ground_truth.tum, odometry.tum, maps.ini, map_room.txt, "
           "map_elevation.png, button.txt}\n";
    return;
  }
  hmcl::sim::TSimulationOptions o;
  o.loadFromConfigFile(ini, trial);
  o.write_scan = surveyPly;
  o.kidnap = kidnap;
  if (distance > 0)
  {
    o.trial.duration *= distance / o.trial.distance;
    o.trial.distance = distance;
  }
  out << "haptic-simulate: config " << ini.path() << ", trial " << trial << ", seed " << seed
      << "\n";
  o.dumpToTextStream(out);
  if (kidnap)
    out << "Kidnapping at step " << kidnap->step << ": carried by (" << kidnap->dx << ", "
        << kidnap->dy << ") m and " << kidnap->dyaw_deg << " deg, unseen by the odometry\n";
  hmcl::sim::Simulator sim(o, seed);
  const auto s = sim.run(outDir, &std::cerr);
  out << std::fixed << std::setprecision(2) << "Simulated " << s.steps << " steps, " << s.distance
      << " m in " << s.duration << " s; odometry ATE " << std::setprecision(3) << s.odometry_ate
      << " m, final odometry error " << s.odometry_final_error << " m\n"
      << "Wrote " << outDir
      << "/{run.rawlog, ground_truth.tum, odometry.tum, map_elevation.png, map_elevation.ini"
      << (mrpt::system::fileExists(outDir + "/map_class.ini")
              ? ", map_class.png, map_class_classes.png, map_class.ini"
              : "")
      << (surveyPly ? ", survey.ply" : "") << "}\n";
  std::ofstream j(outDir + "/sim_summary.json");
  j << "{\"trial\": " << trial << ", \"seed\": " << seed << ", \"steps\": " << s.steps
    << ", \"distance\": " << s.distance << ", \"duration\": " << s.duration
    << ", \"odometry_ate\": " << s.odometry_ate << "}\n";
}

int simulate_main(int argc, char** argv)
{
  return run_program(
      "haptic-simulate",
      [&]() -> int
      {
        TCLAP::CmdLine cmd(
            "haptic-simulate: simulates a quadruped walking a terrain course (the paper's "
            "Experiment 1) and writes a rawlog, ground truth, odometry and the prior map",
            ' ', "0.1");
        TCLAP::ValueArg<std::string> cfg(
            "c", "config", "simulation ini (e.g. config_ini/exp1_sim.ini)", false, "", "FILE", cmd);
        TCLAP::ValueArg<std::size_t> dataset(
            "", "dataset",
            "instead of a run: write a terrain dataset of N touchdown F/T signals (doc/dataset.md)",
            false, 0, "N", cmd);
        TCLAP::ValueArg<std::string> materials("", "materials",
                                               "material contact models for --dataset", false,
                                               "config_ini/materials.ini", "FILE", cmd);
        TCLAP::ValueArg<int> trial("t", "trial", "trial number: section [Trial<N>] of the ini",
                                   false, 1, "N", cmd);
        TCLAP::ValueArg<unsigned> seed("s", "seed", "random seed (default 1)", false, 1, "S", cmd);
        TCLAP::ValueArg<std::string> out("o", "out-dir", "output directory", true, "", "DIR", cmd);
        TCLAP::ValueArg<double> dist("d", "distance",
                                     "override the trial's distance [m] (duration "
                                     "scaled to keep its speed)",
                                     false, 0, "M", cmd);
        TCLAP::MultiArg<std::string> set("", "set",
                                         "override an ini value, e.g. --set Robot.kin_noise=0.01 "
                                         "(repeatable; the file is not modified)",
                                         false, "Section.key=value", cmd);
        TCLAP::ValueArg<std::string> preset(
            "", "preset",
            "ideal (config_ini/presets/ideal.ini: no correlated kinematics, sinkage, map or "
            "ground-truth error) or realistic (the ini as it is, the default); --set applies "
            "after",
            false, "", "NAME", cmd);
        TCLAP::ValueArg<std::string> course(
            "", "course",
            "walk this course file (maps/*/course.txt) instead of [Experiment] course_file, "
            "along its 'walk' loop (the robot, odometry and survey stay the ini's)",
            false, "", "FILE", cmd);
        TCLAP::SwitchArg surveyPly(
            "", "survey-ply",
            "also write survey.ply: the course as a laser scanner sees it from a few stations "
            "([SurveyScan]: shadows behind blocks, range noise, outliers), for haptic-mapgen",
            cmd);
        TCLAP::ValueArg<int> kidnapAt(
            "", "kidnap-at",
            "carry the robot at this step (with --kidnap): the odometry does not see it", false, -1,
            "STEP", cmd);
        TCLAP::ValueArg<std::string> kidnap(
            "", "kidnap", "the carry: x and y [m, world] and yaw [deg] (with --kidnap-at)", false,
            "", "DX,DY,DYAW_DEG", cmd);
        if (!cmd.parse(argc, argv)) return 2;  // MRPT's TCLAP prints the error and returns false
        std::optional<hmcl::sim::TSimulationOptions::TKidnap> kid;
        if (kidnapAt.isSet() != kidnap.isSet())
          throw std::runtime_error("--kidnap-at and --kidnap go together");
        if (kidnapAt.isSet())
        {
          if (kidnapAt.getValue() < 1) throw std::runtime_error("--kidnap-at: must be >= 1");
          const auto v =
              hmcl::common::parseNumberList(kidnap.getValue()).value_or(std::vector<double>{});
          if (v.size() != 3)
            throw std::runtime_error("--kidnap: expected DX,DY,DYAW_DEG, got '" +
                                     kidnap.getValue() + "'");
          kid = hmcl::sim::TSimulationOptions::TKidnap{std::size_t(kidnapAt.getValue()), v[0], v[1],
                                                       v[2]};
        }

        if (dataset.getValue() > 0)
        {
          const hmcl::common::IniFile mats(materials.getValue(), set.getValue());
          const hmcl::sim::TouchdownSynthesizer synth(mats);
          std::cout << "haptic-simulate: dataset of " << dataset.getValue() << " touchdowns, "
                    << synth.materials().size() << " materials from " << materials.getValue()
                    << ", seed " << seed.getValue() << "\n";
          hmcl::sim::write_touchdown_dataset(synth, dataset.getValue(), seed.getValue(),
                                             out.getValue());
          std::cout << "Wrote " << out.getValue() << "/index.csv and samples/\n";
          return 0;
        }
        if (cfg.getValue().empty())
          throw std::runtime_error("give --config FILE (a run) or --dataset N (a terrain dataset)");
        std::vector<std::string> sets = set.getValue();
        if (course.isSet())
        {
          const auto c = course_overrides(course.getValue());
          sets.insert(sets.begin(), c.begin(), c.end());
        }
        const auto ini = simulation_ini(cfg.getValue(), preset.getValue(), sets);
        simulate_run(*ini, trial.getValue(), seed.getValue(), dist.getValue(), out.getValue(),
                     std::cout, surveyPly.getValue(), kid);
        return 0;
      });
}
}  // namespace hmcl::apps
