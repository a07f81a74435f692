// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <hmcl/hwdrivers/StateStreamGenerator.h>
#include <hmcl/hwdrivers/TouchdownSegmenter.h>
#include <hmcl/hwdrivers/odometry_cov.h>
#include <hmcl/obs/increment_cov.h>
#include <hmcl/pf/CHapticPF.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/obs/CObservationRobotPose.h>
#include <mrpt/poses/Lie/SE.h>

#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <set>

namespace H = hmcl::hwdrivers;
namespace P = hmcl::hwdrivers::protocol;

namespace
{
constexpr double kRate = 400;
int64_t ns(double s)
{
  return int64_t(std::llround(s * 1e9));
}

/** A stream at 400 Hz where `contact(f, t)` says each foot's state, foot 0's F/T sample
 *  counts the samples and the odometry moves `vx` m/s along x. */
struct Stream
{
  H::TSegmenterOptions opts;
  std::function<P::Contact(int, double)> contact = [](int, double) { return P::Contact::Standing; };
  std::function<float(int, double)> force = [](int, double) { return 75.0f; };
  double vx = 0;
  std::vector<H::TLiveStep> steps;

  H::TouchdownSegmenter run(double duration)
  {
    H::TouchdownSegmenter seg(opts);
    for (int n = 0; n <= int(duration * kRate); ++n)
    {
      const double t = n / kRate;
      P::StateMsg s;
      s.pose = H::toPose7(mrpt::poses::CPose3D(vx * t, 0, 0.5, 0, 0, 0));
      for (int f = 0; f < 4; ++f)
      {
        auto& fs = s.feet[std::size_t(f)];
        fs.position = {float(0.3 - vx * t), f % 2 ? -0.2f : 0.2f, -0.5f};
        fs.contact = contact(f, t);
        fs.normal_force = force(f, t);
        fs.ft_valid = true;
        fs.ft = {float(n), 0, 0, 0, 0, float(f)};
      }
      seg.addState(ns(t), s, steps);
    }
    return seg;
  }
  static hmcl::obs::CObservationFootContacts::Ptr feet(const H::TLiveStep& s)
  {
    return s.sf->getObservationByClass<hmcl::obs::CObservationFootContacts>();
  }
};
}  // namespace

TEST(Segmenter, DebouncedOnsetSettledFootholdOneStepPerTouchdown)
{
  Stream st;
  // foot 0 in the air until 0.1 s, then down for good
  st.contact = [](int f, double t)
  { return f == 0 && t < 0.1 ? P::Contact::None : P::Contact::Standing; };
  auto seg = st.run(0.5);
  ASSERT_EQ(st.steps.size(), 2u);
  // the first step: the stream's start, after debounce + settle
  EXPECT_EQ(st.steps[0].touchdown_foot, -1);
  EXPECT_EQ(st.steps[0].stamp_ns, ns(0.04));
  EXPECT_FALSE(Stream::feet(st.steps[0])->feet[0].contact);
  EXPECT_TRUE(Stream::feet(st.steps[0])->feet[1].contact);
  // the touchdown: onset at 0.1 s, foothold read settle_s = 30 ms later
  EXPECT_EQ(st.steps[1].touchdown_foot, 0);
  EXPECT_EQ(st.steps[1].stamp_ns, ns(0.13));
  EXPECT_TRUE(Stream::feet(st.steps[1])->feet[0].contact);
  EXPECT_EQ(seg.counters().touchdowns, 1u);
  EXPECT_EQ(seg.counters().flickers, 0u);
}

