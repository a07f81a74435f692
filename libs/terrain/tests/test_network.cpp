// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <hmcl/terrain/TerrainClassifier.h>
#include <hmcl/terrain/TerrainNet.h>
#include <hmcl/terrain/training.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/system/filesystem.h>

#include <cmath>
#include <iostream>
#include <sstream>

using hmcl::terrain::TerrainNet;
using hmcl::terrain::TNetConfig;

namespace
{
std::vector<float> signal(std::size_t L, int C, uint32_t seed)
{
  mrpt::random::CRandomGenerator g(seed);
  std::vector<float> s(L * std::size_t(C));
  for (auto& v : s) v = float(g.drawGaussian1D_normalized());
  return s;
}
}  // namespace

TEST(TerrainNet, PaperPresetHasThePapersParameterCount)
{
  const TerrainNet paper(TNetConfig::preset("paper", 6, 8));
  const double n = double(paper.parameterCount());
  EXPECT_NEAR(n / 1374920.0, 1.0, 0.05) << n;  // paper: 1,374,920
  std::cout << "[ paper  ] trainable parameters: " << paper.parameterCount() << "\n";
  const TerrainNet small(TNetConfig::preset("small", 6, 8));
  EXPECT_LT(small.parameterCount(), 150000u);
  std::cout << "[ small  ] trainable parameters: " << small.parameterCount() << "\n";
  EXPECT_THROW(TNetConfig::preset("huge", 6, 8), std::runtime_error);
}

TEST(TerrainNet, PaddingNeverReachesTheOutput)
{
  TerrainNet net(TNetConfig::preset("small", 6, 8), 3);
  net.train(false);
  const auto a = signal(137, 6, 1);
  const auto alone = net.predict({a}, {137});
  const auto batched = net.predict({signal(400, 6, 2), a, signal(251, 6, 3)}, {400, 137, 251});
  ASSERT_EQ(batched.size(), 3u);
  for (int c = 0; c < 8; ++c) EXPECT_NEAR(alone[0][c], batched[1][c], 1e-5);
  double sum = 0;
  for (float p : alone[0]) sum += p;
  EXPECT_NEAR(sum, 1.0, 1e-5);
}

TEST(TerrainNet, SaveAndLoadGiveIdenticalOutputs)
{
  TerrainNet a(TNetConfig::preset("small", 3, 4), 5);
  const std::string f = mrpt::system::getTempFileName() + ".pt";
  a.save(f);
  TerrainNet b(TNetConfig::preset("small", 3, 4), 99);  // other random weights
  b.load(f);
  const auto s = signal(90, 3, 7);
  const auto pa = a.predict({s}, {90}), pb = b.predict({s}, {90});
  for (int c = 0; c < 4; ++c) EXPECT_FLOAT_EQ(pa[0][c], pb[0][c]);
  EXPECT_THROW(b.load("/nonexistent/model.pt"), std::runtime_error);
}

TEST(TerrainTraining, LearnsATinySeparableDatasetOnAnyChannelCount)
{
  // 3 channels, 3 classes, no relation to F/T or materials: all from the data.
  hmcl::terrain::Dataset ds;
  ds.channels = {"a", "b", "c"};
  ds.classes = {"down", "flat", "up"};
  mrpt::random::CRandomGenerator g(1);
  for (int i = 0; i < 90; ++i)
  {
    hmcl::terrain::Sample s;
    s.label = i % 3;
    s.length = 12 + std::size_t(i % 7);
    s.rate_hz = 100;
    s.group = "g" + std::to_string(i % 6);
    for (std::size_t t = 0; t < s.length; ++t)
      for (int c = 0; c < 3; ++c)
        s.data.push_back(
            float((s.label - 1) * 0.1 * double(t) + 0.3 * g.drawGaussian1D_normalized()));
    ds.samples.push_back(s);
  }
  hmcl::terrain::TTrainOptions o;
  o.folds = 2;
  o.batch_size = 16;
  o.min_epochs = 25;
  o.max_epochs = 25;
  o.threads = 1;
  o.lr = 3e-3;
  std::ostringstream log;
  const auto dir = mrpt::system::getTempFileName() + "_train";
  const auto r = hmcl::terrain::train_and_evaluate(ds, o, dir, log);
  EXPECT_GT(r.accuracy_mean, 0.6) << log.str();  // chance: 0.33
  EXPECT_TRUE(mrpt::system::fileExists(dir + "/model.pt"));
  EXPECT_TRUE(mrpt::system::fileExists(dir + "/metrics.json"));
}

TEST(TerrainClassifier, LoadsWhatTerrainTrainSavedAndClassifiesATouchdown)
{
  hmcl::terrain::Dataset ds;
  ds.channels = {"fx", "fy", "fz", "tx", "ty", "tz"};
  ds.classes = {"hard", "soft"};
  mrpt::random::CRandomGenerator g(2);
  for (int i = 0; i < 40; ++i)
  {
    hmcl::terrain::Sample s;
    s.label = i % 2;
    s.length = 20;
    s.group = "g" + std::to_string(i % 4);
    for (std::size_t t = 0; t < s.length; ++t)
      for (int c = 0; c < 6; ++c)
        s.data.push_back(float((s.label ? 1.0 : -1.0) + 0.2 * g.drawGaussian1D_normalized()));
    ds.samples.push_back(s);
  }
  hmcl::terrain::TTrainOptions o;
  o.folds = 2;
  o.batch_size = 8;
  o.min_epochs = o.max_epochs = 10;
  o.threads = 1;
  o.lr = 3e-3;
  std::ostringstream log;
  const auto dir = mrpt::system::getTempFileName() + "_clf";
  hmcl::terrain::train_and_evaluate(ds, o, dir, log);
  hmcl::terrain::TerrainClassifier clf(dir + "/model.pt");
  ASSERT_EQ(clf.classes(), ds.classes);
  hmcl::obs::CObservationFootContacts fc;
  fc.touchdownFoot = 2;
  for (int t = 0; t < 20; ++t) fc.touchdownSignal.push_back({1, 1, 1, 1, 1, 1});
  const auto obs = clf.classify(fc);
  ASSERT_TRUE(obs);
  EXPECT_NO_THROW(obs->validate());
  EXPECT_EQ(obs->argmax(2), 1);  // "soft"
  EXPECT_TRUE(obs->probabilities[0].empty());
  fc.touchdownSignal.clear();
  EXPECT_FALSE(clf.classify(fc));
  EXPECT_THROW(hmcl::terrain::TerrainClassifier("/nonexistent/model.pt"), std::runtime_error);
}
