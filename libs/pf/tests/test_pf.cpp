// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <hmcl/maps/CElevationGridMap.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/pf/CHapticLocalizer.h>
#include <mrpt/obs/CActionRobotMovement3D.h>

#include <cmath>

using hmcl::maps::CElevationGridMap;
using hmcl::obs::CObservationFootContacts;
using hmcl::pf::CHapticLocalizer;
using hmcl::pf::TLocalizerOptions;

namespace
{
/** Four feet 0.45 m below the base at (+-0.34, +-0.25). */
CObservationFootContacts::Ptr standingFeet()
{
  auto o = CObservationFootContacts::Create();
  const double sx[4] = {1, 1, -1, -1}, sy[4] = {1, -1, 1, -1};
  for (int f = 0; f < 4; ++f)
  {
    o->feet[f].position = {float(0.34 * sx[f]), float(0.25 * sy[f]), -0.45f};
    o->feet[f].contact = true;
  }
  return o;
}

mrpt::obs::CActionCollection motion(const mrpt::poses::CPose3D& d, double sxy, double sz,
                                    double syawDeg)
{
  mrpt::obs::CActionCollection acts;
  mrpt::obs::CActionRobotMovement3D mv;
  mv.poseChange.mean = d;
  mv.poseChange.cov.setZero();
  mv.poseChange.cov(0, 0) = mv.poseChange.cov(1, 1) = sxy * sxy;
  mv.poseChange.cov(2, 2) = sz * sz;
  mv.poseChange.cov(3, 3) = std::pow(syawDeg * M_PI / 180, 2);
  mv.poseChange.cov(4, 4) = mv.poseChange.cov(5, 5) = std::pow(0.05 * M_PI / 180, 2);
  acts.insert(mv);
  return acts;
}

TLocalizerOptions defaultOptions(int n)
{
  TLocalizerOptions o;
  o.pf.sampleSize = n;
  o.pf.BETA = 0.5;
  o.pf.resamplingMethod = mrpt::bayes::CParticleFilter::prSystematic;
  return o;
}
}  // namespace

TEST(HapticLocalizer, FlatGroundKeepsHorizontalSpread)
{
  auto map = std::make_shared<CElevationGridMap>(-5.0, -5.0, 0.02, 501, 501, 0.0f);
  CHapticLocalizer loc(defaultOptions(2000), map, 3);
  loc.initialize(mrpt::poses::CPose3D(0, 0, 0.45, 0, 0, 0));
  mrpt::obs::CSensoryFrame sf;
  sf.insert(standingFeet());
  hmcl::pf::TStepResult r;
  for (int k = 0; k < 60; ++k) r = loc.step(motion(mrpt::poses::CPose3D(), 0.006, 0.006, 0.15), sf);
  // Flat ground says nothing about x, y: the 20 cm prior spread must not collapse.
  EXPECT_GT(r.std_xy, 0.15);
  EXPECT_NEAR(r.mean.z(), 0.45, 0.01);
}

TEST(HapticPF, MarginalizedVerticalWeightIsTheSameForEqualPoses)
{
  // Flat map, perfect feet, particles that differ only in the prediction noise of their
  // vertical components: with those marginalized, every particle gets the same weight.
  auto map = std::make_shared<CElevationGridMap>(-5.0, -5.0, 0.02, 501, 501, 0.0f);
  hmcl::pf::CHapticPF pdf;
  pdf.map = map.get();
  pdf.seed(5);
  mrpt::math::CMatrixDouble66 tiny;
  tiny.setIdentity();
  tiny *= 1e-16;
  pdf.resetGaussian(mrpt::poses::CPose3D(0, 0, 0.46, 0, 0.01, -0.01), tiny, 500);
  mrpt::obs::CSensoryFrame sf;
  sf.insert(standingFeet());
  auto acts = motion(mrpt::poses::CPose3D(), 0.0, 0.02, 0.0);
  mrpt::bayes::CParticleFilter::TParticleFilterOptions o;
  pdf.prediction_and_update(&acts, &sf, o);
  double lo = 1e9, hi = -1e9;
  for (std::size_t i = 0; i < pdf.particlesCount(); ++i)
  {
    lo = std::min(lo, pdf.getW(i));
    hi = std::max(hi, pdf.getW(i));
  }
  EXPECT_LT(hi - lo, 0.05);
}

