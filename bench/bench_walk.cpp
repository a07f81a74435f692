// SPDX-License-Identifier: BSD-3-Clause
// A long simulated walk replayed by haptic-localize's pipeline (libs/localize): wall time per
// walk and the memory of the trajectory ancestry (LineageStore) at the end.
//   walk/<hours>h/<particles>: Experiment 1's loop (course + flat return), one touchdown
//   every 1 s, so an hour is 3600 steps; counters: lineage_MB (pool capacity),
//   lineage_nodes, lag_steps (the ring of recent steps), steps.
//   build/bin/hmcl-bench --benchmark_filter=walk
#include <benchmark/benchmark.h>
#include <hmcl/localize/Pipeline.h>
#include <hmcl/localize/rawlog_source.h>
#include <hmcl/sim/Simulator.h>
#include <mrpt/config/CConfigFile.h>
#include <mrpt/system/filesystem.h>

#include <map>
#include <memory>
#include <sstream>
#include <vector>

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
  // haptic-localize's pipeline (config_ini/exp1_hlg.ini: the start at the first ground truth,
  // the ground truth kept out of the filter), no output files; its set-up is not timed
  hmcl::localize::TPipelineParams p;
  p.config = std::string(HMCL_SOURCE_DIR) + "/config_ini/exp1_hlg.ini";
  p.source = "walk";
  p.particles = int(st.range(1));
  std::ostringstream log;
  std::size_t nodes = 0, live = 0, bytes = 0;
  for (auto _ : st)
  {
    st.PauseTiming();
    hmcl::localize::Pipeline pipeline(p, log);
    pipeline.setup();
    // the pipeline takes the ground truth out of each frame: copies of the cached frames
    std::vector<hmcl::localize::RawlogStep> run;
    for (const auto& s : steps)
      run.push_back({s.acts, std::make_shared<mrpt::obs::CSensoryFrame>(*s.sf)});
    st.ResumeTiming();
    for (std::size_t k = 0; k < run.size(); ++k) pipeline.step(run[k], k);
    const auto& pdf = pipeline.localizer().particles();
    nodes = pdf.lineageNodes();
    live = pdf.lineageWindow().lag();
    bytes = pdf.lineageBytes();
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
