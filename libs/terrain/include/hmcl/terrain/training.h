// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/terrain/TerrainNet.h>
#include <hmcl/terrain/dataset.h>
#include <mrpt/config/CConfigFileBase.h>

#include <iosfwd>
#include <string>
#include <vector>

namespace hmcl::terrain
{
/** [Network] and [Training] of config_ini/terrain_*.ini (paper Sec. 5.3.1). */
struct TTrainOptions
{
  std::string preset = "small";
  double lr = 5e-4;            ///< AdamW learning rate ...
  double lr_decay = 0.99;      ///< ... times this every epoch (exponential decay)
  double weight_decay = 1e-4;  ///< AdamW weight decay, cosine-decayed over max_epochs
  int batch_size = 256;
  int min_epochs = 1000;  ///< paper: at least 1000 epochs ...
  int patience = 100;     ///< ... then stop after this many without improvement
  int max_epochs = 2000;  ///< hard cap
  int folds = 5;          ///< k-fold cross-validation by group (1 = one 80:20 split)
  int threads = 2;        ///< libtorch intra-op threads (per process)
  /** Folds trained at once, each in its own terrain-train process with threads / jobs
   *  threads (small batches use one core better than two; processes keep every fold's
   *  random stream its own, so the result does not depend on jobs). */
  int jobs = 1;
  uint32_t seed = 1;

  void loadFromConfigFile(const mrpt::config::CConfigFileBase& c);
  void dumpToTextStream(std::ostream& o) const;
};

struct TFoldResult
{
  /** Accuracy on the fold's test samples of the checkpoint kept: the epoch best on an
   *  inner validation split of the other folds (early stopping looks at that split only)... */
  double accuracy = 0;
  /** ... and of the last epoch trained. */
  double last_accuracy = 0;
  /** The checkpoint's accuracy on the inner validation split. */
  double val_accuracy = 0;
  double baseline_accuracy = 0;
  int best_epoch = 0, epochs = 0;
  double seconds = 0;
};

struct TTrainResult
{
  std::vector<TFoldResult> folds;
  double accuracy_mean = 0, accuracy_std = 0, baseline_accuracy_mean = 0, baseline_accuracy_std = 0;
  double last_accuracy_mean = 0, last_accuracy_std = 0;
  std::vector<std::vector<int>> confusion;  ///< [true][predicted], summed over folds
  std::size_t parameters = 0;
};

/** Cross-validates the network and the OpenCV baseline on the same folds, writes
 *  OUT/model.pt (+ model.pt.ini: preset, channels, classes, normalization), OUT/metrics.json,
 *  OUT/confusion.txt and OUT/confusion.png, with a progress line per epoch on `log`. */
TTrainResult train_and_evaluate(const Dataset& ds, const TTrainOptions& o,
                                const std::string& outDir, std::ostream& log);

/** Number of folds the options give (1 for an 80:20 split). */
int numFolds(const TTrainOptions& o);
/** Trains fold k (0-based) and evaluates it and the baseline; writes OUT/fold<k>.pt and
 *  OUT/fold<k>.result (an ini that finish_training reads). */
TFoldResult train_fold(const Dataset& ds, const TTrainOptions& o, int k, const std::string& outDir,
                       std::ostream& log);
/** Reads every OUT/fold<k>.result and writes model.pt (best fold), model.pt.ini,
 *  metrics.json, confusion.txt and confusion.png. Throws naming a missing/corrupt file. */
TTrainResult finish_training(const Dataset& ds, const TTrainOptions& o, const std::string& outDir,
                             std::ostream& log);
}  // namespace hmcl::terrain
