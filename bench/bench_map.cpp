// SPDX-License-Identifier: BSD-3-Clause
// The grid maps at site scale (doc/benchmarks.md), in one binary and one run:
//   map/bytes/exp3_course              bytes per surveyed cell of the Experiment 3 class map
//                                      and its heights alone, dense and tiled (counters)
//   map/load/<site>/<layout>           a load through the [MAPS] ini as haptic-localize does
//                                      it (heights smoothed, class palette or distance
//                                      transforms built): time, resident memory it added
//                                      (rss_MB, and per surveyed cell) and its peak, the
//                                      last iteration's (each starts after malloc_trim)
//     site200_10pct/tiled_hmap          200 x 200 m at 2 cm, 10 % surveyed (corridors)
//     site60_full/<tiled_hmap|dense_png> 60 x 60 m at 2 cm, all surveyed
//   map/step/HLGC/dense_vs_tiled/100000  the Experiment 3 filter step on the dense class map
//                                      and on its tiled copy, stepped in turn
// The sites come from hmcl-site (bench/site.h), made once into $TMPDIR/hmcl-bench-sites.
//   build/bin/hmcl-bench --benchmark_filter=map/
#include <benchmark/benchmark.h>
#include <hmcl/common/ini.h>
#include <hmcl/maps/load_maps.h>
#include <hmcl/pf/CHapticLocalizer.h>
#include <malloc.h>
#include <mrpt/system/filesystem.h>

#include <chrono>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "scene.h"
#include "site.h"

