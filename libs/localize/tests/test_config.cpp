// SPDX-License-Identifier: BSD-3-Clause
// TLocalizeConfig: every section of a localizer's ini read strictly (file, section and key in
// each error), --initial-pose's syntax.
#include <gtest/gtest.h>
#include <hmcl/localize/LocalizeConfig.h>
#include <hmcl/localize/StartPolicy.h>
#include <mrpt/system/filesystem.h>

#include <cmath>
#include <fstream>
#include <string>

namespace
{
const std::string kSrc = HMCL_SOURCE_DIR;

std::string writeIni(const std::string& name, const std::string& text)
{
  const std::string d = mrpt::system::getTempFileName() + "_cfg";
  mrpt::system::createDirectory(d);
  std::ofstream(d + "/" + name) << text;
  return d + "/" + name;
}

/** The message of what load() throws ("" if nothing). */
std::string loadError(const std::string& ini, bool withFilter = false)
{
  try
  {
    hmcl::localize::TLocalizeConfig().load(ini, {}, withFilter);
  }
  catch (const std::exception& e)
  {
    return e.what();
  }
  return {};
}
}  // namespace

TEST(TLocalizeConfig, ClassifierModelResolvedAgainstTheIniOrNone)
{
  const auto ini = writeIni("a.ini", "[TerrainClassifier]\nmodel = net/model.pt\nthreads = 2\n");
  hmcl::localize::TLocalizeConfig c;
  c.load(ini, {}, false);
  EXPECT_EQ(c.classifier.model, ini.substr(0, ini.rfind('/')) + "/net/model.pt");
  EXPECT_EQ(c.classifier.threads, 2);
  c.load(ini, {"TerrainClassifier.model=none"}, false);
  EXPECT_EQ(c.classifier.model, "");
  c.load(writeIni("b.ini", "[MAPS]\n"), {}, false);
  EXPECT_EQ(c.classifier.model, "");
}

TEST(TLocalizeConfig, MisspeltOrMissingKeysAreNamed)
{
  auto ini = writeIni("c.ini", "[TerrainClassifier]\nmodle = x.pt\n");
  auto e = loadError(ini);
  EXPECT_NE(e.find("file " + ini +
                   ", section [TerrainClassifier]: unknown key 'modle' (did you "
                   "mean 'model'?)"),
            std::string::npos)
      << e;
  ini = writeIni("d.ini", "[TerrainClassifier]\nthreads = 1\n");
  e = loadError(ini);
  EXPECT_NE(e.find("[TerrainClassifier]"), std::string::npos) << e;
  EXPECT_NE(e.find("'model'"), std::string::npos) << e;
  ini = writeIni("e.ini", "[Evaluation]\nregoin_course = 0,1,0,1\n");
  e = loadError(ini);
  EXPECT_NE(e.find("file " + ini + ", section [Evaluation]: unknown key 'regoin_course'"),
            std::string::npos)
      << e;
  ini = writeIni("f.ini", "[Evaluation]\nregion_course = 0,1,0\n");
  EXPECT_NE(loadError(ini).find("key 'region_course'"), std::string::npos) << loadError(ini);
  ini = writeIni("g.ini", "[Evaluation]\ntarget = 1,2\n");
  EXPECT_NE(loadError(ini).find("key 'target' must be x,y,z"), std::string::npos);
  ini = writeIni("h.ini", "[LiveInput]\nqueue_sise = 10\n");
  e = loadError(ini);
  EXPECT_NE(e.find("[LiveInput]"), std::string::npos) << e;
  EXPECT_NE(e.find("queue_sise"), std::string::npos) << e;
}

TEST(TLocalizeConfig, FilterSectionsOnlyWhenAskedFor)
{
  // a maps-only ini (haptic-simulate's) serves a run that only observes its steps
  const std::string maps = kSrc + "/maps/exp1/survey/map_elevation.ini";
  EXPECT_EQ(loadError(maps, false), "");
  EXPECT_NE(loadError(maps, true).find("[PF_options]"), std::string::npos);
  // and the filter's own sections are checked as strictly
  const std::string cfg = kSrc + "/config_ini/exp1_hlg.ini";
  hmcl::localize::TLocalizeConfig c;
  EXPECT_NO_THROW(c.load(cfg, {}, true));
  EXPECT_EQ(c.evaluation.regions.count("course"), 1u);
  try
  {
    c.load(cfg, {"Recovery.alpha_slwo=0.1"}, true);
    ADD_FAILURE() << "a misspelt [Recovery] key passed";
  }
  catch (const std::exception& e)
  {
    EXPECT_NE(std::string(e.what()).find("section [Recovery]: unknown key 'alpha_slwo'"),
              std::string::npos)
        << e.what();
  }
}

TEST(StartPolicy, InitialPoseSyntax)
{
  const auto p = hmcl::localize::parseInitialPose("1 2 0.5 90 0 -10");
  EXPECT_DOUBLE_EQ(p.x(), 1);
  EXPECT_DOUBLE_EQ(p.y(), 2);
  EXPECT_DOUBLE_EQ(p.z(), 0.5);
  EXPECT_NEAR(p.yaw(), M_PI / 2, 1e-12);
  EXPECT_NEAR(p.roll(), -10 * M_PI / 180, 1e-12);
  for (const char* bad : {"1 2 3", "1 2 3 4 5 6 7", "1 2 3 x 5 6", "1 2 3 nan 0 0"})
  {
    try
    {
      hmcl::localize::parseInitialPose(bad);
      ADD_FAILURE() << bad;
    }
    catch (const std::exception& e)
    {
      EXPECT_NE(std::string(e.what()).find("--initial-pose: '" + std::string(bad) + "'"),
                std::string::npos)
          << e.what();
    }
  }
}