TEST(Segmenter, FlickersShorterThanDebounceAreIgnored)
{
  Stream st;
  // foot 0: up, a 5 ms blip of contact at 0.1 s, down at 0.2 s, a 5 ms blip of no contact at 0.3 s
  st.contact = [](int f, double t)
  {
    if (f != 0) return P::Contact::Standing;
    const bool blipOn = t >= 0.1 && t < 0.105, blipOff = t >= 0.3 && t < 0.305;
    return (blipOn || (t >= 0.2 && !blipOff)) ? P::Contact::Standing : P::Contact::None;
  };
  auto seg = st.run(0.5);
  EXPECT_EQ(seg.counters().touchdowns, 1u);
  EXPECT_EQ(seg.counters().flickers, 2u);
  ASSERT_EQ(st.steps.size(), 2u);
  EXPECT_EQ(st.steps[1].stamp_ns, ns(0.23));
  EXPECT_EQ(seg.pendingSignals(), 0u);  // still recording: no lift-off was seen
}

TEST(Segmenter, TouchdownShorterThanSettleGivesNoStep)
{
  Stream st;
  st.contact = [](int f, double t)
  { return f == 0 && !(t >= 0.1 && t < 0.12) ? P::Contact::None : P::Contact::Standing; };
  auto seg = st.run(0.4);
  EXPECT_EQ(seg.counters().touchdowns, 1u);
  EXPECT_EQ(seg.counters().unsettled, 1u);
  EXPECT_EQ(st.steps.size(), 1u);  // the first step only
}

TEST(Segmenter, LiftOffEndsTheSignalWhichRidesOnTheNextStepCarriedByOdometry)
{
  Stream st;
  st.vx = 0.2;  // the base (and the odometry) moves 0.2 m/s forward
  // foot 0: down 0.1 .. 0.6 s; foot 1: up until 0.8 s
  st.contact = [](int f, double t)
  {
    if (f == 0) return t >= 0.1 && t < 0.6 ? P::Contact::Standing : P::Contact::None;
    if (f == 1) return t >= 0.8 ? P::Contact::Standing : P::Contact::None;
    return P::Contact::Standing;
  };
  auto seg = st.run(1.0);
  ASSERT_EQ(st.steps.size(), 3u);  // start, foot 0, foot 1
  const auto a = Stream::feet(st.steps[1]);
  EXPECT_EQ(a->touchdownFoot, 0);
  EXPECT_TRUE(a->touchdownSignal.empty());
  const auto b = Stream::feet(st.steps[2]);
  EXPECT_EQ(b->touchdownFoot, 1);
  EXPECT_EQ(b->signalFoot, 0);
  // onset (sample 40) to lift-off (sample 240, excluded)
  ASSERT_EQ(b->touchdownSignal.size(), 200u);
  EXPECT_EQ(b->touchdownSignal.front()[0], 40.0f);
  EXPECT_EQ(b->touchdownSignal.back()[0], 239.0f);
  EXPECT_NEAR(b->signalRateHz, 400.0, 1e-3);
  // foothold read at 0.13 s at x = 0.3 - 0.2*0.13 in the base frame, i.e. world x 0.3; at
  // the step (0.83 s) the base is at 0.166 m: the contact is 0.134 m ahead
  EXPECT_NEAR(b->signalPosition.x, 0.3 - 0.2 * 0.83, 1e-5);
  EXPECT_NEAR(b->signalPosition.y, 0.2, 1e-6);
  EXPECT_EQ(b->signalFootIndex(), 0);
  EXPECT_EQ(seg.counters().signals, 1u);
  EXPECT_EQ(seg.counters().signals_capped, 0u);
}

TEST(Segmenter, AFootThatNeverLiftsHasItsSignalCapped)
{
  Stream st;
  st.opts.max_signal_s = 0.2;
  st.contact = [](int f, double t)
  {
    if (f == 0) return t >= 0.1 ? P::Contact::Standing : P::Contact::None;
    if (f == 1) return t >= 0.7 ? P::Contact::Standing : P::Contact::None;
    return P::Contact::Standing;
  };
  auto seg = st.run(1.0);
  ASSERT_EQ(st.steps.size(), 3u);
  const auto b = Stream::feet(st.steps[2]);
  EXPECT_EQ(b->signalFoot, 0);
  EXPECT_EQ(b->touchdownSignal.size(), 80u);  // 0.2 s at 400 Hz
  // foot 1 never lifts either: capped at 0.9 s, waiting for a step to ride on
  EXPECT_EQ(seg.counters().signals_capped, 2u);
  EXPECT_EQ(seg.pendingSignals(), 1u);
}

