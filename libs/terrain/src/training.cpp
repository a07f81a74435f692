// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/common/progress.h>
#include <hmcl/terrain/training.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <numeric>
#include <opencv2/ml.hpp>
#include <random>
#include <set>

#include "TerrainNet_impl.h"

namespace hmcl::terrain
{
void TTrainOptions::loadFromConfigFile(const mrpt::config::CConfigFileBase& c)
{
  using hmcl::common::readDoubleInRange;
  hmcl::common::checkKnownKeys(c, "Network", {"preset"});
  preset = c.read_string("Network", "preset", preset);
  TNetConfig::preset(preset, 1, 2);  // validates the name
  hmcl::common::checkKnownKeys(c, "Training",
                               {"lr", "lr_decay", "weight_decay", "batch_size", "min_epochs",
                                "patience", "max_epochs", "folds", "threads", "jobs"});
  lr = readDoubleInRange(c, "Training", "lr", lr, 1e-8, 1);
  lr_decay = readDoubleInRange(c, "Training", "lr_decay", lr_decay, 0.5, 1);
  weight_decay = readDoubleInRange(c, "Training", "weight_decay", weight_decay, 0, 1);
  batch_size = int(readDoubleInRange(c, "Training", "batch_size", batch_size, 1, 1e5));
  min_epochs = int(readDoubleInRange(c, "Training", "min_epochs", min_epochs, 0, 1e6));
  patience = int(readDoubleInRange(c, "Training", "patience", patience, 1, 1e6));
  max_epochs = int(readDoubleInRange(c, "Training", "max_epochs", max_epochs, 1, 1e6));
  folds = int(readDoubleInRange(c, "Training", "folds", folds, 1, 100));
  threads = int(readDoubleInRange(c, "Training", "threads", threads, 1, 256));
  jobs = int(readDoubleInRange(c, "Training", "jobs", jobs, 1, 64));
}

void TTrainOptions::dumpToTextStream(std::ostream& o) const
{
  o << "[Network]\n  preset = " << preset << "\n[Training]\n  AdamW lr " << lr << " (x" << lr_decay
    << " per epoch), weight decay " << weight_decay << " (cosine), batch " << batch_size
    << "\n  epochs: at least " << min_epochs << ", patience " << patience << ", at most "
    << max_epochs << "\n  folds " << folds << ", threads " << threads << ", jobs " << jobs
    << ", seed " << seed << "\n";
}

namespace
{
/** Folds by group: groups shuffled (seeded) and dealt round-robin; without groups, samples. */
/** One 80:20 split of the samples `idx`, by group when they span at least 5 groups (else
 *  by sample): true for the 20 %. */
std::vector<bool> split20(const Dataset& ds, const std::vector<std::size_t>& idx, uint32_t seed)
{
  std::set<std::string> gs;
  for (auto i : idx) gs.insert(ds.samples[i].group);
  std::vector<std::string> g(gs.begin(), gs.end());
  std::mt19937 rng(seed);
  std::shuffle(g.begin(), g.end(), rng);
  std::map<std::string, bool> gf;
  const bool byGroup = g.size() >= 5;
  for (std::size_t i = 0; i < g.size(); ++i) gf[g[i]] = i % 5 == 0;
  std::vector<bool> out(idx.size());
  for (std::size_t j = 0; j < idx.size(); ++j)
    out[j] = byGroup ? gf[ds.samples[idx[j]].group] : j % 5 == 0;
  return out;
}

std::vector<int> assignFolds(const Dataset& ds, int k, uint32_t seed)
{
  std::vector<int> fold(ds.samples.size());
  if (k == 1)
  {
    // one 80:20 split
    std::vector<std::size_t> all(ds.samples.size());
    std::iota(all.begin(), all.end(), 0);
    const auto test = split20(ds, all, seed);
    for (std::size_t i = 0; i < fold.size(); ++i) fold[i] = test[i] ? 0 : 1;
    return fold;
  }
  std::set<std::string> gs;
  for (const auto& s : ds.samples) gs.insert(s.group);
  if (int(gs.size()) >= k)
  {
    std::vector<std::string> g(gs.begin(), gs.end());
    std::mt19937 rng(seed);
    std::shuffle(g.begin(), g.end(), rng);
    std::map<std::string, int> gf;
    for (std::size_t i = 0; i < g.size(); ++i) gf[g[i]] = int(i % std::size_t(k));
    for (std::size_t i = 0; i < ds.samples.size(); ++i) fold[i] = gf[ds.samples[i].group];
  }
  else
  {
    std::vector<std::size_t> idx(ds.samples.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::mt19937 rng(seed);
    std::shuffle(idx.begin(), idx.end(), rng);
    for (std::size_t i = 0; i < idx.size(); ++i) fold[idx[i]] = int(i % std::size_t(k));
  }
  return fold;
}

/** Summary features for the baseline: per channel mean, std, min, max, mean |diff|,
 *  position of the maximum; plus the length. */
std::vector<float> features(const Sample& s, std::size_t C)
{
  std::vector<float> f;
  for (std::size_t c = 0; c < C; ++c)
  {
    double m = 0, m2 = 0, lo = 1e30, hi = -1e30, d = 0;
    std::size_t argmax = 0;
    for (std::size_t t = 0; t < s.length; ++t)
    {
      const double v = s.data[t * C + c];
      m += v, m2 += v * v;
      if (v < lo) lo = v;
      if (v > hi) hi = v, argmax = t;
      if (t) d += std::abs(v - s.data[(t - 1) * C + c]);
    }
    const double n = double(s.length);
    m /= n;
    f.insert(f.end(), {float(m), float(std::sqrt(std::max(0.0, m2 / n - m * m))), float(lo),
                       float(hi), float(d / n), float(double(argmax) / n)});
  }
  f.push_back(float(s.length));
  return f;
}

double baselineAccuracy(const Dataset& ds, const std::vector<int>& fold, int k)
{
  const std::size_t C = ds.numChannels();
  cv::Mat X(int(ds.samples.size()), int(6 * C + 1), CV_32F), Y(int(ds.samples.size()), 1, CV_32S);
  for (std::size_t i = 0; i < ds.samples.size(); ++i)
  {
    const auto f = features(ds.samples[i], C);
    cv::Mat(1, int(f.size()), CV_32F, const_cast<float*>(f.data())).copyTo(X.row(int(i)));
    Y.at<int>(int(i)) = ds.samples[i].label;
  }
  cv::Mat trX, trY, vaX, vaY;
  for (std::size_t i = 0; i < ds.samples.size(); ++i)
  {
    if (fold[i] == k)
      vaX.push_back(X.row(int(i))), vaY.push_back(Y.row(int(i)));
    else
      trX.push_back(X.row(int(i))), trY.push_back(Y.row(int(i)));
  }
  cv::theRNG().state = 12345;
  auto rt = cv::ml::RTrees::create();
  rt->setMaxDepth(20);
  rt->setMinSampleCount(2);
  rt->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER, 200, 0));
  rt->train(cv::ml::TrainData::create(trX, cv::ml::ROW_SAMPLE, trY));
  cv::Mat pred;
  rt->predict(vaX, pred);
  int ok = 0;
  for (int i = 0; i < vaX.rows; ++i) ok += int(std::lround(pred.at<float>(i))) == vaY.at<int>(i);
  return vaX.rows ? double(ok) / vaX.rows : 0.0;
}

struct Batches
{
  std::vector<std::vector<std::size_t>> idx;
};

Batches makeBatches(const Dataset& ds, const std::vector<std::size_t>& items, int bs)
{
  auto sorted = items;  // bucketing: batches of similar length
  std::stable_sort(sorted.begin(), sorted.end(),
                   [&](std::size_t a, std::size_t b)
                   { return ds.samples[a].length < ds.samples[b].length; });
  Batches b;
  for (std::size_t i = 0; i < sorted.size(); i += std::size_t(bs))
    b.idx.emplace_back(sorted.begin() + long(i),
                       sorted.begin() + long(std::min(sorted.size(), i + std::size_t(bs))));
  return b;
}

std::pair<torch::Tensor, torch::Tensor> toTensors(const Dataset& ds,
                                                  const std::vector<std::size_t>& b,
                                                  const std::vector<float>& mean,
                                                  const std::vector<float>& stdv)
{
  const int64_t C = int64_t(ds.numChannels());
  std::size_t Lmax = 1;
  for (auto i : b) Lmax = std::max(Lmax, ds.samples[i].length);
  auto x = torch::zeros({int64_t(b.size()), int64_t(Lmax), C});
  auto len = torch::empty({int64_t(b.size())}, torch::kLong);
  auto acc = x.accessor<float, 3>();
  for (std::size_t j = 0; j < b.size(); ++j)
  {
    const auto& s = ds.samples[b[j]];
    for (std::size_t t = 0; t < s.length; ++t)
      for (int64_t c = 0; c < C; ++c)
        acc[int64_t(j)][int64_t(t)][c] =
            (s.data[t * std::size_t(C) + std::size_t(c)] - mean[c]) / stdv[c];
    len[int64_t(j)] = int64_t(s.length);
  }
  return {x, len};
}
}  // namespace

