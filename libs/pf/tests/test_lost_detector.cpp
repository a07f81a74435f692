// SPDX-License-Identifier: BSD-3-Clause
// LostDetector: surprising steps against l_k's learned mean and spread, lost after a run of
// them, settled after a burst, and a spread that a lost cloud's misfits cannot widen.
#include <gtest/gtest.h>
#include <hmcl/pf/CHapticPF.h>
#include <hmcl/pf/LostDetector.h>
#include <mrpt/random/RandomGenerators.h>

namespace
{
hmcl::pf::TRecoveryOptions options()
{
  hmcl::pf::TRecoveryOptions o;
  o.alpha_slow = 0.01, o.alpha_fast = 0.05, o.surprise = 3.0, o.margin = 0.15, o.warmup = 10;
  return o;
}
}  // namespace

TEST(LostDetector, ARunOfMisfitsIsLostAndSettlingWaitsForNewOnes)
{
  const auto o = options();
  hmcl::pf::LostDetector d;
  mrpt::random::CRandomGenerator rng(5);
  int surprising = 0;
  for (int k = 0; k < 500; ++k)
    surprising += d.update(12 + rng.drawGaussian1D(0, 1.0), o) && k >= 50;
  EXPECT_LT(surprising, 5) << "a normal walk: about 0.1 % of steps 3 spreads below the mean";
  EXPECT_NEAR(d.mean(), 12, 0.3);
  EXPECT_NEAR(d.sd(), 1.0, 0.25);
  EXPECT_FALSE(d.lost(o));
  // a carried robot: every step 6 nats below
  int at = -1;
  for (int k = 0; k < 40 && at < 0; ++k)
  {
    EXPECT_TRUE(d.update(6 + rng.drawGaussian1D(0, 1.0), o)) << k;
    if (d.lost(o)) at = k;
  }
  EXPECT_GE(at, 2);
  EXPECT_LE(at, 5) << "lost after a few surprising steps (fast share 0.05 a step)";
  EXPECT_NEAR(d.sd(), 1.0, 0.3) << "winsorized: the misfits do not widen the spread";
  d.settle();
  EXPECT_EQ(d.fast(), d.slow());
  EXPECT_FALSE(d.lost(o));
  d.reset();
  EXPECT_EQ(d.steps(), 0u);
  EXPECT_EQ(d.mean(), 0.0);
}

TEST(LostDetector, NothingIsLostDuringTheWarmUp)
{
  // the same steps, 200 normal ones then misfits: lost after a warm-up of 10, not during one
  // of 300
  const auto lostBy = [](int warmup)
  {
    auto o = options();
    o.warmup = warmup;
    hmcl::pf::LostDetector d;
    for (int k = 0; k < 200; ++k) d.update(k % 2 ? 12.0 : 11.0, o);
    for (int k = 0; k < 20; ++k) d.update(0.0, o);
    return d.lost(o);
  };
  EXPECT_TRUE(lostBy(10));
  EXPECT_FALSE(lostBy(300)) << "220 steps, warm-up 300";
}
