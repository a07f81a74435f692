// SPDX-License-Identifier: BSD-3-Clause
// One haptic filter step (prediction + 4-foot update + resampling when due, after 3 warm-up
// steps) against the particle count, through our CHapticPF and through MRPT's stock
// CMonteCarloLocalization3D with the same map, observation and actions, in one binary and one run.
// The steps go 6.5 cm forward and back in turn, so that however many iterations the benchmark
// runs, the particles stay on the course (a run that checks it has left it fails):
//   pf_step/HLG/<ours|ours_sampled|ours_2threads|stock>/N   Experiment 1 course, 4 feet
//   pf_step/HLGC/<ours|ours_2threads|ours_resample_always|ours_kld|stock>/N
//                                                           Experiment 3 class map, 4 feet
//                                                           + one terrain-class estimate
//                                                           (ours_kld: a global start's first
//                                                           step, KLD-sampling, 2 threads)
//   pf_step/<HLG|HLGC>/ours_1v2threads/100000                1 and 2 threads in turn
//   build/bin/hmcl-bench --benchmark_filter=pf_step
#include <benchmark/benchmark.h>
#include <hmcl/maps/load_maps.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/obs/CObservationTerrainClass.h>
#include <hmcl/pf/CHapticLocalizer.h>
#include <mrpt/config/CConfigFile.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/slam/CMonteCarloLocalization3D.h>
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "scene.h"

