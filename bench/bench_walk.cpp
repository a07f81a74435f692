// SPDX-License-Identifier: BSD-3-Clause
// A long simulated walk replayed by the haptic localizer: wall time per walk and the memory
// of the trajectory ancestry (LineageStore) at the end.
//   walk/<hours>h/<particles>: Experiment 1's loop (course + flat return), one touchdown
//   every 1 s, so an hour is 3600 steps; counters: lineage_MB (pool capacity),
//   lineage_nodes, lag_steps (the ring of recent steps), steps.
//   build/bin/hmcl-bench --benchmark_filter=walk
#include <benchmark/benchmark.h>
#include <hmcl/localize/rawlog_source.h>
#include <hmcl/maps/load_maps.h>
#include <hmcl/pf/CHapticLocalizer.h>
#include <hmcl/sim/Simulator.h>
#include <mrpt/config/CConfigFile.h>
#include <mrpt/system/filesystem.h>

#include <map>
#include <memory>

namespace
{
/** The rawlog of an n-hour walk, simulated once per process (seed 1). */
const std::vector<hmcl::localize::RawlogStep>& walk(int hours)
{
  static std::map<int, std::vector<hmcl::localize::RawlogStep>> cache;
  auto it = cache.find(hours);
  if (it != cache.end()) return it->second;
  mrpt::config::CConfigFile ini(std::string(HMCL_SOURCE_DIR) + "/config_ini/exp1_sim.ini");
  hmcl::sim::TSimulationOptions o;
  o.loadFromConfigFile(ini, 1);
  const double steps = 3600.0 * hours;
  o.trial.distance = steps * o.robot.step_length * 0.93;  // ~7 % of the steps are turns
  o.trial.duration = steps;
  const std::string dir = mrpt::system::getTempFileName() + "_walk" + std::to_string(hours);
  hmcl::sim::Simulator(o, 1).run(dir, nullptr);
  return cache[hours] = hmcl::localize::read_rawlog(dir + "/run.rawlog");
}

void walkReplay(benchmark::State& st)
{
  const int hours = int(st.range(0));
  const auto& steps = walk(hours);
  mrpt::config::CConfigFile ini(std::string(HMCL_SOURCE_DIR) + "/config_ini/exp1_hlg.ini");
  const auto map = hmcl::maps::load_maps(ini);
  hmcl::pf::TLocalizerOptions o;
  o.loadFromConfigFile(ini);
  o.pf.sampleSize = int(st.range(1));
  std::size_t nodes = 0, live = 0, bytes = 0;
  for (auto _ : st)
  {
    hmcl::pf::CHapticLocalizer loc(o, map, 1);
    const auto gt0 = hmcl::localize::find_pose(*steps.front().sf, "ground_truth");
    loc.initialize(gt0 ? gt0->pose.mean : mrpt::poses::CPose3D());
    static const mrpt::obs::CActionCollection kNone;
    for (const auto& s : steps) loc.step(s.acts ? *s.acts : kNone, *s.sf);
    nodes = loc.particles().lineageNodes();
    live = loc.particles().lineageWindow().lag();
    bytes = loc.particles().lineageBytes();
  }
  st.counters["steps"] = double(steps.size());
  st.counters["lineage_nodes"] = double(nodes);
  st.counters["lag_steps"] = double(live);
  st.counters["lineage_MB"] = double(bytes) / 1e6;
}
}  // namespace

BENCHMARK(walkReplay)
    ->Name("walk")
    ->ArgNames({"h", "N"})
    ->Args({1, 10000})
    ->Args({10, 10000})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
