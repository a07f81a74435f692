// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/sim/Simulator.h>

#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

namespace hmcl::common
{
class IniFile;
}

namespace hmcl::apps
{
/** The programs' logic; each returns the process exit code and prints errors itself
 *  ("<program>: error: ..."). The `main`s only forward to these. */
int localize_main(int argc, char** argv);
int simulate_main(int argc, char** argv);
int eval_main(int argc, char** argv);
int terrain_train_main(int argc, char** argv);
int terrain_classify_main(int argc, char** argv);
int robot_emulator_main(int argc, char** argv);
int mapgen_main(int argc, char** argv);

/** A simulation ini with preset `preset` ("" for none: the entries of <the ini's
 *  folder>/presets/<preset>.ini, e.g. config_ini/presets/ideal.ini) and then the
 *  `Section.key=value` overrides `sets` applied over it. Throws naming the file when there is
 *  no such preset. */
std::unique_ptr<hmcl::common::IniFile> simulation_ini(const std::string& config,
                                                      const std::string& preset,
                                                      const std::vector<std::string>& sets);

/** haptic-simulate's run (Experiments 1-3, chosen by the ini): writes DIR/run.rawlog, the
 *  trajectories and the maps, and reports on `out`. `distance` > 0 overrides the trial's;
 *  `surveyPly`: also the laser scan of the course, DIR/survey.ply (Experiments 1 and 3);
 *  `kidnap`: the robot is carried once (Experiments 1 and 3). */
void simulate_run(const hmcl::common::IniFile& ini, int trial, unsigned seed, double distance,
                  const std::string& outDir, std::ostream& out, bool surveyPly = false,
                  const std::optional<hmcl::sim::TSimulationOptions::TKidnap>& kidnap = {});
}  // namespace hmcl::apps
