// SPDX-License-Identifier: BSD-3-Clause
#include <stdexcept>

#include "TerrainNet_impl.h"

namespace hmcl::terrain
{
TNetConfig TNetConfig::preset(const std::string& name, int inChannels, int numClasses)
{
  TNetConfig c;
  c.in_channels = inChannels;
  c.num_classes = numClasses;
  if (name == "small")
  {
    c.conv1 = 32, c.conv2 = 64, c.gru_hidden = 48, c.fc = 64;
  }
  else if (name == "paper")
  {
    c.conv1 = 96, c.conv2 = 256, c.gru_hidden = 192, c.fc = 192;
  }
  else
    throw std::runtime_error("unknown network preset '" + name + "' (use paper or small)");
  return c;
}

// --- masked batch norm -----------------------------------------------------------------
MaskedBatchNormImpl::MaskedBatchNormImpl(int64_t ch, double m, double e) : momentum(m), eps(e)
{
  weight = register_parameter("weight", torch::ones({ch}));
  bias = register_parameter("bias", torch::zeros({ch}));
  running_mean = register_buffer("running_mean", torch::zeros({ch}));
  running_var = register_buffer("running_var", torch::ones({ch}));
}

torch::Tensor MaskedBatchNormImpl::forward(const torch::Tensor& x, const torch::Tensor& mask)
{
  torch::Tensor mean, var;
  if (is_training())
  {
    const auto n = mask.sum().clamp_min(1.0);
    mean = (x * mask).sum(at::IntArrayRef{0, 2}) / n;
    var = (((x - mean.view({1, -1, 1})) * mask).pow(2)).sum(at::IntArrayRef{0, 2}) / n;
    torch::NoGradGuard ng;
    running_mean.mul_(1 - momentum).add_(momentum * mean.detach());
    running_var.mul_(1 - momentum).add_(momentum * var.detach());
  }
  else
  {
    mean = running_mean;
    var = running_var;
  }
  const auto y = (x - mean.view({1, -1, 1})) / torch::sqrt(var.view({1, -1, 1}) + eps);
  return (y * weight.view({1, -1, 1}) + bias.view({1, -1, 1})) * mask;
}

// --- residual layer ----------------------------------------------------------------------
ResLayerImpl::ResLayerImpl(int64_t in, int64_t out, const TNetConfig& c)
{
  conv1 = register_module(
      "conv1", torch::nn::Conv1d(torch::nn::Conv1dOptions(in, out, 5).stride(2).padding(2)));
  proj = register_module("proj", torch::nn::Conv1d(torch::nn::Conv1dOptions(in, out, 1).stride(2)));
  bn1 = register_module("bn1", MaskedBatchNorm(out, c.bn_momentum, c.bn_eps));
  drop = register_module("drop", torch::nn::Dropout(c.dropout));
}

torch::Tensor ResLayerImpl::forward(torch::Tensor x, torch::Tensor& mask)
{
  x = x * mask;  // padded samples are zero before any convolution
  // new mask: a stride-2 output is valid when its centre input sample is valid
  auto m2 = mask.index({torch::indexing::Slice(), torch::indexing::Slice(),
                        torch::indexing::Slice(torch::indexing::None, torch::indexing::None, 2)});
  // conv block (batch norm, dropout, ELU) plus the 1x1 stride-2 residual path
  auto y = torch::elu(drop(bn1(conv1(x), m2)));
  mask = m2;
  return (y + proj(x)) * m2;
}

// --- the network -----------------------------------------------------------------------
NetImpl::NetImpl(const TNetConfig& c) : cfg(c)
{
  res1 = register_module("res1", ResLayer(c.in_channels, c.conv1, c));
  res2 = register_module("res2", ResLayer(c.conv1, c.conv2, c));
  auto gru = [&](int64_t in)
  { return torch::nn::GRU(torch::nn::GRUOptions(in, c.gru_hidden).batch_first(true)); };
  f1 = register_module("f1", gru(c.conv2));
  b1 = register_module("b1", gru(c.conv2));
  f2 = register_module("f2", gru(2 * c.gru_hidden));
  b2 = register_module("b2", gru(2 * c.gru_hidden));
  gdrop = register_module("gdrop", torch::nn::Dropout(c.dropout));
  fc1 = register_module("fc1", torch::nn::Linear(c.gru_hidden, c.fc));
  fbn = register_module(
      "fbn", torch::nn::BatchNorm1d(
                 torch::nn::BatchNorm1dOptions(c.fc).momentum(c.bn_momentum).eps(c.bn_eps)));
  fdrop = register_module("fdrop", torch::nn::Dropout(c.dropout));
  fc2 = register_module("fc2", torch::nn::Linear(c.fc, c.num_classes));
}

torch::Tensor reverseWithinLength(const torch::Tensor& x, const torch::Tensor& lengths)
{
  const auto L = x.size(1);
  auto t = torch::arange(L, torch::kLong).unsqueeze(0);  // [1, L]
  auto len = lengths.unsqueeze(1);                       // [B, 1]
  auto idx = torch::where(t < len, len - 1 - t, t);      // reversed inside, kept after
  return x.gather(1, idx.unsqueeze(2).expand({x.size(0), L, x.size(2)}));
}

torch::Tensor NetImpl::forward(const torch::Tensor& xin, const torch::Tensor& lengths)
{
  const auto B = xin.size(0), L = xin.size(1);
  auto mask = (torch::arange(L, torch::kLong).unsqueeze(0) < lengths.unsqueeze(1))
                  .to(torch::kFloat)
                  .unsqueeze(1);  // [B, 1, L]
  auto x = xin.transpose(1, 2);   // [B, C, L]
  x = res1(x, mask);
  x = res2(x, mask);
  // lengths after two stride-2 layers: ceil(ceil(l / 2) / 2)
  const auto len = torch::floor_divide(torch::floor_divide(lengths + 1, 2) + 1, 2);
  auto seq = x.transpose(1, 2).contiguous();  // [B, L', H]
  auto bidir = [&](torch::nn::GRU& f, torch::nn::GRU& b, const torch::Tensor& in)
  {
    auto of = std::get<0>(f->forward(in));
    auto ob = reverseWithinLength(std::get<0>(b->forward(reverseWithinLength(in, len))), len);
    return std::make_pair(of, ob);
  };
  auto [o1f, o1b] = bidir(f1, b1, seq);
  auto h1 = gdrop(torch::cat({o1f, o1b}, 2));
  auto [o2f, o2b] = bidir(f2, b2, h1);
  // final states at each sequence's true length: forward at len-1, backward at 0
  auto last = (len - 1).clamp_min(0).view({B, 1, 1}).expand({B, 1, o2f.size(2)});
  auto hf = o2f.gather(1, last).squeeze(1);
  auto hb = o2b.index({torch::indexing::Slice(), 0});
  auto h = gdrop(0.5 * (hf + hb));
  auto z = fdrop(torch::elu(fbn(fc1(h))));
  return fc2(z);
}

// --- TerrainNet facade -------------------------------------------------------------------
TerrainNet::TerrainNet(const TNetConfig& cfg, uint64_t seed) : m(std::make_unique<Impl>())
{
  torch::manual_seed(seed);
  m->cfg = cfg;
  m->net = Net(cfg);
  m->net->eval();
}
TerrainNet::~TerrainNet() = default;
TerrainNet::TerrainNet(TerrainNet&&) noexcept = default;
TerrainNet& TerrainNet::operator=(TerrainNet&&) noexcept = default;
const TNetConfig& TerrainNet::config() const
{
  return m->cfg;
}
TerrainNet::Impl& TerrainNet::impl()
{
  return *m;
}

std::size_t TerrainNet::parameterCount() const
{
  std::size_t n = 0;
  for (const auto& p : m->net->parameters())
    if (p.requires_grad()) n += std::size_t(p.numel());
  return n;
}

void TerrainNet::train(bool on)
{
  m->net->train(on);
}

std::pair<torch::Tensor, torch::Tensor> TerrainNet::Impl::batch(
    const std::vector<std::vector<float>>& s, const std::vector<std::size_t>& lengths) const
{
  if (s.size() != lengths.size() || s.empty())
    throw std::invalid_argument("TerrainNet: signals and lengths must match and be non-empty");
  const int64_t C = cfg.in_channels;
  std::size_t Lmax = 1;
  for (std::size_t i = 0; i < s.size(); ++i)
  {
    if (lengths[i] == 0 || s[i].size() != lengths[i] * std::size_t(C))
      throw std::invalid_argument("TerrainNet: signal " + std::to_string(i) +
                                  " is not L x C with L >= 1");
    Lmax = std::max(Lmax, lengths[i]);
  }
  auto x = torch::zeros({int64_t(s.size()), int64_t(Lmax), C});
  auto len = torch::empty({int64_t(s.size())}, torch::kLong);
  for (std::size_t i = 0; i < s.size(); ++i)
  {
    x[int64_t(i)]
        .narrow(0, 0, int64_t(lengths[i]))
        .copy_(torch::from_blob(const_cast<float*>(s[i].data()), {int64_t(lengths[i]), C}));
    len[int64_t(i)] = int64_t(lengths[i]);
  }
  return {x, len};
}

std::vector<std::vector<float>> TerrainNet::predict(const std::vector<std::vector<float>>& s,
                                                    const std::vector<std::size_t>& lengths)
{
  torch::NoGradGuard ng;
  auto [x, len] = m->batch(s, lengths);
  const auto p = torch::softmax(m->net->forward(x, len), 1).contiguous();
  std::vector<std::vector<float>> out(s.size());
  for (std::size_t i = 0; i < s.size(); ++i)
  {
    const float* r = p[int64_t(i)].data_ptr<float>();
    out[i].assign(r, r + m->cfg.num_classes);
  }
  return out;
}

void TerrainNet::save(const std::string& file) const
{
  torch::serialize::OutputArchive a;
  m->net->save(a);
  a.save_to(file);
}

void TerrainNet::load(const std::string& file)
{
  torch::serialize::InputArchive a;
  try
  {
    a.load_from(file);
    m->net->load(a);
  }
  catch (const std::exception& e)
  {
    throw std::runtime_error("TerrainNet: cannot load '" + file +
                             "': " + std::string(e.what()).substr(0, 300));
  }
}
}  // namespace hmcl::terrain
