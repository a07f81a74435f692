// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <hmcl/common/ini.h>
#include <mrpt/config/CConfigFileMemory.h>

using hmcl::common::checkKnownKeys;

TEST(Ini, UnknownKeyIsNamedWithSuggestion)
{
  mrpt::config::CConfigFileMemory cfg("[A]\nsigma_z=0.01\nsigm_z=0.02\n");
  try
  {
    checkKnownKeys(cfg, "A", {"sigma_z", "rho"});
    FAIL() << "no exception";
  }
  catch (const std::exception& e)
  {
    const std::string m = e.what();
    EXPECT_NE(m.find("unknown key 'sigm_z'"), std::string::npos) << m;
    EXPECT_NE(m.find("did you mean 'sigma_z'"), std::string::npos) << m;
    EXPECT_NE(m.find("[A]"), std::string::npos) << m;
  }
}

TEST(Ini, KnownKeysPass)
{
  mrpt::config::CConfigFileMemory cfg("[A]\nsigma_z=0.01\nrho=1\n");
  EXPECT_NO_THROW(checkKnownKeys(cfg, "A", {"sigma_z", "rho"}));
  EXPECT_NO_THROW(checkKnownKeys(cfg, "Missing", {"x"}));
}

TEST(Ini, RangeAndNumberChecks)
{
  mrpt::config::CConfigFileMemory cfg("[A]\nn=abc\nm=5\n");
  EXPECT_THROW(hmcl::common::readDoubleInRange(cfg, "A", "n", 1, 0, 10), std::runtime_error);
  EXPECT_THROW(hmcl::common::readDoubleInRange(cfg, "A", "m", 1, 0, 2), std::runtime_error);
  EXPECT_DOUBLE_EQ(hmcl::common::readDoubleInRange(cfg, "A", "m", 1, 0, 10), 5.0);
  EXPECT_DOUBLE_EQ(hmcl::common::readDoubleInRange(cfg, "A", "q", 1.5, 0, 10), 1.5);
}

TEST(Ini, ResolvePath)
{
  EXPECT_EQ(hmcl::common::resolvePath("/a/b", "c.png"), "/a/b/c.png");
  EXPECT_EQ(hmcl::common::resolvePath("/a/b/", "/abs.png"), "/abs.png");
}
