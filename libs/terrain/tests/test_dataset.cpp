// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <hmcl/common/ini.h>
#include <hmcl/sim/TouchdownSynthesizer.h>
#include <hmcl/terrain/dataset.h>
#include <mrpt/system/filesystem.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace
{
std::string tmpDir(const std::string& n)
{
  const std::string d = mrpt::system::getTempFileName() + "_" + n;
  std::filesystem::create_directories(d + "/s");
  return d;
}
void put(const std::string& f, const std::string& text)
{
  std::ofstream(f) << text;
}

std::string expectError(const std::string& dir)
{
  try
  {
    hmcl::terrain::load_dataset(dir);
  }
  catch (const std::exception& e)
  {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(TerrainDataset, ChannelsAndClassesComeFromTheData)
{
  const auto d = tmpDir("ok");
  put(d + "/index.csv", "file,label,rate_hz,group\ns/a.csv,sand,400,t1\ns/b.csv,gum,200,t2\n");
  put(d + "/s/a.csv", "p,q,r\n1,2,3\n4,5,6\n");
  put(d + "/s/b.csv", "p,q,r\n7,8,9\n");
  const auto ds = hmcl::terrain::load_dataset(d);
  ASSERT_EQ(ds.numChannels(), 3u);
  EXPECT_EQ(ds.classes, (std::vector<std::string>{"gum", "sand"}));
  ASSERT_EQ(ds.samples.size(), 2u);
  EXPECT_EQ(ds.samples[0].length, 2u);
  EXPECT_EQ(ds.samples[0].label, 1);
  EXPECT_EQ(ds.samples[1].label, 0);
  EXPECT_FLOAT_EQ(ds.samples[0].data[5], 6.0f);
  EXPECT_EQ(ds.samples[1].group, "t2");
  EXPECT_DOUBLE_EQ(ds.samples[1].rate_hz, 200.0);
}

TEST(TerrainDataset, MalformedFilesNameFileAndLine)
{
  auto d = tmpDir("bad1");
  put(d + "/index.csv", "file,label,rate_hz\ns/a.csv,sand,400\n");
  put(d + "/s/a.csv", "p,q\n1,2\n3,x\n");
  EXPECT_NE(expectError(d).find("a.csv:3: 'x' is not a number"), std::string::npos)
      << expectError(d);
  put(d + "/s/a.csv", "p,q\n1,2,3\n");
  EXPECT_NE(expectError(d).find("a.csv:2: expected 2 values"), std::string::npos) << expectError(d);
  put(d + "/index.csv", "file,label,rate\ns/a.csv,sand,400\n");
  EXPECT_NE(expectError(d).find("index.csv:1"), std::string::npos) << expectError(d);
  put(d + "/index.csv", "file,label,rate_hz\ns/a.csv,sand,-1\n");
  EXPECT_NE(expectError(d).find("index.csv:2: rate_hz"), std::string::npos) << expectError(d);
  put(d + "/index.csv", "file,label,rate_hz\ns/missing.csv,sand,400\n");
  EXPECT_NE(expectError(d).find("missing.csv"), std::string::npos) << expectError(d);
  put(d + "/s/a.csv", "1,2\n");
  put(d + "/index.csv", "file,label,rate_hz\ns/a.csv,sand,400\n");
  EXPECT_NE(expectError(d).find("a.csv:1: expected a header"), std::string::npos) << expectError(d);
}

TEST(TouchdownSynthesizer, SimulatedDatasetLoadsWithEightMaterials)
{
  const hmcl::common::IniFile mats(std::string(HMCL_SOURCE_DIR) + "/config_ini/materials.ini");
  const hmcl::sim::TouchdownSynthesizer synth(mats);
  ASSERT_EQ(synth.materials().size(), 8u);
  const auto d = tmpDir("sim");
  hmcl::sim::write_touchdown_dataset(synth, 64, 3, d);
  const auto ds = hmcl::terrain::load_dataset(d);
  EXPECT_EQ(ds.classes.size(), 8u);
  EXPECT_EQ(ds.numChannels(), 6u);
  ASSERT_EQ(ds.samples.size(), 64u);
  for (const auto& s : ds.samples)
  {
    EXPECT_GE(s.length, 100u);  // 0.25-1.5 s at 400 Hz
    EXPECT_LE(s.length, 600u);
  }
}

TEST(TouchdownSynthesizer, HardFloorsRingSoftFloorsSink)
{
  const hmcl::common::IniFile mats(std::string(HMCL_SOURCE_DIR) + "/config_ini/materials.ini");
  const hmcl::sim::TouchdownSynthesizer synth(mats);
  auto idx = [&](const std::string& n)
  {
    for (std::size_t i = 0; i < synth.materials().size(); ++i)
      if (synth.materials()[i].name == n) return i;
    return std::size_t(99);
  };
  // mean absolute first difference of Fz: impact ringing and stiffness show up there
  auto roughness = [&](std::size_t m)
  {
    mrpt::random::CRandomGenerator g(1);
    double acc = 0;
    for (int k = 0; k < 30; ++k)
    {
      const auto s = synth.synthesize(m, synth.drawConditions(g), g);
      double r = 0;
      for (std::size_t i = 1; i < s.size(); ++i) r += std::abs(s[i][2] - s[i - 1][2]);
      acc += r / double(s.size());
    }
    return acc / 30;
  };
  EXPECT_GT(roughness(idx("ceramic")), 2 * roughness(idx("foam")));
  EXPECT_GT(roughness(idx("pvc")), 2 * roughness(idx("carpet")));
  // same seed, same signal
  mrpt::random::CRandomGenerator g1(7), g2(7);
  const auto c = synth.drawConditions(g1);
  synth.drawConditions(g2);
  EXPECT_EQ(synth.synthesize(0, c, g1), synth.synthesize(0, c, g2));
}