TEST(HapticPF, MotionModelSampleMeanAndCovariance)
{
  // No map: prediction only. 20k particles from the origin, one increment.
  hmcl::pf::CHapticPF pdf;
  pdf.seed(11);
  pdf.motion.vertical = hmcl::pf::TMotionModelOptions::VerticalModel::Sampled;
  pdf.motion.extra_std_rollpitch_deg = 0;
  mrpt::math::CMatrixDouble66 zero;
  zero.setIdentity();
  zero *= 1e-18;
  pdf.resetGaussian(mrpt::poses::CPose3D(), zero, 20000);
  const mrpt::poses::CPose3D d(0.1, 0.02, 0.0, 0.05, 0, 0);
  auto acts = motion(d, 0.01, 0.005, 1.0);
  mrpt::bayes::CParticleFilter::TParticleFilterOptions o;
  pdf.prediction_and_update(&acts, nullptr, o);
  double mx = 0, my = 0, mz = 0, myaw = 0;
  for (const auto& p : pdf.m_particles)
  {
    mx += p.d.pose.x();
    my += p.d.pose.y();
    mz += p.d.pose.z();
    myaw += p.d.pose.yaw();
  }
  const double n = double(pdf.m_particles.size());
  mx /= n, my /= n, mz /= n, myaw /= n;
  double vx = 0, vz = 0, vyaw = 0;
  for (const auto& p : pdf.m_particles)
  {
    vx += std::pow(p.d.pose.x() - mx, 2);
    vz += std::pow(p.d.pose.z() - mz, 2);
    vyaw += std::pow(p.d.pose.yaw() - myaw, 2);
  }
  // Mean within 4 standard errors, std within 3 % (20k samples: ~0.5 % std error).
  EXPECT_NEAR(mx, 0.1, 4 * 0.01 / std::sqrt(n));
  EXPECT_NEAR(my, 0.02, 4 * 0.01 / std::sqrt(n));
  EXPECT_NEAR(mz, 0.0, 4 * 0.005 / std::sqrt(n));
  EXPECT_NEAR(myaw, 0.05, 4 * (M_PI / 180) / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(vx / n), 0.01, 0.03 * 0.01);
  EXPECT_NEAR(std::sqrt(vz / n), 0.005, 0.03 * 0.005);
  EXPECT_NEAR(std::sqrt(vyaw / n), M_PI / 180, 0.03 * M_PI / 180);
}

TEST(HapticLocalizer, ResamplesOnlyWhenEssFallsBelowBeta)
{
  auto map = std::make_shared<CElevationGridMap>(-5.0, -5.0, 0.02, 501, 501, 0.0f);
  mrpt::obs::CSensoryFrame sf;
  sf.insert(standingFeet());
  for (double beta : {0.0, 1.0})
  {
    auto opts = defaultOptions(500);
    opts.pf.BETA = beta;
    // sampled vertical components with a 5 cm prior: the weights are far from uniform
    opts.motion.vertical = hmcl::pf::TMotionModelOptions::VerticalModel::Sampled;
    opts.init.std_z = 0.05;
    CHapticLocalizer loc(opts, map, 1);
    loc.initialize(mrpt::poses::CPose3D(0, 0, 0.45, 0, 0, 0));
    const auto r = loc.step(motion(mrpt::poses::CPose3D(), 0.005, 0.005, 0.1), sf);
    EXPECT_EQ(r.resampled, beta > 0.5) << "beta " << beta << " ess " << r.ess;
    EXPECT_LT(r.ess, 0.5);
    // after a resampling all weights are equal
    if (r.resampled)
    {
      for (std::size_t i = 1; i < loc.particles().particlesCount(); ++i)
        EXPECT_DOUBLE_EQ(loc.particles().getW(i), loc.particles().getW(0));
    }
  }
}

