// SPDX-License-Identifier: BSD-3-Clause
// N(0, 1) draws, as the filter needs 3 per particle and step: per-sample cost of the
// generators the dependencies offer, and of the filter's own (hmcl::kernels::drawNormals:
// Box-Muller over 16 interleaved OpenCV generators), filling one chunk's 3 x 1024 floats
// from a fresh stream (the filter seeds one per chunk and step).
//   build/bin/hmcl-bench --benchmark_filter=rng
#include <benchmark/benchmark.h>
#include <hmcl/kernels/kernels.h>
#include <mrpt/random/RandomGenerators.h>
#include <torch/torch.h>

#include <opencv2/core.hpp>
#include <vector>

namespace
{
constexpr int kN = 3 * 1024;

void rng_opencv_ziggurat(benchmark::State& st)
{
  std::vector<float> buf(kN);
  cv::RNG rng(1);
  for (auto _ : st)
  {
    cv::Mat z(1, kN, CV_32F, buf.data());
    rng.fill(z, cv::RNG::NORMAL, 0.0, 1.0);
    benchmark::DoNotOptimize(buf.data());
  }
  st.SetItemsProcessed(st.iterations() * kN);
}

void rng_ours_box_muller(benchmark::State& st)
{
  hmcl::kernels::AlignedVector<float> buf(kN);
  uint64_t seed = 1;
  for (auto _ : st)
  {
    hmcl::kernels::drawNormals(seed++, kN, buf.data());
    benchmark::DoNotOptimize(buf.data());
  }
  st.SetItemsProcessed(st.iterations() * kN);
}

void rng_torch_normal(benchmark::State& st)
{
  torch::set_num_threads(1);
  std::vector<float> buf(kN);
  auto gen = at::make_generator<at::CPUGeneratorImpl>(uint64_t(1));
  for (auto _ : st)
  {
    auto t = torch::from_blob(buf.data(), {kN}, torch::kFloat32);
    t.normal_(0.0, 1.0, gen);
    benchmark::DoNotOptimize(buf.data());
  }
  st.SetItemsProcessed(st.iterations() * kN);
}

void rng_mrpt_gaussian(benchmark::State& st)
{
  std::vector<float> buf(kN);
  mrpt::random::CRandomGenerator g(1);
  for (auto _ : st)
  {
    for (auto& v : buf) v = float(g.drawGaussian1D_normalized());
    benchmark::DoNotOptimize(buf.data());
  }
  st.SetItemsProcessed(st.iterations() * kN);
}
}  // namespace

BENCHMARK(rng_ours_box_muller)->Name("rng/ours_box_muller");
BENCHMARK(rng_opencv_ziggurat)->Name("rng/opencv_ziggurat");
BENCHMARK(rng_torch_normal)->Name("rng/torch_normal");
BENCHMARK(rng_mrpt_gaussian)->Name("rng/mrpt_gaussian");
