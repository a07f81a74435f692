// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <hmcl/common/ini.h>
#include <mrpt/config/CConfigFileMemory.h>
#include <mrpt/core/exceptions.h>

#include <stdexcept>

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

namespace
{
void throwsThroughMRPT(const std::string& what)
{
  MRPT_START
  throw std::invalid_argument(what);
  MRPT_END
}
void nestedMRPT()
{
  MRPT_START
  throwsThroughMRPT("file A.ini, section [S]: key 'k' must be a or b, not 'z'");
  MRPT_END
}
}  // namespace

TEST(Ini, ErrorMessagesLoseMRPTsCallStacksNotTheirText)
{
  const std::string ours = "file A.ini, section [S]: key 'k' must be a or b, not 'z'";
  try
  {
    throwsThroughMRPT(ours);
    FAIL() << "no exception";
  }
  catch (const std::exception& e)
  {
    // MRPT splits the message at the bracket and appends its call stack
    ASSERT_NE(std::string(e.what()).find("Call stack backtrace"), std::string::npos) << e.what();
    EXPECT_EQ(hmcl::common::errorMessage(e), ours);
    // wrapped again by our own context, as load_maps does
    const std::runtime_error outer(std::string("file B.ini, section [MAPS]: ") + e.what());
    EXPECT_EQ(hmcl::common::errorMessage(outer), "file B.ini, section [MAPS]: " + ours);
  }
  try
  {
    nestedMRPT();
    FAIL() << "no exception";
  }
  catch (const std::exception& e)
  {
    const std::string m = hmcl::common::errorMessage(e);
    EXPECT_NE(m.find(ours), std::string::npos) << m;
    EXPECT_EQ(m.find("Call stack"), std::string::npos) << m;
    EXPECT_EQ(m.find("0x"), std::string::npos) << m;
  }
  // anything else unchanged
  EXPECT_EQ(hmcl::common::errorMessage(std::runtime_error("plain [x]: text")), "plain [x]: text");
}