TEST(Segmenter, ContactFromForceWithHysteresis)
{
  Stream st;
  st.contact = [](int, double) { return P::Contact::Unknown; };
  // foot 0: 0 N, 50 N from 0.1 s, 20 N (between off and on: still in contact) from 0.3 s,
  // 5 N from 0.5 s, 50 N from 0.7 s
  st.force = [](int f, double t) -> float
  {
    if (f != 0) return 75;
    return t < 0.1 ? 0 : t < 0.3 ? 50 : t < 0.5 ? 20 : t < 0.7 ? 5 : 50;
  };
  auto seg = st.run(1.0);
  EXPECT_EQ(seg.counters().touchdowns, 2u);
  ASSERT_EQ(st.steps.size(), 3u);
  EXPECT_EQ(st.steps[1].stamp_ns, ns(0.13));
  EXPECT_EQ(st.steps[2].stamp_ns, ns(0.73));
  // the first touchdown's signal lasted until 0.5 s
  EXPECT_EQ(Stream::feet(st.steps[2])->touchdownSignal.size(), 160u);
}

namespace
{
/** Foot 0 down from sample 1 to 99 with F/T x = the sample's number, then foot 1 stepping
 *  (up at 140, down at 150): foot 0's signal rides on foot 1's step, whose feet this
 *  returns. `lost` samples never arrive; `late` ones arrive after sample 99, before a stale
 *  repeat of sample 10. */
hmcl::obs::CObservationFootContacts::Ptr rampSignal(H::TouchdownSegmenter& seg,
                                                    const std::set<int>& lost,
                                                    const std::set<int>& late)
{
  std::vector<H::TLiveStep> steps;
  P::StateMsg s;
  for (auto& f : s.feet) f.contact = P::Contact::Standing, f.ft_valid = true;
  s.feet[0].contact = P::Contact::None;
  seg.addState(0, s, steps);
  for (int n = 1; n < 200; ++n)
  {
    s.feet[0].contact = n < 100 ? P::Contact::Standing : P::Contact::None;
    s.feet[1].contact = n >= 140 && n < 150 ? P::Contact::None : P::Contact::Standing;
    s.feet[0].ft[0] = float(n);
    if (n == 100)
    {
      P::StateMsg old = s;
      old.feet[0].contact = P::Contact::Standing;
      for (int m : late) old.feet[0].ft[0] = float(m), seg.addLateState(ns(m / kRate), old);
      seg.addState(ns(10 / kRate), old, steps);  // not late (by sequence), but old: stale
    }
    if (!lost.count(n) && !late.count(n)) seg.addState(ns(n / kRate), s, steps);
  }
  EXPECT_GE(steps.size(), 3u);
  return steps.back().sf->getObservationByClass<hmcl::obs::CObservationFootContacts>();
}
}  // namespace

TEST(Segmenter, LateSamplesGoBackIntoTheSignal)
{
  H::TouchdownSegmenter seg(H::TSegmenterOptions{});
  const auto fc = rampSignal(seg, {}, {50});
  EXPECT_EQ(seg.counters().late_samples, 1u);
  EXPECT_EQ(seg.counters().stale_states, 1u);
  ASSERT_EQ(fc->touchdownSignal.size(), 99u);
  for (std::size_t i = 0; i < 99; ++i) EXPECT_EQ(fc->touchdownSignal[i][0], float(i + 1));
  EXPECT_EQ(seg.counters().filled_samples, 0u);
}

TEST(Segmenter, SamplesOfLostDatagramsAreInterpolatedOnTheStreamsGrid)
{
  H::TouchdownSegmenter seg(H::TSegmenterOptions{});
  const auto fc = rampSignal(seg, {30, 31, 77}, {});
  ASSERT_EQ(fc->touchdownSignal.size(), 99u);
  for (std::size_t i = 0; i < 99; ++i) EXPECT_FLOAT_EQ(fc->touchdownSignal[i][0], float(i + 1));
  EXPECT_EQ(seg.counters().filled_samples, 3u);
}

