// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/apps/apps.h>
#include <hmcl/apps/run_program.h>
#include <hmcl/apps/snapshot.h>
#include <hmcl/common/ini.h>
#include <hmcl/localize/LocalizeRun.h>
#include <mrpt/3rdparty/tclap/CmdLine.h>

#include <algorithm>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace hmcl::apps
{
namespace
{
/** `v`, a comma list of step numbers given to option `opt` (empty: none); -1, the last
 *  step, where `lastAllowed`. */
std::vector<int> stepList(const std::string& opt, const std::string& v, bool lastAllowed = false)
{
  std::vector<int> out;
  std::istringstream ss(v);
  std::string tok;
  while (std::getline(ss, tok, ','))
  {
    const auto k = hmcl::common::parseInteger(tok, lastAllowed ? -1 : 0, 1 << 30);
    if (!k)
      throw std::runtime_error(opt + ": '" + tok + "' is not a step number" +
                               (lastAllowed ? " (or -1, the last)" : ""));
    out.push_back(int(*k));
  }
  return out;
}

/** haptic-localize's command line. */
struct TLocalizeArgs
{
  TCLAP::CmdLine cmd{
      "haptic-localize: haptic Monte Carlo localization of a rawlog or of the live robot", ' ',
      "0.1"};
  TCLAP::ValueArg<std::string> config{
      "c", "config", "ini file (filter, maps, evaluation)", true, "", "FILE", cmd};
  TCLAP::ValueArg<std::string> rawlog{"r",    "rawlog", "input rawlog (or --listen)", false, "",
                                      "FILE", cmd};
  TCLAP::ValueArg<std::string> listen{
      "",
      "listen",
      "localize live: receive the robot's stream (doc/protocol.md) on HOST:PORT; writes "
      "OUT/received.rawlog and OUT/live_stats.json; ends on Ctrl-C / SIGTERM",
      false,
      "",
      "HOST:PORT",
      cmd};
  TCLAP::ValueArg<std::string> replyTo{
      "",          "reply-to", "live: send a POSE datagram per step to HOST:PORT", false, "",
      "HOST:PORT", cmd};
  TCLAP::ValueArg<double> idleExit{
      "",    "idle-exit", "live: end S seconds after the last datagram (default: run until Ctrl-C)",
      false, 0,           "S",
      cmd};
  TCLAP::ValueArg<std::string> initialPose{
      "",
      "initial-pose",
      "initial pose \"x y z yaw pitch roll\" [m, deg] (instead of [Initialization]'s pose "
      "and offsets; its std_* still spread the particles)",
      false,
      "",
      "\"X Y Z YAW PITCH ROLL\"",
      cmd};
  TCLAP::ValueArg<std::string> out{"o", "out-dir", "output directory", true, "", "DIR", cmd};
  TCLAP::ValueArg<unsigned> seed{"s", "seed", "random seed (default 1)", false, 1, "N", cmd};
  TCLAP::ValueArg<std::string> mapsIni{"m",
                                       "maps-ini",
                                       "read the [MAPS] section from this ini instead of --config "
                                       "(e.g. the map_elevation.ini haptic-simulate writes)",
                                       false,
                                       "",
                                       "FILE",
                                       cmd};
  TCLAP::ValueArg<int> particles{"n", "particles", "override [PF_options] sampleSize", false, 0,
                                 "N", cmd};
  TCLAP::MultiArg<std::string> set{"",
                                   "set",
                                   "override an ini value, e.g. --set PF_options.sampleSize=5000 "
                                   "(repeatable; the file is not modified)",
                                   false,
                                   "Section.key=value",
                                   cmd};
  TCLAP::ValueArg<std::string> burstAt{
      "",
      "burst-at",
      "steps (comma list) at which a recovery burst is forced, whatever the lost detector "
      "says: what recovery would do there ([Recovery] enabled)",
      false,
      "",
      "K1,K2,...",
      cmd};
  TCLAP::ValueArg<std::string> restartAt{
      "",
      "restart-at",
      "steps (comma list) after whose update the filter starts again at the step's ground "
      "truth pose",
      false,
      "",
      "K1,K2,...",
      cmd};
  TCLAP::ValueArg<std::string> snapshots{
      "",
      "snapshots",
      "steps (comma list, -1 = last) at which to render the particle cloud to "
      "OUT/snapshot_<step>.png",
      false,
      "",
      "K1,K2,...",
      cmd};
  TCLAP::ValueArg<int> threads{"t",
                               "threads",
                               "threads for the per-particle work (override [Execution] "
                               "threads; the result does not depend on it)",
                               false,
                               0,
                               "N",
                               cmd};
  TCLAP::SwitchArg quiet{"q", "quiet", "no progress line", cmd};

  hmcl::localize::LocalizeRun::TParams params()
  {
    hmcl::localize::LocalizeRun::TParams p;
    auto& pl = p.pipeline;
    pl.config = config.getValue();
    pl.overrides = set.getValue();
    pl.maps_ini = mapsIni.getValue();
    pl.out_dir = out.getValue();
    pl.seed = seed.getValue();
    pl.particles = particles.getValue();
    pl.threads = threads.getValue();
    pl.initial_pose = initialPose.getValue();
    pl.bursts = stepList("--burst-at", burstAt.getValue());
    pl.restarts = stepList("--restart-at", restartAt.getValue());
    p.rawlog = rawlog.getValue();
    p.listen = listen.getValue();
    p.reply_to = replyTo.getValue();
    p.idle_exit = idleExit.getValue();
    p.quiet = quiet.getValue();
    return p;
  }
};

/** --snapshots: the particle cloud of the listed steps rendered to OUT/snapshot_<k>.png. */
hmcl::localize::LocalizeRun::StepHook snapshotHook(std::vector<int> steps, std::string outDir,
                                                   std::ostream& log)
{
  if (steps.empty()) return {};
  return [steps = std::move(steps), outDir = std::move(outDir), &log](
             const hmcl::localize::Pipeline& pl, const hmcl::localize::RawlogStep& s, std::size_t k,
             std::size_t total, const hmcl::localize::TStepOutcome& o)
  {
    for (int sk : steps)
    {
      if (!(sk == int(k) || (sk < 0 && total > 0 && k + 1 == total))) continue;
      const auto& truth = o.observed.truth;
      const std::string f = outDir + "/snapshot_" + std::to_string(k) + ".png";
      std::ostringstream title;
      title << "step " << k << (o.observed.probes ? " (probe)" : "") << ", std x/y "
            << std::setprecision(3) << o.r.std_x << "/" << o.r.std_y << " m";
      render_snapshot(f, *pl.maps(), pl.localizer().particles(), *s.sf, truth ? &*truth : nullptr,
                      title.str());
      log << "Snapshot " << f << "\n";
    }
  };
}

void printAte(const hmcl::localize::TLocalizeResult& res, std::ostream& log)
{
  log << std::setprecision(3) << "ATE [m]  (mean translation error, no alignment)\n";
  for (const auto& [k, a] : res.ate)
    log << "  " << std::left << std::setw(22) << k << std::right << " ATE " << a.ate << "  (x "
        << a.ate_x << ", y " << a.ate_y << ", z " << a.ate_z << ", yaw " << a.yaw_deg << " deg, n "
        << a.matched << ")\n";
  if (!res.target || res.target_error < 0) return;
  const auto& e = res.estimate.back().pose;
  const auto& g = res.ground_truth.back().pose;
  const auto& t = *res.target;
  log << "Final position error [m]: x " << e.x() - g.x() << ", y " << e.y() - g.y() << ", z "
      << e.z() - g.z() << " (norm " << e.distanceTo(g) << ")\n"
      << "Target (" << t.x << ", " << t.y << ", " << t.z << ") reached at " << res.target_error
      << " m from it\n";
}

void printSummary(const hmcl::localize::TLocalizeResult& res, const std::string& outDir,
                  std::ostream& log)
{
  log << "Done: " << res.steps << " steps, " << res.resamplings << " resamplings, " << res.zonly
      << " z-only steps, " << std::fixed << std::setprecision(1) << res.seconds << " s\n";
  if (const auto& c = res.classifier)
    log << "Terrain classifier: " << c->classified << " touchdowns classified ("
        << c->classifiedAhead << " while waiting for their step), " << std::setprecision(2)
        << 1e3 * c->seconds / double(std::max<std::size_t>(1, c->classified)) << " ms each\n";
  if (res.class_checked > 0)
    log << "Terrain class estimates agreeing with the map under the true foot: " << res.class_agree
        << " of " << res.class_checked << " (" << std::setprecision(1)
        << 100.0 * res.class_agreement << " %)\n";
  if (res.has_ground_truth) printAte(res, log);
  log << "Outputs in " << outDir
      << ": estimate.tum best_trajectory.tum odometry.tum stats.csv hypotheses.csv"
      << (res.has_ground_truth ? " ground_truth.tum ate.json" : "") << "\n";
}

int localize(int argc, char** argv)
{
  TLocalizeArgs args;
  if (!args.cmd.parse(argc, argv)) return 2;  // MRPT's TCLAP prints the error and returns false
  const auto p = args.params();
  const auto snapshots = stepList("--snapshots", args.snapshots.getValue(), true);
  const auto res = hmcl::localize::LocalizeRun(p).run(
      std::cout, snapshotHook(snapshots, p.pipeline.out_dir, std::cout));
  if (res.steps > 0) printSummary(res, p.pipeline.out_dir, std::cout);
  return 0;
}
}  // namespace

int localize_main(int argc, char** argv)
{
  return run_program("haptic-localize", [&]() { return localize(argc, argv); });
}

}  // namespace hmcl::apps
