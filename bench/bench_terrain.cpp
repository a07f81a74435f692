// SPDX-License-Identifier: BSD-3-Clause
// Terrain classifier: inference latency of one L = 400, 6-channel signal on one thread for
// both presets, and one training step (batch 256, L = 350) of the small preset.
//   build/bin/hmcl-bench --benchmark_filter=terrain
#include <benchmark/benchmark.h>
#include <hmcl/terrain/TerrainNet.h>
#include <mrpt/random/RandomGenerators.h>

#include "../libs/terrain/src/TerrainNet_impl.h"

namespace
{
std::vector<float> noise(std::size_t n, uint32_t seed)
{
  mrpt::random::CRandomGenerator g(seed);
  std::vector<float> v(n);
  for (auto& x : v) x = float(g.drawGaussian1D_normalized());
  return v;
}

void terrain_infer(benchmark::State& st, const char* preset)
{
  torch::set_num_threads(1);
  hmcl::terrain::TerrainNet net(hmcl::terrain::TNetConfig::preset(preset, 6, 8));
  const auto s = noise(400 * 6, 1);
  for (auto _ : st) benchmark::DoNotOptimize(net.predict({s}, {400}));
}

void terrain_train_step_small(benchmark::State& st)
{
  torch::set_num_threads(int(st.range(0)));
  hmcl::terrain::TerrainNet net(hmcl::terrain::TNetConfig::preset("small", 6, 8));
  auto& impl = net.impl();
  impl.net->train();
  torch::optim::AdamW opt(impl.net->parameters(), torch::optim::AdamWOptions(5e-4));
  auto x = torch::randn({256, 350, 6});
  auto len = torch::full({256}, 350, torch::kLong);
  auto y = torch::randint(0, 8, {256}, torch::kLong);
  for (auto _ : st)
  {
    opt.zero_grad();
    auto loss = torch::nn::functional::cross_entropy(impl.net->forward(x, len), y);
    loss.backward();
    opt.step();
  }
}
}  // namespace

BENCHMARK_CAPTURE(terrain_infer, small, "small")
    ->Name("terrain_infer/small")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(terrain_infer, paper, "paper")
    ->Name("terrain_infer/paper")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(terrain_train_step_small)
    ->Name("terrain_train_step/small/threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