namespace
{
using hmcl::bench::Scene;
using hmcl::bench::scene;

/** Steps run before the timed ones, for both filters: the first steps touch fresh memory
 *  (resampling buffers, the first ring slots), which a long run pays once. */
constexpr int kWarmUp = 3;

using hmcl::bench::checkOnCourse;

mrpt::bayes::CParticleFilter::TParticleFilterOptions pfOptions(std::size_t n)
{
  mrpt::bayes::CParticleFilter::TParticleFilterOptions o;
  o.sampleSize = int(n);
  o.BETA = 0.5;
  o.resamplingMethod = mrpt::bayes::CParticleFilter::prSystematic;
  return o;
}

void oursStep(benchmark::State& st, bool withClass, hmcl::pf::TMotionModelOptions::VerticalModel vm,
              int threads, double beta = 0.5)
{
  const auto& s = scene(withClass);
  hmcl::pf::TLocalizerOptions o;
  o.pf = pfOptions(std::size_t(st.range(0)));
  o.pf.BETA = beta;

  o.motion.vertical = vm;
  o.threads = threads;
  hmcl::pf::CHapticLocalizer loc(o, s.map, 1);
  loc.initialize(s.x0);
  int k = 0, resampled = 0;
  for (; k < kWarmUp; ++k) loc.step(s.acts[k & 1], s.sf);
  for (auto _ : st) resampled += loc.step(s.acts[k++ & 1], s.sf).resampled;
  checkOnCourse(st, s, loc.particles().lastStats().mean);
  // the share of timed steps that resampled (ESS / N < BETA)
  st.counters["resampled"] = double(resampled) / double(st.iterations());
  st.SetComplexityN(st.range(0));
  st.SetItemsProcessed(st.iterations() * st.range(0));
}

/** The first step of a global start: N particles uniform over the Experiment 3 map (not
 *  timed), then one step on 2 threads with KLD-sampling (exp3_global.ini's [KLD_options]:
 *  down to 2000), which resamples the spread cloud to its KLD count. Counters: the count
 *  after the step, and the time of the modes' search over it (CHapticPF::hypotheses, which
 *  haptic-localize runs on a cloud that wide). */
void kldGlobalStep(benchmark::State& st)
{
  const auto& s = scene(true);
  const std::size_t n = std::size_t(st.range(0));
  mrpt::config::CConfigFile ini(std::string(HMCL_SOURCE_DIR) + "/config_ini/exp3_global.ini");
  hmcl::pf::TLocalizerOptions o;
  o.loadFromConfigFile(ini);
  hmcl::pf::CHapticPF pf;
  pf.map = s.map.get();
  pf.motion = o.motion;
  pf.kld = o.kld;
  pf.threads = 2;
  pf.lineageLag = uint32_t(o.estimate.lineage_lag);
  pf.seed(1);
  mrpt::bayes::CParticleFilter filter;
  filter.m_options = pfOptions(n);
  double after = 0, modes = 0;
  int k = 0;
  using clock = std::chrono::steady_clock;
  for (auto _ : st)
  {
    // timed by hand: the step alone (Pause/ResumeTiming around a set-up this large cost
    // milliseconds of their own)
    pf.resetUniform(n, &s.sf, o.init.covTangent());
    const auto a = clock::now();
    filter.executeOn(pf, &s.acts[k++ & 1], &s.sf);
    const auto b = clock::now();
    st.SetIterationTime(std::chrono::duration<double>(b - a).count());
    after += double(pf.size());
    benchmark::DoNotOptimize(pf.hypotheses());
    modes += std::chrono::duration<double>(clock::now() - b).count();
  }
  st.counters["particles_after"] = after / double(st.iterations());
  st.counters["modes_ms"] = 1e3 * modes / double(st.iterations());
  st.SetItemsProcessed(st.iterations() * st.range(0));
}

/** The modes' search (CHapticPF::hypotheses) over the cloud of `oursStep` after its warm-up
 *  steps (the default initial spread, 0.2 m and 2 degrees: wide enough that haptic-localize
 *  runs the search every step), on `threads` threads. */
void modesSearch(benchmark::State& st, int threads)
{
  const auto& s = scene(true);
  hmcl::pf::TLocalizerOptions o;
  o.pf = pfOptions(std::size_t(st.range(0)));
  o.threads = threads;
  hmcl::pf::CHapticLocalizer loc(o, s.map, 1);
  loc.initialize(s.x0);
  for (int k = 0; k < kWarmUp; ++k) loc.step(s.acts[k & 1], s.sf);
  std::size_t modes = 0;
  for (auto _ : st) modes += loc.particles().hypotheses().size();
  st.counters["modes"] = double(modes) / double(st.iterations());
  st.SetItemsProcessed(st.iterations() * st.range(0));
}

/** A job with nothing shared, timed on `threads` threads: 256 blocks of 16k normals, each
 *  thread drawing its share into its own 64 KB buffer (compute only, in L2). Its 1- over
 *  2-thread time says how much of a second core the machine is giving at that moment. */
double parallelJob(int threads, std::vector<hmcl::kernels::AlignedVector<float>>& bufs)
{
  constexpr int kBlocks = 256;
  const auto a = std::chrono::steady_clock::now();
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int b = 0; b < kBlocks; ++b)
  {
    auto& buf = bufs[std::size_t(omp_get_thread_num())];
    hmcl::kernels::drawNormals(uint64_t(b), buf.size(), buf.data());
    benchmark::DoNotOptimize(buf.data());
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

/** Two localizers of the same scene and seed, one on 1 thread and one on 2, stepped in
 *  turn, 8 steps each (the order alternating): the machine's slow and fast phases, which
 *  last seconds, then weigh on both alike, and `speedup` (sum of 1-thread step times over
 *  sum of 2-thread ones) compares them over the same seconds. Each turn's first step finds
 *  the other localizer's particles in the caches (and, on 2 threads, the second thread
 *  asleep): a cost the other steps of a turn do not pay. Each turn also times a job with
 *  nothing shared on 1 and 2 threads (`machine_speedup`): when the host gives the second
 *  vCPU less time, it drops with ours. */
void threadsStep(benchmark::State& st, bool withClass)
{
  const auto& s = scene(withClass);
  hmcl::pf::TLocalizerOptions o;
  o.pf = pfOptions(std::size_t(st.range(0)));
  o.threads = 1;
  hmcl::pf::CHapticLocalizer one(o, s.map, 1);
  o.threads = 2;
  hmcl::pf::CHapticLocalizer two(o, s.map, 1);
  one.initialize(s.x0);
  two.initialize(s.x0);
  int k = 0;
  for (; k < kWarmUp; ++k) one.step(s.acts[k & 1], s.sf), two.step(s.acts[k & 1], s.sf);
  using clock = std::chrono::steady_clock;
  double t1 = 0, t2 = 0;
  constexpr int kTurn = 8;  // steps per turn
  const auto turn = [&](hmcl::pf::CHapticLocalizer& loc, int k0, double& acc)
  {
    const auto a = clock::now();
    for (int j = 0; j < kTurn; ++j) loc.step(s.acts[(k0 + j) & 1], s.sf);
    acc += std::chrono::duration<double>(clock::now() - a).count();
  };
  int turns = 0;
  double j1 = 0, j2 = 0;  // the shared-nothing job on 1 and 2 threads, in the same turns
  std::vector<hmcl::kernels::AlignedVector<float>> bufs(2,
                                                        hmcl::kernels::AlignedVector<float>(16384));
  for (auto _ : st)
  {
    if (turns++ & 1)
      turn(one, k, t1), turn(two, k, t2), j1 += parallelJob(1, bufs), j2 += parallelJob(2, bufs);
    else
      turn(two, k, t2), turn(one, k, t1), j2 += parallelJob(2, bufs), j1 += parallelJob(1, bufs);
    k += kTurn;
  }
  checkOnCourse(st, s, one.particles().lastStats().mean);
  checkOnCourse(st, s, two.particles().lastStats().mean);
  const double n = double(st.iterations()) * kTurn;  // steps of each localizer
  st.counters["ms_1thread"] = 1e3 * t1 / n;
  st.counters["ms_2threads"] = 1e3 * t2 / n;
  st.counters["speedup"] = t1 / t2;
  st.counters["machine_speedup"] = j1 / j2;  // what a job with nothing shared got
}

void stockStep(benchmark::State& st, bool withClass)
{
  const auto& s = scene(withClass);
  mrpt::random::getRandomGenerator().randomize(1);
  mrpt::slam::CMonteCarloLocalization3D pdf;
  pdf.options.metricMap = s.map;
  const auto p = s.x0.asTPose();
  pdf.resetUniform(
      mrpt::math::TPose3D(p.x - 0.2, p.y - 0.2, p.z - 0.02, p.yaw - 0.03, p.pitch, p.roll),
      mrpt::math::TPose3D(p.x + 0.2, p.y + 0.2, p.z + 0.02, p.yaw + 0.03, p.pitch, p.roll),
      int(st.range(0)));
  mrpt::bayes::CParticleFilter pf;
  pf.m_options = pfOptions(std::size_t(st.range(0)));
  int k = 0;
  for (; k < kWarmUp; ++k) pf.executeOn(pdf, &s.acts[k & 1], &s.sf);
  for (auto _ : st) pf.executeOn(pdf, &s.acts[k++ & 1], &s.sf);
  checkOnCourse(st, s, pdf.getMeanVal());
  st.SetComplexityN(st.range(0));
  st.SetItemsProcessed(st.iterations() * st.range(0));
}

}  // namespace

using VM = hmcl::pf::TMotionModelOptions::VerticalModel;
#define HMCL_PF_BENCH(name, ...)      \
  BENCHMARK_CAPTURE(__VA_ARGS__)      \
      ->Name("pf_step/" name)         \
      ->RangeMultiplier(10)           \
      ->Range(1000, 1000000)          \
      ->Unit(benchmark::kMillisecond) \
      ->Complexity(benchmark::oN)

HMCL_PF_BENCH("HLG/ours", oursStep, HLG_ours, false, VM::Marginalized, 1);
HMCL_PF_BENCH("HLG/ours_sampled", oursStep, HLG_ours_sampled, false, VM::Sampled, 1);
HMCL_PF_BENCH("HLG/ours_2threads", oursStep, HLG_ours_2threads, false, VM::Marginalized, 2);
HMCL_PF_BENCH("HLG/stock", stockStep, HLG_stock, false);
HMCL_PF_BENCH("HLGC/ours", oursStep, HLGC_ours, true, VM::Marginalized, 1);
HMCL_PF_BENCH("HLGC/ours_2threads", oursStep, HLGC_ours_2threads, true, VM::Marginalized, 2);
// every step resampled (BETA = 1: ESS / N < 1 unless all weights are equal)
HMCL_PF_BENCH("HLGC/ours_resample_always", oursStep, HLGC_ours_resample_always, true,
              VM::Marginalized, 1, 1.0);
HMCL_PF_BENCH("HLGC/stock", stockStep, HLGC_stock, true);
// a global start's first step, KLD-sampling on 2 threads (beside HLGC/ours_2threads)
BENCHMARK(kldGlobalStep)
    ->Name("pf_step/HLGC/ours_kld")
    ->RangeMultiplier(10)
    ->Range(10000, 1000000)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
// the modes' search alone, over the cloud of HLGC/ours
BENCHMARK_CAPTURE(modesSearch, one, 1)
    ->Name("pf_modes/HLGC/1thread")
    ->RangeMultiplier(10)
    ->Range(10000, 1000000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(modesSearch, two, 2)
    ->Name("pf_modes/HLGC/2threads")
    ->RangeMultiplier(10)
    ->Range(10000, 1000000)
    ->Unit(benchmark::kMillisecond);
// 1 against 2 threads, stepped in turn (100k particles: the case)
BENCHMARK_CAPTURE(threadsStep, HLG_threads, false)
    ->Name("pf_step/HLG/ours_1v2threads")
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(threadsStep, HLGC_threads, true)
    ->Name("pf_step/HLGC/ours_1v2threads")
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond);