TEST(HapticLocalizer, SameSeedSameTrajectory)
{
  auto map = std::make_shared<CElevationGridMap>(-5.0, -5.0, 0.02, 501, 501, 0.0f);
  for (std::size_t ix = 250; ix < 300; ++ix)
    for (std::size_t iy = 0; iy < 501; ++iy) map->cell(ix, iy) = 0.1f;  // a step to weigh
  mrpt::obs::CSensoryFrame sf;
  sf.insert(standingFeet());
  auto run = [&](uint32_t seed)
  {
    CHapticLocalizer loc(defaultOptions(300), map, seed);
    loc.initialize(mrpt::poses::CPose3D(0, 0, 0.45, 0, 0, 0));
    std::vector<mrpt::poses::CPose3D> out;
    for (int k = 0; k < 15; ++k)
      out.push_back(
          loc.step(motion(mrpt::poses::CPose3D(0.05, 0, 0, 0, 0, 0), 0.005, 0.003, 0.2), sf)
              .estimate);
    return out;
  };
  const auto a = run(4), b = run(4), c = run(5);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k].asString(), b[k].asString());
  EXPECT_NE(a.back().asString(), c.back().asString());
}

TEST(HapticLocalizer, BestTrajectoryHasOnePosePerStepAndSurvivesResampling)
{
  auto map = std::make_shared<CElevationGridMap>(-5.0, -5.0, 0.02, 501, 501, 0.0f);
  mrpt::obs::CSensoryFrame sf;
  sf.insert(standingFeet());
  auto opts = defaultOptions(200);
  opts.pf.BETA = 1.0;  // resample every step
  CHapticLocalizer loc(opts, map, 2);
  loc.initialize(mrpt::poses::CPose3D(0, 0, 0.45, 0, 0, 0));
  for (int k = 0; k < 40; ++k)
    loc.step(motion(mrpt::poses::CPose3D(0.05, 0, 0, 0, 0, 0), 0.002, 0.002, 0.05), sf);
  const auto traj = loc.bestTrajectory();
  ASSERT_EQ(traj.size(), 41u);
  // the ancestry is a walk of 0.05 m steps from the start
  EXPECT_NEAR(traj.back().x() - traj.front().x(), 40 * 0.05, 0.2);
  for (std::size_t k = 1; k < traj.size(); ++k)
    EXPECT_NEAR(traj[k].x() - traj[k - 1].x(), 0.05, 0.03);
}

TEST(HapticLocalizer, ZOnlyUpdateWhenSpreadIsLarge)
{
  auto map = std::make_shared<CElevationGridMap>(-5.0, -5.0, 0.02, 501, 501, 0.0f);
  mrpt::obs::CSensoryFrame sf;
  sf.insert(standingFeet());
  auto opts = defaultOptions(1000);
  opts.init.std_xy = 0.5;  // flat ground: the spread stays above 10 cm
  CHapticLocalizer loc(opts, map, 3);
  const mrpt::poses::CPose3D x0(1.0, 2.0, 0.40, 0.3, 0, 0);  // 5 cm too low
  loc.initialize(x0);
  const mrpt::poses::CPose3D d(0.05, 0, 0, 0, 0, 0);
  const auto r = loc.step(motion(d, 0.005, 0.005, 0.1), sf);
  ASSERT_TRUE(r.zonly);
  const auto expect = x0 + d;
  EXPECT_NEAR(r.estimate.x(), expect.x(), 1e-9);
  EXPECT_NEAR(r.estimate.y(), expect.y(), 1e-9);
  EXPECT_NEAR(r.estimate.yaw(), expect.yaw(), 1e-9);
  EXPECT_NEAR(r.estimate.z(), 0.45, 0.01);  // z corrected from the contacts
}