TEST(OdometryCov, TangentAndMrptCovariancesAreInverseMapsAndTheFiltersReading)
{
  const mrpt::poses::CPose3D D(0.06, 0.01, 0.002, 0.1, 0.02, -0.03);
  mrpt::math::CMatrixDouble66 Q;
  Q.setZero();
  for (int i = 0; i < 6; ++i) Q(i, i) = 1e-5 * (i + 1);
  Q(0, 5) = Q(5, 0) = 2e-6;
  const auto C = hmcl::obs::tangentToCov(Q, D);
  const auto back = hmcl::pf::covToTangent(C, D);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(back(i, j), Q(i, j), 1e-15);
}

TEST(OdometryCov, IncrementCovarianceRecoveredFromReportedPoseCovariances)
{
  // S_k = Ad(D^-1) S_{k-1} Ad(D^-1)^T + Q: the increment's Q comes back
  mrpt::math::CMatrixDouble66 S0, Q;
  S0.setZero();
  Q.setZero();
  for (int i = 0; i < 6; ++i) S0(i, i) = 0.5 * (i + 1), Q(i, i) = 1e-6 * (i + 2);
  S0(0, 1) = S0(1, 0) = 0.1;
  const mrpt::poses::CPose3D D(0.3, -0.1, 0.05, 0.4, -0.1, 0.2);
  const Eigen::Matrix<double, 6, 6> A = H::adjoint(-D).asEigen();
  mrpt::math::CMatrixDouble66 S1;
  S1.asEigen() = A * S0.asEigen() * A.transpose() + Q.asEigen();
  bool repaired = true;
  const auto got = H::incrementCovTangent(S0, S1, D, 1e-12, &repaired);
  EXPECT_FALSE(repaired);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(got(i, j), Q(i, j), 1e-12);
  // Ad is the adjoint: T Exp(e) T^-1 = Exp(Ad(T) e) to first order (MRPT's exp is a
  // pseudo-exponential: its translation is not V(w) rho), so with |e| ~ 1e-5 the two agree
  // to ~1e-10 while a wrong Ad would be off by ~1e-5
  using SE3 = mrpt::poses::Lie::SE<3>;
  SE3::tangent_vector e;
  for (int i = 0; i < 6; ++i) e[i] = 1e-5 * (i + 1);
  const auto lhs = D + SE3::exp(e) + (-D);
  const Eigen::Matrix<double, 6, 1> ae = H::adjoint(D).asEigen() * e.asEigen();
  SE3::tangent_vector e2;
  for (int i = 0; i < 6; ++i) e2[i] = ae(i);
  const auto rhs = SE3::exp(e2);
  EXPECT_NEAR((lhs - rhs).norm(), 0, 5e-9);
  EXPECT_NEAR(lhs.yaw(), rhs.yaw(), 1e-9);
}

