// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace hmcl::terrain
{
/** Widths of the terrain classifier network (paper Sec. 5.3, Fig. 11). */
struct TNetConfig
{
  int in_channels = 6;         ///< C, from the data
  int num_classes = 8;         ///< from the data
  int conv1 = 32, conv2 = 64;  ///< channels of the two residual conv layers
  int gru_hidden = 48;         ///< per direction, two bidirectional layers
  int fc = 64;                 ///< hidden fully connected width
  double dropout = 0.3;
  /** Batch-norm momentum in PyTorch's convention (new = (1-m) old + m batch). The paper's
   *  0.6 is Keras' convention (new = m old + (1-m) batch): 1 - 0.6 = 0.4 here. */
  double bn_momentum = 0.4;
  double bn_eps = 1e-3;  ///< Keras' default

  /** "paper" (about 1.37 M parameters) or "small" (fast on a CPU); throws otherwise. */
  static TNetConfig preset(const std::string& name, int inChannels, int numClasses);
};

/** The masked conv + bidirectional GRU + FC classifier, on libtorch (kept out of this
 *  header). Inputs are variable-length L x C signals; padding never reaches the output. */
class TerrainNet
{
 public:
  explicit TerrainNet(const TNetConfig& cfg, uint64_t seed = 1);
  ~TerrainNet();
  TerrainNet(TerrainNet&&) noexcept;
  TerrainNet& operator=(TerrainNet&&) noexcept;

  const TNetConfig& config() const;
  std::size_t parameterCount() const;
  void train(bool on);

  /** Class probabilities for a batch of signals (each L_i x C, row-major). */
  std::vector<std::vector<float>> predict(const std::vector<std::vector<float>>& signals,
                                          const std::vector<std::size_t>& lengths);

  void save(const std::string& file) const;
  /** Loads weights saved by save() from a network built with the same config. */
  void load(const std::string& file);

  struct Impl;
  Impl& impl();

 private:
  std::unique_ptr<Impl> m;
};
}  // namespace hmcl::terrain