int numFolds(const TTrainOptions& o)
{
  return o.folds == 1 ? 1 : o.folds;  // with one split, fold 0 is validation
}

std::string foldResultFile(const std::string& outDir, int k)
{
  return outDir + "/fold" + std::to_string(k) + ".result";
}

TFoldResult train_fold(const Dataset& ds, const TTrainOptions& o, int k, const std::string& outDir,
                       std::ostream& log)
{
  torch::set_num_threads(o.threads);
  std::filesystem::create_directories(outDir);
  const std::size_t C = ds.numChannels(), K = ds.classes.size();
  const auto fold = assignFolds(ds, o.folds, o.seed);
  const int nFolds = numFolds(o);
  if (k < 0 || k >= nFolds)
    throw std::runtime_error("fold " + std::to_string(k) + " out of range (0.." +
                             std::to_string(nFolds - 1) + ")");
  const auto cfg = TNetConfig::preset(o.preset, int(C), int(K));
  std::vector<std::vector<int>> confusion(K, std::vector<int>(K, 0));
  {
    // the test fold (never looked at before the end), and an inner 80:20 split of the rest
    // into training and validation: early stopping and the checkpoint use the validation
    std::vector<std::size_t> rest, te, tr, va;
    for (std::size_t i = 0; i < ds.samples.size(); ++i) (fold[i] == k ? te : rest).push_back(i);
    const auto inner = split20(ds, rest, o.seed * 2654435761u + uint32_t(k) + 1u);
    for (std::size_t j = 0; j < rest.size(); ++j) (inner[j] ? va : tr).push_back(rest[j]);
    if (tr.empty() || va.empty() || te.empty())
      throw std::runtime_error("fold " + std::to_string(k) +
                               ": its test, validation or training part is empty");
    // per-channel normalization from the training samples
    std::vector<double> m(C, 0), m2(C, 0);
    double n = 0;
    for (auto i : tr)
      for (std::size_t t = 0; t < ds.samples[i].length; ++t, n += 1)
        for (std::size_t c = 0; c < C; ++c)
        {
          const double v = ds.samples[i].data[t * C + c];
          m[c] += v, m2[c] += v * v;
        }
    std::vector<float> mean(C), stdv(C);
    for (std::size_t c = 0; c < C; ++c)
    {
      mean[c] = float(m[c] / n);
      stdv[c] =
          float(std::max(1e-6, std::sqrt(std::max(0.0, m2[c] / n - (m[c] / n) * (m[c] / n)))));
    }
    TerrainNet net(cfg, o.seed + uint64_t(k));
    auto& impl = net.impl();
    torch::optim::AdamW opt(impl.net->parameters(),
                            torch::optim::AdamWOptions(o.lr).weight_decay(o.weight_decay));
    const auto trB = makeBatches(ds, tr, o.batch_size), vaB = makeBatches(ds, va, 512),
               teB = makeBatches(ds, te, 512);
    std::mt19937 rng(o.seed * 7919u + uint32_t(k));
    TFoldResult fr;
    const std::string foldFile = outDir + "/fold" + std::to_string(k) + ".pt";
    double best = -1;
    int sinceBest = 0;
    hmcl::common::ProgressLine prog("fold " + std::to_string(k + 1) + "/" + std::to_string(nFolds),
                                    std::size_t(o.max_epochs), log, 0.0);
    // accuracy of the network on some batches (and their confusion counts)
    auto evaluate = [&](const std::vector<std::vector<std::size_t>>& batches,
                        std::vector<std::vector<int>>* conf)
    {
      impl.net->eval();
      torch::NoGradGuard ng;
      std::size_t ok = 0, n = 0;
      for (const auto& b : batches)
      {
        auto [x, len] = toTensors(ds, b, mean, stdv);
        auto p = impl.net->forward(x, len).argmax(1);
        for (std::size_t j = 0; j < b.size(); ++j)
        {
          const auto pred = p[int64_t(j)].item<int64_t>();
          ok += std::size_t(pred == ds.samples[b[j]].label);
          if (conf) ++(*conf)[std::size_t(ds.samples[b[j]].label)][std::size_t(pred)];
        }
        n += b.size();
      }
      return double(ok) / double(std::max<std::size_t>(1, n));
    };
    const auto t0 = std::chrono::steady_clock::now();
    for (int e = 0; e < o.max_epochs; ++e)
    {
      auto& go = static_cast<torch::optim::AdamWOptions&>(opt.param_groups()[0].options());
      go.lr(o.lr * std::pow(o.lr_decay, e));
      go.weight_decay(o.weight_decay * 0.5 * (1 + std::cos(M_PI * e / o.max_epochs)));
      impl.net->train();
      auto order = trB.idx;
      std::shuffle(order.begin(), order.end(), rng);
      double lossSum = 0;
      std::size_t seen = 0, correct = 0;
      for (const auto& b : order)
      {
        if (b.size() < 2) continue;  // batch norm needs two samples
        auto [x, len] = toTensors(ds, b, mean, stdv);
        auto y = torch::empty({int64_t(b.size())}, torch::kLong);
        for (std::size_t j = 0; j < b.size(); ++j) y[int64_t(j)] = ds.samples[b[j]].label;
        opt.zero_grad();
        auto logits = impl.net->forward(x, len);
        auto loss = torch::nn::functional::cross_entropy(logits, y);
        loss.backward();
        opt.step();
        lossSum += loss.item<double>() * double(b.size());
        seen += b.size();
        correct += std::size_t(logits.argmax(1).eq(y).sum().item<int64_t>());
      }
      const double vAcc = evaluate(vaB.idx, nullptr);
      fr.epochs = e + 1;
      if (vAcc > best)
      {
        best = vAcc;
        fr.best_epoch = e + 1;
        sinceBest = 0;
        net.save(foldFile);  // checkpoint
      }
      else
        ++sinceBest;
      std::ostringstream ex;
      ex << std::fixed << std::setprecision(3) << "loss "
         << lossSum / double(std::max<std::size_t>(1, seen)) << ", train acc "
         << double(correct) / double(std::max<std::size_t>(1, seen)) << ", val acc " << vAcc
         << " (best " << best << ")";
      prog.update(std::size_t(e + 1), ex.str());
      if (e + 1 >= o.min_epochs && sinceBest >= o.patience) break;
    }
    prog.finish("best val acc " + std::to_string(best) + " at epoch " +
                std::to_string(fr.best_epoch));
    fr.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    fr.val_accuracy = best;
    // the test fold, seen once: the last epoch's network, then the checkpoint (and its
    // confusion matrix)
    fr.last_accuracy = evaluate(teB.idx, nullptr);
    net.load(foldFile);
    fr.accuracy = evaluate(teB.idx, &confusion);
    fr.baseline_accuracy = baselineAccuracy(ds, fold, k);
    log << "fold " << k + 1 << ": network " << std::fixed << std::setprecision(4) << fr.accuracy
        << " on its test fold (validation " << fr.val_accuracy << "), OpenCV random trees "
        << fr.baseline_accuracy << ", " << std::setprecision(1) << fr.seconds << " s\n";
    // the fold's result, read back by finish_training (also across processes)
    std::ofstream r(foldResultFile(outDir, k));
    r << std::setprecision(9) << "# terrain-train fold result\n[Fold]\naccuracy = " << fr.accuracy
      << "\nlast_accuracy = " << fr.last_accuracy << "\nval_accuracy = " << fr.val_accuracy
      << "\nbaseline_accuracy = " << fr.baseline_accuracy << "\nbest_epoch = " << fr.best_epoch
      << "\nepochs = " << fr.epochs << "\nseconds = " << fr.seconds
      << "\nparameters = " << net.parameterCount() << "\nmean =";
    for (float v : mean) r << " " << v;
    r << "\nstd =";
    for (float v : stdv) r << " " << v;
    r << "\nconfusion =";
    for (const auto& row : confusion)
      for (int v : row) r << " " << v;
    r << "\n";
    if (!r) throw std::runtime_error("cannot write '" + foldResultFile(outDir, k) + "'");
    return fr;
  }
}

