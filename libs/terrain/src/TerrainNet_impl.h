// SPDX-License-Identifier: BSD-3-Clause
// Internal: the libtorch modules behind TerrainNet (only the terrain sources include torch).
#pragma once

#include <hmcl/terrain/TerrainNet.h>
#include <torch/torch.h>

namespace hmcl::terrain
{
/** Batch norm over the valid positions of [B, C, L] (statistics from mask == 1 only). */
struct MaskedBatchNormImpl : torch::nn::Module
{
  MaskedBatchNormImpl(int64_t channels, double momentum, double eps);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& mask);  // mask [B, 1, L]
  torch::Tensor weight, bias, running_mean, running_var;
  double momentum, eps;
};
TORCH_MODULE(MaskedBatchNorm);

/** Residual layer: a conv block (conv k5 s2, masked batch norm, dropout, ELU) plus a 1x1
 *  stride-2 convolution as the residual path; masked. Halves the length. */
struct ResLayerImpl : torch::nn::Module
{
  ResLayerImpl(int64_t in, int64_t out, const TNetConfig& cfg);
  torch::Tensor forward(torch::Tensor x, torch::Tensor& mask);  // updates mask to the new length
  torch::nn::Conv1d conv1{nullptr}, proj{nullptr};
  MaskedBatchNorm bn1{nullptr};
  torch::nn::Dropout drop{nullptr};
};
TORCH_MODULE(ResLayer);

struct NetImpl : torch::nn::Module
{
  explicit NetImpl(const TNetConfig& cfg);
  /** x [B, L, C], lengths [B] (int64) -> logits [B, classes]. */
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& lengths);
  TNetConfig cfg;
  ResLayer res1{nullptr}, res2{nullptr};
  // two bidirectional layers as one-direction GRUs (doc: the packed bidirectional GRU's
  // backward pass is unusably slow on CPU in libtorch 1.13)
  torch::nn::GRU f1{nullptr}, b1{nullptr}, f2{nullptr}, b2{nullptr};
  torch::nn::Dropout gdrop{nullptr}, fdrop{nullptr};
  torch::nn::Linear fc1{nullptr}, fc2{nullptr};
  torch::nn::BatchNorm1d fbn{nullptr};
};
TORCH_MODULE(Net);

struct TerrainNet::Impl
{
  TNetConfig cfg;
  Net net{nullptr};
  /** Pads signals into [B, Lmax, C] and lengths [B]. */
  std::pair<torch::Tensor, torch::Tensor> batch(const std::vector<std::vector<float>>& s,
                                                const std::vector<std::size_t>& lengths) const;
};

/** Reverses each sequence of x [B, L, H] within its own length (padding stays at the end). */
torch::Tensor reverseWithinLength(const torch::Tensor& x, const torch::Tensor& lengths);
}  // namespace hmcl::terrain
