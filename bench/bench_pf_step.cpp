// SPDX-License-Identifier: BSD-3-Clause
// One haptic filter step (prediction + 4-foot update + resampling when due) against the
// particle count, through our CHapticPF and through MRPT's stock CMonteCarloLocalization3D
// with the same map, observation and action, in one binary and one run.
//   build/bin/hmcl-bench --benchmark_filter=pf_step
#include <benchmark/benchmark.h>
#include <hmcl/maps/load_maps.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/pf/CHapticLocalizer.h>
#include <mrpt/config/CConfigFile.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/slam/CMonteCarloLocalization3D.h>

#include <memory>

namespace
{
struct Scene
{
  mrpt::maps::CMultiMetricMap::Ptr map;
  mrpt::obs::CActionCollection acts;
  mrpt::obs::CSensoryFrame sf;
  mrpt::poses::CPose3D x0{0.5, 0.0, 0.56, 0, -12 * M_PI / 180, 0};  // on the 12 deg ramp

  Scene()
  {
    mrpt::config::CConfigFile ini(std::string(HMCL_SOURCE_DIR) + "/config_ini/exp1_hlg.ini");
    map = hmcl::maps::load_maps(ini);
    mrpt::obs::CActionRobotMovement3D mv;
    mv.poseChange.mean = mrpt::poses::CPose3D(0.065, 0, 0, 0, 0, 0);
    mv.poseChange.cov.setZero();
    mv.poseChange.cov(0, 0) = mv.poseChange.cov(1, 1) = std::pow(0.0063, 2);
    mv.poseChange.cov(2, 2) = std::pow(0.002, 2);
    mv.poseChange.cov(3, 3) = std::pow(0.15 * M_PI / 180, 2);
    mv.poseChange.cov(4, 4) = mv.poseChange.cov(5, 5) = std::pow(0.05 * M_PI / 180, 2);
    acts.insert(mv);
    auto fc = hmcl::obs::CObservationFootContacts::Create();
    const double sx[4] = {1, 1, -1, -1}, sy[4] = {1, -1, 1, -1};
    for (int f = 0; f < 4; ++f)
    {
      // feet on the ramp below a base 0.45 m above it
      const double lx = 0.34 * sx[f], ly = 0.25 * sy[f];
      fc->feet[f].position = {float(lx), float(ly), -0.45f};
      fc->feet[f].contact = true;
    }
    sf.insert(fc);
  }
};

const Scene& scene()
{
  static const Scene s;
  return s;
}

mrpt::bayes::CParticleFilter::TParticleFilterOptions pfOptions(std::size_t n)
{
  mrpt::bayes::CParticleFilter::TParticleFilterOptions o;
  o.sampleSize = int(n);
  o.BETA = 0.5;
  o.resamplingMethod = mrpt::bayes::CParticleFilter::prSystematic;
  return o;
}

void oursStep(benchmark::State& st, hmcl::pf::TMotionModelOptions::VerticalModel vm)
{
  const auto& s = scene();
  hmcl::pf::TLocalizerOptions o;
  o.pf = pfOptions(std::size_t(st.range(0)));
  o.motion.vertical = vm;
  hmcl::pf::CHapticLocalizer loc(o, s.map, 1);
  loc.initialize(s.x0);
  for (auto _ : st) benchmark::DoNotOptimize(loc.step(s.acts, s.sf));
  st.SetComplexityN(st.range(0));
  st.SetItemsProcessed(st.iterations() * st.range(0));
}

void pf_step_HLG_ours(benchmark::State& st)
{
  oursStep(st, hmcl::pf::TMotionModelOptions::VerticalModel::Marginalized);
}
void pf_step_HLG_ours_sampled(benchmark::State& st)
{
  oursStep(st, hmcl::pf::TMotionModelOptions::VerticalModel::Sampled);
}

void pf_step_HLG_stock(benchmark::State& st)
{
  const auto& s = scene();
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
  for (auto _ : st) pf.executeOn(pdf, &s.acts, &s.sf);
  st.SetComplexityN(st.range(0));
  st.SetItemsProcessed(st.iterations() * st.range(0));
}
}  // namespace

BENCHMARK(pf_step_HLG_ours)
    ->Name("pf_step/HLG/ours")
    ->RangeMultiplier(10)
    ->Range(1000, 100000)
    ->Unit(benchmark::kMillisecond)
    ->Complexity(benchmark::oN);
BENCHMARK(pf_step_HLG_ours_sampled)
    ->Name("pf_step/HLG/ours_sampled")
    ->RangeMultiplier(10)
    ->Range(1000, 100000)
    ->Unit(benchmark::kMillisecond)
    ->Complexity(benchmark::oN);
BENCHMARK(pf_step_HLG_stock)
    ->Name("pf_step/HLG/stock")
    ->RangeMultiplier(10)
    ->Range(1000, 100000)
    ->Unit(benchmark::kMillisecond)
    ->Complexity(benchmark::oN);