TEST(Generator, StreamCutBackIntoTheSameStepsIncrementsAndCovariances)
{
  // a short walk: six steps, one foot landing at each (crawl), odometry drifting
  std::vector<H::TEmulatedStep> steps;
  const int order[] = {-1, 3, 1, 2, 0, 3};
  for (int k = 0; k < 6; ++k)
  {
    H::TEmulatedStep e;
    e.t = 100 + 0.35 * k;
    e.truth = mrpt::poses::CPose3D(0.065 * k, 0, 0.45, 0.01 * k, 0, 0);
    e.odometry = mrpt::poses::CPose3D(0.066 * k, 0.001 * k, 0.45 + 0.001 * k, 0.012 * k, 0.001, 0);
    e.cov.setZero();
    for (int i = 0; i < 6; ++i) e.cov(i, i) = 1e-6 * (i + 1) * (k > 0);
    e.feet.touchdownFoot = int8_t(order[k]);
    for (int f = 0; f < 4; ++f)
    {
      auto& fs = e.feet.feet[std::size_t(f)];
      fs.position = {f < 2 ? 0.34f : -0.34f, f % 2 ? -0.25f : 0.25f, -0.45f + 0.001f * float(k)};
      fs.contact = true;
      fs.force = {0, 0, 80};
    }
    if (order[k] >= 0)
      for (int i = 0; i < 120; ++i)
        e.feet.touchdownSignal.push_back({float(k), float(i), 0, 0, 0, 0});
    steps.push_back(e);
  }
  H::TStreamOptions so;
  H::StateStreamGenerator gen(steps, so);
  H::TSegmenterOptions o;
  H::TouchdownSegmenter seg(o);
  std::vector<H::TLiveStep> got;
  P::Message m;
  std::size_t k = 0;
  while (gen.next(m, k))
  {
    if (const auto* s = std::get_if<P::StateMsg>(&m.body))
      seg.addState(m.header.stamp_ns, *s, got);
    else if (const auto* mo = std::get_if<P::MocapMsg>(&m.body))
      seg.addMocap(m.header.stamp_ns, *mo);
  }
  ASSERT_EQ(got.size(), steps.size());
  for (std::size_t i = 0; i < steps.size(); ++i)
  {
    const auto fc = got[i].sf->getObservationByClass<hmcl::obs::CObservationFootContacts>();
    EXPECT_EQ(fc->touchdownFoot, steps[i].feet.touchdownFoot) << i;
    for (int f = 0; f < 4; ++f)
    {
      EXPECT_NEAR(fc->feet[std::size_t(f)].position.z,
                  steps[i].feet.feet[std::size_t(f)].position.z, 1e-6);
      EXPECT_TRUE(fc->feet[std::size_t(f)].contact);
    }
    const auto mv = got[i].acts->getActionByClass<mrpt::obs::CActionRobotMovement3D>();
    const auto expected =
        i == 0 ? mrpt::poses::CPose3D() : steps[i].odometry - steps[i - 1].odometry;
    EXPECT_NEAR((mv->poseChange.mean - expected).norm(), 0, 1e-9) << i;
    EXPECT_NEAR(std::abs(mv->poseChange.mean.yaw() - expected.yaw()), 0, 1e-9) << i;
    if (i > 0)
    {
      for (int a = 0; a < 6; ++a)
        for (int b = 0; b < 6; ++b)
          EXPECT_NEAR(mv->poseChange.cov(a, b), steps[i].cov(a, b), 1e-12) << i << " " << a << b;
    }
    // the ground truth of the step: the MOCAP pose of the standing robot
    bool gt = false;
    for (const auto& o2 : *got[i].sf)
      if (auto rp = std::dynamic_pointer_cast<mrpt::obs::CObservationRobotPose>(o2))
        if (rp->sensorLabel == "ground_truth")
        {
          gt = true;
          EXPECT_NEAR((rp->pose.mean - steps[i].truth).norm(), 0, 1e-9);
        }
    EXPECT_TRUE(gt) << i;
  }
  // each touchdown's signal came back (complete when it ended before lift-off, in the order
  // the feet lifted)
  EXPECT_GE(seg.counters().signals, 1u);
  for (const auto& s : got)
  {
    const auto fc = s.sf->getObservationByClass<hmcl::obs::CObservationFootContacts>();
    if (fc->touchdownSignal.empty()) continue;
    const int src = int(fc->touchdownSignal.front()[0]);
    ASSERT_GT(src, 0);
    EXPECT_EQ(fc->signalFoot, order[src]);
    for (std::size_t i = 0; i < std::min<std::size_t>(120, fc->touchdownSignal.size()); ++i)
      EXPECT_EQ(fc->touchdownSignal[i][1], float(i));
  }
}