namespace
{
using hmcl::maps::CTerrainClassGridMap;

/** The site's maps.ini (and site.ini for the dense PNG copy), made by hmcl-site if absent. */
std::string siteDir(const std::string& name, const std::string& args)
{
  const char* tmp = std::getenv("TMPDIR");
  const std::string dir = std::string(tmp && *tmp ? tmp : "/tmp") + "/hmcl-bench-sites/" + name;
  if (!mrpt::system::fileExists(dir + "/maps.ini"))
  {
    const std::string cmd = std::string(HMCL_BINARY_DIR) + "/bin/hmcl-site " + args +
                            " --out-dir " + dir + " > " + dir + ".log 2>&1";
    mrpt::system::createDirectory(mrpt::system::extractFileDirectory(dir));
    if (std::system(cmd.c_str()) != 0)
      throw std::runtime_error("bench: '" + cmd + "' failed (see " + dir + ".log)");
  }
  return dir;
}

void mapBytes(benchmark::State& st)
{
  const hmcl::common::IniFile ini(std::string(HMCL_SOURCE_DIR) + "/config_ini/exp3_hlgc.ini");
  const auto maps = hmcl::maps::load_maps(ini);
  const auto dense = *maps->mapByClass<CTerrainClassGridMap>();
  // the batch path's table and memo are part of the dense map's working memory
  hmcl::bench::Scene s(true);
  hmcl::maps::TPoseBatch none;
  for (const auto& o : s.sf) dense.addLogLikelihoodBatch(*o, none, nullptr);
  auto tiled = dense;
  for (auto _ : st) tiled = dense, tiled.makeTiled();
  const double known = double(dense.sizeX() * dense.sizeY() - dense.unknownCells());
  hmcl::maps::CElevationGridMap he = dense, ht = dense;
  ht.makeTiled();
  st.counters["class_dense"] = double(dense.gridBytes()) / known;
  st.counters["class_tiled"] = double(tiled.gridBytes()) / known;
  st.counters["elevation_dense"] = double(he.CElevationGridMap::gridBytes()) / known;
  st.counters["elevation_tiled"] = double(ht.CElevationGridMap::gridBytes()) / known;
  st.counters["palette"] = double(tiled.paletteSize());
}

void mapLoad(benchmark::State& st, const std::string& name, const std::string& args,
             const std::string& ini)
{
  const std::string file = siteDir(name, args) + "/" + ini;
  double rss = 0, peak = 0, cells = 0, gridBytes = 0;
  for (auto _ : st)
  {
    // the memory the last iteration freed back to the system first, so that this one's
    // allocations show in the resident size
    malloc_trim(0);
    hmcl::bench::resetPeak();
    const double rss0 = double(hmcl::bench::residentBytes());
    const auto t0 = std::chrono::steady_clock::now();
    auto maps = hmcl::maps::load_maps(hmcl::common::IniFile(file));
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    st.SetIterationTime(dt);
    rss = double(hmcl::bench::residentBytes()) - rss0;
    peak = double(hmcl::bench::peakResidentBytes()) - rss0;
    const auto m = maps->mapByClass<CTerrainClassGridMap>();
    cells = double(m->sizeX() * m->sizeY() - m->unknownCells());
    gridBytes = double(m->gridBytes());
  }
  st.counters["rss_MB"] = rss / 1e6;
  st.counters["peak_MB"] = peak / 1e6;
  st.counters["surveyed_Mcells"] = cells / 1e6;
  st.counters["rss_B_per_cell"] = rss / cells;
  st.counters["grid_B_per_cell"] = gridBytes / cells;
}

/** Two localizers of the same scene and seed, on the dense class map and on its tiled
 *  copy, stepped in turns of 8 steps (alternating which goes first). */
void stepDenseVsTiled(benchmark::State& st)
{
  const hmcl::bench::Scene& s = hmcl::bench::scene(true);
  hmcl::bench::Scene t(true);
  t.map->mapByClass<CTerrainClassGridMap>()->makeTiled();
  hmcl::pf::TLocalizerOptions o;
  o.pf.sampleSize = int(st.range(0));
  o.pf.BETA = 0.5;
  o.pf.resamplingMethod = mrpt::bayes::CParticleFilter::prSystematic;
  o.threads = 1;
  hmcl::pf::CHapticLocalizer dense(o, s.map, 1), tiled(o, t.map, 1);
  dense.initialize(s.x0);
  tiled.initialize(t.x0);
  int k = 0;
  for (; k < 3; ++k) dense.step(s.acts[k & 1], s.sf), tiled.step(t.acts[k & 1], t.sf);
  using clock = std::chrono::steady_clock;
  double td = 0, tt = 0;
  constexpr int kTurn = 8;
  const auto turn = [&](hmcl::pf::CHapticLocalizer& loc, const hmcl::bench::Scene& sc, double& acc)
  {
    const auto a = clock::now();
    for (int j = 0; j < kTurn; ++j) loc.step(sc.acts[(k + j) & 1], sc.sf);
    acc += std::chrono::duration<double>(clock::now() - a).count();
  };
  int turns = 0;
  for (auto _ : st)
  {
    if (turns++ & 1)
      turn(dense, s, td), turn(tiled, t, tt);
    else
      turn(tiled, t, tt), turn(dense, s, td);
    k += kTurn;
  }
  hmcl::bench::checkOnCourse(st, s, dense.particles().lastStats().mean);
  hmcl::bench::checkOnCourse(st, t, tiled.particles().lastStats().mean);
  const double n = double(st.iterations()) * kTurn;
  st.counters["ms_dense"] = 1e3 * td / n;
  st.counters["ms_tiled"] = 1e3 * tt / n;
  st.counters["tiled_over_dense"] = tt / td;
}
}  // namespace

BENCHMARK(mapBytes)->Name("map/bytes/exp3_course")->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(mapLoad, site200, "site200_10pct",
                  "--size 200 --coverage 0.1 --embed-ini " HMCL_SOURCE_DIR
                  "/config_ini/exp3_hlgc.ini",
                  "maps.ini")
    ->Name("map/load/site200_10pct/tiled_hmap")
    ->Iterations(3)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(mapLoad, site60, "site60_full", "--size 60 --coverage 1 --patch 2 --png",
                  "maps.ini")
    ->Name("map/load/site60_full/tiled_hmap")
    ->Iterations(3)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(mapLoad, site60png, "site60_full", "--size 60 --coverage 1 --patch 2 --png",
                  "site.ini")
    ->Name("map/load/site60_full/dense_png")
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(stepDenseVsTiled)
    ->Name("map/step/HLGC/dense_vs_tiled")
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond);
