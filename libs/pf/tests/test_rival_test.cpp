// SPDX-License-Identifier: BSD-3-Clause
// RivalTest: the rival's log-odds from its prior and each step's log Bayes factor; adopted
// once held at `accept` for `hold` steps and still gaining after `min_steps`, dropped at
// -`reject` or after `max_steps`.
#include <gtest/gtest.h>
#include <hmcl/pf/CHapticPF.h>
#include <hmcl/pf/RivalTest.h>

#include <cmath>
#include <functional>

using Verdict = hmcl::pf::RivalTest::Verdict;

namespace
{
hmcl::pf::TRecoveryOptions options()
{
  hmcl::pf::TRecoveryOptions o;
  o.max_share = 0.2, o.accept = 10, o.hold = 10, o.reject = 8, o.min_steps = 30;
  o.max_steps = 150;
  return o;
}
/** The step at which `gain(k)` (the step's log Bayes factor) gets a verdict, and which. */
std::pair<int, Verdict> run(const std::function<double(int)>& gain)
{
  const auto o = options();
  hmcl::pf::RivalTest t;
  t.start(o);
  for (int k = 1; k <= 200; ++k)
  {
    const auto v = t.step(10 + gain(k), 10, o);
    if (v != Verdict::Undecided) return {k, v};
  }
  return {-1, Verdict::Undecided};
}
}  // namespace

TEST(RivalTest, ARivalThatKeepsWinningIsAdoptedAfterMinSteps)
{
  hmcl::pf::RivalTest t;
  const auto o = options();
  t.start(o);
  EXPECT_NEAR(t.logOdds(), std::log(0.25), 1e-12) << "the prior, log(0.2 / 0.8)";
  const auto [k, v] = run([](int) { return 2.0; });
  EXPECT_EQ(v, Verdict::Adopt);
  EXPECT_EQ(k, 30) << "10 nats by step 7, held from 16: adopted at min_steps";
}

TEST(RivalTest, ALeadThatIsNoLongerGrowingWaitsAndOneThatFallsIsDropped)
{
  // 12 nats in the first 6 steps, then nothing: held but not gaining over the hold at
  // step 30 ... (the lead of a stretch of misfits at the truth) until max_steps
  const auto [k1, v1] = run([](int k) { return k <= 6 ? 2.3 : 0.0; });
  EXPECT_EQ(v1, Verdict::Adopt) << "equal log-odds count as no lower";
  EXPECT_EQ(k1, 30);
  const auto [k2, v2] = run([](int k) { return k <= 6 ? 2.3 : (k <= 25 ? 0.0 : -0.5); });
  EXPECT_EQ(v2, Verdict::Drop);
  EXPECT_GT(k2, 30) << "falling over its hold: never adopted";
  // losing: dropped at -8 nats
  const auto [k3, v3] = run([](int) { return -1.0; });
  EXPECT_EQ(v3, Verdict::Drop);
  EXPECT_EQ(k3, 7) << "log(0.25) - 7 < -8";
  // undecided: dropped after max_steps
  const auto [k4, v4] = run([](int k) { return k % 2 ? 0.5 : -0.5; });
  EXPECT_EQ(v4, Verdict::Drop);
  EXPECT_EQ(k4, 150);
}

TEST(RivalTest, AStepWithoutObservationsAddsNothing)
{
  const auto o = options();
  hmcl::pf::RivalTest t;
  t.start(o);
  EXPECT_EQ(t.step(NAN, NAN, o), Verdict::Undecided);
  EXPECT_NEAR(t.logOdds(), std::log(0.25), 1e-12);
  EXPECT_EQ(t.steps(), 1);
}