TTrainResult finish_training(const Dataset& ds, const TTrainOptions& o, const std::string& outDir,
                             std::ostream& log)
{
  const std::size_t C = ds.numChannels(), K = ds.classes.size();
  const int nFolds = numFolds(o);
  TTrainResult res;
  res.confusion.assign(K, std::vector<int>(K, 0));
  double bestAcc = -1;
  std::string bestFile;
  std::vector<float> bestMean, bestStd;
  for (int k = 0; k < nFolds; ++k)
  {
    const std::string f = foldResultFile(outDir, k);
    if (!std::filesystem::exists(f))
      throw std::runtime_error("fold " + std::to_string(k) + " has no result: '" + f + "'");
    const hmcl::common::IniFile ini(f);
    auto nums = [&](const char* key, std::size_t n)
    {
      std::istringstream in(ini.read_string("Fold", key, ""));
      std::vector<double> v;
      for (double x; in >> x;) v.push_back(x);
      if (v.size() != n)
        throw std::runtime_error("file " + f + ", section [Fold]: key '" + key + "' needs " +
                                 std::to_string(n) + " numbers, has " + std::to_string(v.size()));
      return v;
    };
    TFoldResult fr;
    fr.accuracy = nums("accuracy", 1)[0];
    fr.baseline_accuracy = nums("baseline_accuracy", 1)[0];
    fr.last_accuracy = nums("last_accuracy", 1)[0];
    fr.val_accuracy = nums("val_accuracy", 1)[0];
    fr.best_epoch = int(nums("best_epoch", 1)[0]);
    fr.epochs = int(nums("epochs", 1)[0]);
    fr.seconds = nums("seconds", 1)[0];
    res.parameters = std::size_t(nums("parameters", 1)[0]);
    const auto conf = nums("confusion", K * K);
    for (std::size_t r = 0; r < K; ++r)
      for (std::size_t c = 0; c < K; ++c) res.confusion[r][c] += int(conf[r * K + c]);
    // the model to ship: the fold whose checkpoint did best on its validation part (its
    // test fold plays no part in the choice)
    if (fr.val_accuracy > bestAcc)
    {
      bestAcc = fr.val_accuracy;
      bestFile = outDir + "/fold" + std::to_string(k) + ".pt";
      const auto m = nums("mean", C), sd = nums("std", C);
      bestMean.assign(m.begin(), m.end());
      bestStd.assign(sd.begin(), sd.end());
    }
    res.folds.push_back(fr);
  }
  (void)log;
  auto meanStd = [](const std::vector<double>& v)
  {
    double m = 0, s = 0;
    for (double x : v) m += x;
    m /= double(v.size());
    for (double x : v) s += (x - m) * (x - m);
    return std::make_pair(m, v.size() > 1 ? std::sqrt(s / double(v.size() - 1)) : 0.0);
  };
  std::vector<double> a, b, l;
  for (const auto& f : res.folds)
    a.push_back(f.accuracy), b.push_back(f.baseline_accuracy), l.push_back(f.last_accuracy);
  std::tie(res.accuracy_mean, res.accuracy_std) = meanStd(a);
  std::tie(res.last_accuracy_mean, res.last_accuracy_std) = meanStd(l);
  std::tie(res.baseline_accuracy_mean, res.baseline_accuracy_std) = meanStd(b);

  // outputs
  std::filesystem::copy_file(bestFile, outDir + "/model.pt",
                             std::filesystem::copy_options::overwrite_existing);
  {
    // metadata TerrainClassifier reads beside the weights (an ini, MRPT's config format)
    std::ofstream j(outDir + "/model.pt.ini");
    j << "# terrain classifier written by terrain-train\n[Model]\npreset   = " << o.preset
      << "\nchannels =";
    for (const auto& c : ds.channels) j << " " << c;
    j << "\nclasses  =";
    for (const auto& c : ds.classes) j << " " << c;
    j << "\nmean     =";
    for (float v : bestMean) j << " " << v;
    j << "\nstd      =";
    for (float v : bestStd) j << " " << v;
    j << "\n";
  }
  {
    std::ofstream j(outDir + "/metrics.json");
    j << std::setprecision(6) << "{\n  \"accuracy_mean\": " << res.accuracy_mean
      << ",\n  \"accuracy_std\": " << res.accuracy_std
      << ",\n  \"last_epoch_accuracy_mean\": " << res.last_accuracy_mean
      << ",\n  \"last_epoch_accuracy_std\": " << res.last_accuracy_std
      << ",\n  \"baseline_accuracy_mean\": " << res.baseline_accuracy_mean
      << ",\n  \"baseline_accuracy_std\": " << res.baseline_accuracy_std
      << ",\n  \"parameters\": " << res.parameters << ",\n  \"folds\": [";
    for (std::size_t k = 0; k < res.folds.size(); ++k)
      j << (k ? ", " : "") << "{\"accuracy\": " << res.folds[k].accuracy
        << ", \"last_epoch_accuracy\": " << res.folds[k].last_accuracy
        << ", \"baseline_accuracy\": " << res.folds[k].baseline_accuracy
        << ", \"val_accuracy\": " << res.folds[k].val_accuracy
        << ", \"best_epoch\": " << res.folds[k].best_epoch
        << ", \"epochs\": " << res.folds[k].epochs << ", \"seconds\": " << res.folds[k].seconds
        << "}";
    j << "]\n}\n";
  }
  {
    std::ofstream t(outDir + "/confusion.txt"), d(outDir + "/confusion_data.txt");
    t << "rows: true class, columns: predicted (summed over folds)\n" << std::setw(18) << "";
    for (const auto& c : ds.classes) t << std::setw(10) << c.substr(0, 9);
    t << "\n";
    for (std::size_t r = 0; r < K; ++r)
    {
      t << std::setw(18) << ds.classes[r];
      double rowSum = 0;
      for (int v : res.confusion[r]) rowSum += v;
      for (std::size_t c = 0; c < K; ++c)
      {
        t << std::setw(10) << res.confusion[r][c];
        d << c << " " << r << " " << (rowSum > 0 ? res.confusion[r][c] / rowSum : 0.0) << "\n";
      }
      d << "\n";
      t << "\n";
    }
    std::ofstream g(outDir + "/confusion.gp");
    g << "set terminal pngcairo size 800,700 font ',10'\nset output '" << outDir
      << "/confusion.png'\n"
      << "set title 'Terrain classifier confusion (row-normalized, " << res.folds.size()
      << " folds)'\n"
      << "set xlabel 'predicted'\nset ylabel 'true'\nset cbrange [0:1]\nset palette rgb 33,13,10\n"
      << "set xtics rotate by 45 right (";
    for (std::size_t c = 0; c < K; ++c) g << (c ? ", " : "") << "'" << ds.classes[c] << "' " << c;
    g << ")\nset ytics (";
    for (std::size_t c = 0; c < K; ++c) g << (c ? ", " : "") << "'" << ds.classes[c] << "' " << c;
    g << ")\nset yrange [" << K << "-0.5:-0.5]\nplot '" << outDir
      << "/confusion_data.txt' u 1:2:3 w image notitle, '' u 1:2:(sprintf('%.2f',$3)) w labels "
         "notitle\n";
  }
  if (std::system(("gnuplot '" + outDir + "/confusion.gp' 2>/dev/null").c_str()) != 0)
    log << "warning: gnuplot could not draw confusion.png\n";
  return res;
}
TTrainResult train_and_evaluate(const Dataset& ds, const TTrainOptions& o,
                                const std::string& outDir, std::ostream& log)
{
  for (int k = 0; k < numFolds(o); ++k) train_fold(ds, o, k, outDir, log);
  return finish_training(ds, o, outDir, log);
}
}  // namespace hmcl::terrain