TEST(Segmenter, AClockThatGoesBackOrJumpsAheadRestartsTheTimeline)
{
  H::TSegmenterOptions o;
  H::TouchdownSegmenter seg(o);
  std::vector<H::TLiveStep> steps;
  P::StateMsg s;
  for (auto& f : s.feet) f.contact = P::Contact::Standing, f.ft_valid = true;
  auto walk = [&](double t0, int n, double x0)
  {
    // foot 0 lands at t0 + 0.1 s; the odometry moves 0.1 m/s
    for (int i = 0; i < n; ++i)
    {
      const double t = t0 + i / kRate;
      s.feet[0].contact = i < 40 ? P::Contact::None : P::Contact::Standing;
      s.pose = H::toPose7(mrpt::poses::CPose3D(x0 + 0.1 * (t - t0), 0, 0.5, 0, 0, 0));
      seg.addState(ns(t), s, steps);
    }
  };
  walk(100, 200, 0);
  ASSERT_EQ(steps.size(), 2u);  // start, touchdown
  // the sender restarts with its clock from 0 (and the odometry from elsewhere)
  walk(0, 200, 50);
  EXPECT_EQ(seg.counters().stale_states, 40u);
  EXPECT_EQ(seg.counters().timeline_resets, 1u);
  ASSERT_EQ(steps.size(), 3u);  // the touchdown after the restart
  const auto mv = steps.back().acts->getActionByClass<mrpt::obs::CActionRobotMovement3D>();
  EXPECT_EQ(mv->poseChange.mean.norm(), 0.0);  // no increment across the break
  // a jump ahead of more than max_gap_s: the same
  walk(1000, 200, 60);
  EXPECT_EQ(seg.counters().timeline_resets, 2u);
  ASSERT_EQ(steps.size(), 4u);
  // stamps as MRPT time points: integer arithmetic, as MRPT's fromDouble to a tick
  const int64_t t = 1600000000123456700;
  const auto a = H::TouchdownSegmenter::clockOf(t);
  const auto b = mrpt::Clock::fromDouble(1e-9 * double(t));
  EXPECT_LE(std::abs((a - b).count()), 3);
  EXPECT_NEAR(mrpt::Clock::toDouble(a), 1600000000.1234567, 1e-6);
}

TEST(Segmenter, IncrementsOutOfRangeGetTheModelsCovarianceNotNaN)
{
  // finite poses and covariances the decoder passes, too large to difference: the steps stay
  // valid (finite, non-negative variances) and are counted
  H::TouchdownSegmenter seg(H::TSegmenterOptions{});
  std::vector<H::TLiveStep> steps;
  P::StateMsg s;
  for (auto& f : s.feet) f.contact = P::Contact::Standing;
  s.has_cov = true;
  for (std::size_t i = 0, r = 0; r < 6; ++r)
    for (std::size_t c = r; c < 6; ++c, ++i) s.cov[i] = r == c ? 1e-6 : 0;
  for (int k = 0; k < 3; ++k)  // three touchdowns of foot 0
    for (int i = 0; i < 80; ++i)
    {
      const double t = 10.0 * k + i / kRate;
      s.feet[0].contact = i < 40 ? P::Contact::None : P::Contact::Standing;
      s.pose.x = k == 1 ? -6.9e274 : 0.1 * k;  // the second touchdown's odometry far out
      s.cov[0] = k == 2 ? -1.7e44 : 1e-6;      // the third's covariance has a negative variance
      seg.addState(ns(t), s, steps);
    }
  ASSERT_EQ(steps.size(), 4u);  // start and three touchdowns
  EXPECT_GE(seg.counters().invalid_increments, 2u);
  for (const auto& st : steps)
  {
    const auto mv = st.acts->getActionByClass<mrpt::obs::CActionRobotMovement3D>();
    const auto& m = mv->poseChange.mean;
    for (double v : {m.x(), m.y(), m.z(), m.yaw(), m.pitch(), m.roll()})
      EXPECT_TRUE(std::isfinite(v));
    for (int i = 0; i < 6; ++i)
    {
      EXPECT_GE(mv->poseChange.cov(i, i), 0.0);
      for (int j = 0; j < 6; ++j) EXPECT_TRUE(std::isfinite(mv->poseChange.cov(i, j)));
    }
  }
}
