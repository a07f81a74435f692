// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <hmcl/kernels/kernels.h>
#include <hmcl/maps/CElevationGridMap.h>
#include <hmcl/maps/CTerrainClassGridMap.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/obs/CObservationTerrainClass.h>
#include <hmcl/pf/CHapticLocalizer.h>
#include <mrpt/obs/CActionRobotMovement3D.h>

#include <algorithm>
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

/** No map: 20k particles at the origin (all vertical components sampled, no extra noise)
 *  after one prediction with `acts`. */
void predictFromOrigin(hmcl::pf::CHapticPF& pdf, uint32_t seed,
                       const mrpt::obs::CActionCollection& acts)
{
  pdf.seed(seed);
  pdf.motion.vertical = hmcl::pf::TMotionModelOptions::VerticalModel::Sampled;
  pdf.motion.extra_std_rollpitch_deg = 0;
  mrpt::math::CMatrixDouble66 zero;
  zero.setIdentity();
  zero *= 1e-18;
  pdf.resetGaussian(mrpt::poses::CPose3D(), zero, 20000);
  mrpt::bayes::CParticleFilter::TParticleFilterOptions o;
  pdf.prediction_and_update(&acts, nullptr, o);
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

TEST(HapticPF, NormalizedWeightsAreWhatMRPTExpects)
{
  // normalizeWeights() leaves the subtraction to the next step (a pending shift): the
  // weights MRPT reads (getW), the returned max and ratio, a second call and setW must be
  // those of a normalization in place
  auto map = std::make_shared<CElevationGridMap>(-5.0, -5.0, 0.02, 501, 501, 0.0f);
  for (std::size_t iy = 0; iy < 501; ++iy)
    for (std::size_t ix = 0; ix < 501; ++ix)
      map->cell(ix, iy) =
          float(0.1 * std::sin(0.02 * double(ix)) + 0.05 * std::cos(0.03 * double(iy)));
  hmcl::pf::CHapticPF pdf;
  pdf.map = map.get();
  pdf.seed(8);
  mrpt::math::CMatrixDouble66 cov;
  cov.setIdentity();
  cov *= 0.01;
  pdf.resetGaussian(mrpt::poses::CPose3D(0, 0, 0.5, 0, 0, 0), cov, 3000);
  mrpt::obs::CSensoryFrame sf;
  sf.insert(standingFeet());
  const auto acts = motion(mrpt::poses::CPose3D(0.05, 0, 0, 0, 0, 0), 0.005, 0.003, 0.1);
  mrpt::bayes::CParticleFilter::TParticleFilterOptions o;
  pdf.prediction_and_update(&acts, &sf, o);
  std::vector<double> before(pdf.size());
  for (std::size_t i = 0; i < pdf.size(); ++i) before[i] = pdf.getW(i);
  const double mx = *std::max_element(before.begin(), before.end());
  const double mn = *std::min_element(before.begin(), before.end());
  ASSERT_LT(mn, mx);
  double outMax = 0;
  EXPECT_DOUBLE_EQ(pdf.normalizeWeights(&outMax), std::exp(mx - mn));
  EXPECT_EQ(outMax, mx);
  for (std::size_t i = 0; i < pdf.size(); ++i) ASSERT_EQ(pdf.getW(i), before[i] - mx);
  pdf.normalizeWeights(&outMax);
  EXPECT_EQ(outMax, 0.0);
  for (std::size_t i = 0; i < pdf.size(); ++i) ASSERT_EQ(pdf.getW(i), before[i] - mx);
  pdf.setW(3, -1.5);
  EXPECT_EQ(pdf.getW(3), -1.5);
  EXPECT_EQ(pdf.getW(4), before[4] - mx);
  EXPECT_EQ(pdf.logWeight(4), before[4] - mx);
}

TEST(NormalDraws, AreStandardNormalIndependentAndReproducible)
{
  // The prediction's N(0, 1) draws (hmcl::kernels::drawNormals): an odd count, so the
  // last block is partial and one draw of the output is past n.
  const std::size_t n = 200001, h = (n + 1) / 2;
  std::vector<float> z(n + 1), again(n + 2), other(n + 1);
  hmcl::kernels::drawNormals(7, n, z.data());
  // the same draws whatever the output's alignment
  hmcl::kernels::drawNormals(7, n, again.data() + 1);
  again.erase(again.begin());
  hmcl::kernels::drawNormals(8, n, other.data());
  EXPECT_EQ(z, again);
  EXPECT_NE(z, other);
  z.resize(n);
  const double dn = double(n);
  double m = 0, v = 0, tail = 0;
  for (float x : z)
  {
    ASSERT_TRUE(std::isfinite(x));
    m += x;
    tail += std::abs(x) > 3 ? 1 : 0;
  }
  m /= dn;
  for (float x : z) v += (x - m) * (x - m);
  v /= dn - 1;
  EXPECT_NEAR(m, 0.0, 4 / std::sqrt(dn));
  EXPECT_NEAR(v, 1.0, 4 * std::sqrt(2 / dn));
  // P(|z| > 3) = 0.0027, within 5 binomial standard deviations
  EXPECT_NEAR(tail / dn, 0.0027, 5 * std::sqrt(0.0027 / dn));
  // Kolmogorov-Smirnov against the normal CDF, at the 1 % level (1.63 / sqrt(n))
  std::vector<float> s = z;
  std::sort(s.begin(), s.end());
  double d = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    const double F = 0.5 * std::erfc(-double(s[i]) / std::sqrt(2.0));
    d = std::max({d, std::abs(F - double(i) / dn), std::abs(F - double(i + 1) / dn)});
  }
  EXPECT_LT(d, 1.63 / std::sqrt(dn));
  // uncorrelated: the two draws of a Box-Muller pair, neighbours (two generator lanes), and
  // draws 16 apart (one lane's successive outputs)
  const auto corr = [&](std::size_t a, std::size_t b, std::size_t len)
  {
    double c = 0;
    for (std::size_t i = 0; i < len; ++i) c += (z[a + i] - m) * (z[b + i] - m);
    return c / (double(len) * v);
  };
  const std::size_t len = h - 16;
  EXPECT_NEAR(corr(0, h, len), 0.0, 4 / std::sqrt(double(len)));
  EXPECT_NEAR(corr(0, 1, len), 0.0, 4 / std::sqrt(double(len)));
  EXPECT_NEAR(corr(0, 16, len), 0.0, 4 / std::sqrt(double(len)));
}

TEST(ModeCells, YawWithin1e7RadAndCellsAsTheirDefinition)
{
  // the modes' search kernel against atan2 and floor, over every yaw and both sides of the
  // grid's edges; weights under wMin mark no cell
  constexpr std::size_t n = 20001;
  hmcl::kernels::AlignedVector<double> f[7], logw(n), w(n), key(n), dx(n), dy(n), dt(n);
  for (auto& v : f) v.resize(n);
  hmcl::kernels::TModeGrid g;
  g.x0 = -1.0, g.y0 = 2.0, g.cxy = 0.25, g.nx = 8, g.ny = 5, g.nt = 12;
  for (std::size_t i = 0; i < n; ++i)
  {
    const double yaw = -M_PI + 2 * M_PI * double(i) / double(n - 1);
    const mrpt::poses::CPose3D p(-1.3 + 2.6 * double(i % 97) / 96, 1.8 + 1.6 * double(i % 89) / 88,
                                 0, yaw, 0.01 * double(i % 7), -0.02 * double(i % 5));
    mrpt::math::CQuaternionDouble q;
    p.getAsQuaternion(q);
    const double v[7] = {p.x(), p.y(), p.z(), q.r(), q.x(), q.y(), q.z()};
    for (int k = 0; k < 7; ++k) f[k][i] = v[k];
    logw[i] = i % 11 == 0 ? -40.0 : -double(i % 3);
  }
  const hmcl::kernels::TPoseSoA s{f[0].data(), f[1].data(), f[2].data(), f[3].data(),
                                  f[4].data(), f[5].data(), f[6].data()};
  hmcl::kernels::modeCells(g, n, logw.data(), 0.0, 1e-12, s, w.data(), key.data(), dx.data(),
                           dy.data(), dt.data());
  const double cyaw = 2 * M_PI / 12;
  std::size_t checked = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    EXPECT_DOUBLE_EQ(w[i], std::exp(logw[i]));
    if (i % 11 == 0)
    {
      EXPECT_LT(key[i], 0) << i;
      continue;
    }
    const double q0 = f[3][i], q1 = f[4][i], q2 = f[5][i], q3 = f[6][i];
    const double yaw = std::atan2(2 * (q0 * q3 + q1 * q2), 1 - 2 * (q2 * q2 + q3 * q3));
    const auto clampIdx = [](double v, uint64_t m)
    { return double(std::clamp<long>(long(std::floor(v)), 0, long(m) - 1)); };
    const double ix = clampIdx((f[0][i] - g.x0) / g.cxy, g.nx),
                 iy = clampIdx((f[1][i] - g.y0) / g.cxy, g.ny);
    const double it = double(long(key[i]) % 12);
    // the sector: atan2's, or its neighbour within 1e-7 rad of the border
    const double yawCentre = -M_PI + (it + 0.5) * cyaw;
    EXPECT_LE(std::abs(yaw - yawCentre), 0.5 * cyaw + 1e-7) << i;
    EXPECT_NEAR(dt[i], yaw - yawCentre, 1e-7) << i;
    EXPECT_EQ(double(long(key[i]) / 12), iy * 8 + ix) << i;
    EXPECT_NEAR(dx[i], f[0][i] - (g.x0 + (ix + 0.5) * g.cxy), 1e-12);
    EXPECT_NEAR(dy[i], f[1][i] - (g.y0 + (iy + 0.5) * g.cxy), 1e-12);
    ++checked;
  }
  EXPECT_GT(checked, n * 9 / 10);
}

TEST(HapticPF, MotionModelSampleMeanAndCovariance)
{
  // No map: prediction only. 20k particles from the origin, one increment.
  hmcl::pf::CHapticPF pdf;
  predictFromOrigin(pdf, 11,
                    motion(mrpt::poses::CPose3D(0.1, 0.02, 0.0, 0.05, 0, 0), 0.01, 0.005, 1.0));
  double mx = 0, my = 0, mz = 0, myaw = 0;
  for (std::size_t i = 0; i < pdf.size(); ++i)
  {
    const auto p = pdf.pose(i);
    mx += p.x();
    my += p.y();
    mz += p.z();
    myaw += p.yaw();
  }
  const double n = double(pdf.size());
  mx /= n, my /= n, mz /= n, myaw /= n;
  double vx = 0, vz = 0, vyaw = 0;
  for (std::size_t i = 0; i < pdf.size(); ++i)
  {
    const auto p = pdf.pose(i);
    vx += std::pow(p.x() - mx, 2);
    vz += std::pow(p.z() - mz, 2);
    vyaw += std::pow(p.yaw() - myaw, 2);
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

TEST(HapticPF, MotionNoiseStaysInTheOdometrysFrame)
{
  // The increment's covariance is MRPT's: of (x, y, z, yaw, pitch, roll) of the pose change,
  // in the frame before it. From the origin, after a 45 deg turn with very different x and y
  // noise, the particles' world x and y spread as that covariance says (x wide, y narrow,
  // uncorrelated), not rotated by the turn.
  mrpt::obs::CActionCollection acts;
  mrpt::obs::CActionRobotMovement3D mv;
  mv.poseChange.mean = mrpt::poses::CPose3D(0.1, 0.0, 0.0, M_PI / 4, 0, 0);
  mv.poseChange.cov.setZero();
  mv.poseChange.cov(0, 0) = 0.02 * 0.02;
  mv.poseChange.cov(1, 1) = 0.002 * 0.002;
  mv.poseChange.cov(2, 2) = 1e-8;
  mv.poseChange.cov(3, 3) = mv.poseChange.cov(4, 4) = mv.poseChange.cov(5, 5) = 1e-10;
  acts.insert(mv);
  hmcl::pf::CHapticPF pdf;
  predictFromOrigin(pdf, 12, acts);
  const double n = double(pdf.size());
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < pdf.size(); ++i) mx += pdf.pose(i).x(), my += pdf.pose(i).y();
  mx /= n, my /= n;
  double vx = 0, vy = 0, cxy = 0;
  for (std::size_t i = 0; i < pdf.size(); ++i)
  {
    const double dx = pdf.pose(i).x() - mx, dy = pdf.pose(i).y() - my;
    vx += dx * dx, vy += dy * dy, cxy += dx * dy;
  }
  EXPECT_NEAR(std::sqrt(vx / n), 0.02, 0.03 * 0.02);
  EXPECT_NEAR(std::sqrt(vy / n), 0.002, 0.03 * 0.002);
  EXPECT_NEAR(cxy / n / (0.02 * 0.002), 0.0, 0.05);  // correlation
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

TEST(LineageStore, CollectKeepsEveryLiveAncestryAndDropsTheRest)
{
  using hmcl::pf::LineageStore;
  LineageStore s;
  // two roots; root a has children a1, a2; a1 has a11; root b has b1
  using P = mrpt::poses::CPose3D;
  const auto a = s.add(P(1, 0, 0, 0, 0, 0), 0, LineageStore::kNone);
  const auto b = s.add(P(2, 0, 0, 0, 0, 0), 0, LineageStore::kNone);
  const auto a1 = s.add(P(1, 1, 0, 0.3, 0, 0), 1, a);
  const auto a2 = s.add(P(1, 2, 0, 0, 0, 0), 1, a);
  const auto b1 = s.add(P(2, 1, 0, 0, 0, 0), 1, b);
  const auto a11 = s.add(P(1, 1, 1, 0, 0.2, -0.1), 2, a1);
  (void)a2;
  (void)b1;
  // live: a11 twice (a resampled copy) -> keeps a, a1, a11 only
  LineageStore::Id live[2] = {a11, a11};
  EXPECT_EQ(s.collect(live, 2), 3u);
  EXPECT_EQ(live[0], live[1]);
  const auto t = s.trace(live[0]);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_FLOAT_EQ(float(t[0].x), 1.f);
  EXPECT_FLOAT_EQ(float(t[1].y), 1.f);
  EXPECT_FLOAT_EQ(float(t[2].z), 1.f);
  EXPECT_NEAR(t[1].yaw, 0.3, 1e-6);
  EXPECT_NEAR(t[2].pitch, 0.2, 1e-6);
  EXPECT_NEAR(t[2].roll, -0.1, 1e-6);
  EXPECT_EQ(s.node(live[0]).step, 2u);
}

TEST(LineageStore, FilterMemoryFollowsTheAncestryNotParticlesTimesSteps)
{
  // 500 particles, 400 steps, resampling every step: the pool stays far below N x K
  // and every particle still has its whole trajectory.
  auto map = std::make_shared<CElevationGridMap>(-5.0, -5.0, 0.02, 501, 501, 0.0f);
  mrpt::obs::CSensoryFrame sf;
  sf.insert(standingFeet());
  auto opts = defaultOptions(500);
  opts.pf.BETA = 0.9;
  opts.estimate.lineage_lag = 0;  // the exact, collected store
  // sampled z makes the weights differ, so resampling happens (on flat ground the
  // marginalized weights are all equal)
  opts.motion.vertical = hmcl::pf::TMotionModelOptions::VerticalModel::Sampled;
  CHapticLocalizer loc(opts, map, 5);
  loc.initialize(mrpt::poses::CPose3D(0, 0, 0.45, 0, 0, 0));
  for (int k = 0; k < 400; ++k)
    loc.step(motion(mrpt::poses::CPose3D(0.01, 0, 0, 0, 0, 0), 0.002, 0.002, 0.05), sf);
  const auto& pf = loc.particles();
  // live ancestry at the last collection, and the pool (live + garbage since then)
  EXPECT_LT(pf.lineage().keptAtLastCollect(), std::size_t(500 * 400 / 10));
  EXPECT_LE(pf.lineage().size(), 2 * pf.lineage().keptAtLastCollect() + 5 * 500);
  for (std::size_t i = 0; i < pf.size(); ++i) ASSERT_EQ(pf.trajectory(i).size(), 401u);
  EXPECT_EQ(loc.bestTrajectory().size(), 401u);
}

TEST(HapticLocalizer, SameSeedSameTrajectoryWhateverTheThreadCount)
{
  // a sloped class map (tiles of 4 classes) with a class estimate at each step, so weights
  // differ, resampling happens and the threads share the class memo; 3000 particles =
  // 3 chunks
  auto map = std::make_shared<hmcl::maps::CTerrainClassGridMap>(
      -5.0, -5.0, 0.02, 501, 501, std::vector<std::string>{"a", "b", "c", "d"});
  std::vector<uint8_t> cls(501 * 501);
  for (std::size_t iy = 0; iy < 501; ++iy)
    for (std::size_t ix = 0; ix < 501; ++ix)
    {
      map->cell(ix, iy) =
          float(0.1 * std::sin(0.02 * double(ix)) + 0.05 * std::cos(0.03 * double(iy)));
      cls[iy * 501 + ix] = uint8_t((ix / 15 + 2 * (iy / 15)) % 4);
    }
  map->setClassLayer(cls);
  map->classOptions.mode = hmcl::maps::HapticMode::GeometryClass;
  mrpt::obs::CSensoryFrame sf;
  sf.insert(standingFeet());
  auto tc = hmcl::obs::CObservationTerrainClass::Create();
  tc->classNames = map->classes();
  tc->probabilities[0] = {0.1f, 0.6f, 0.2f, 0.1f};
  tc->footPositions[0] = standingFeet()->feet[0].position;
  sf.insert(tc);
  int resampled = 0;
  auto run = [&](int threads)
  {
    auto opts = defaultOptions(3000);
    opts.threads = threads;
    CHapticLocalizer loc(opts, map, 9);
    loc.initialize(mrpt::poses::CPose3D(0, 0, 0.5, 0, 0, 0));
    std::vector<double> out;
    for (int k = 0; k < 30; ++k)
    {
      const auto r =
          loc.step(motion(mrpt::poses::CPose3D(0.05, 0, 0, 0, 0, 0), 0.005, 0.003, 0.1), sf);
      out.insert(out.end(), {r.estimate.x(), r.estimate.y(), r.estimate.z(), r.ess});
      resampled += r.resampled;
    }
    return out;
  };
  const auto one = run(1), two = run(2), three = run(3);
  EXPECT_GT(resampled, 0);
  EXPECT_EQ(one, two);
  EXPECT_EQ(one, three);
}

TEST(LineageWindow, StepsWithoutResamplingAreSkippedExactly)
{
  // A ring told which steps kept every particle its own parent (the walk back along the
  // ancestry then skips them) and one not told, against the ancestry computed here from
  // every step's parents: node (k, i) stores x = k, y = i. Step 0 and every 7th step
  // permute the parents; the others keep them.
  const std::size_t n = 50, lag = 12, steps = 60;
  hmcl::pf::LineageWindow told, plain;
  told.reset(lag, n);
  plain.reset(lag, n);
  std::vector<std::vector<uint32_t>> parents(steps, std::vector<uint32_t>(n));
  std::vector<std::size_t> best(steps);
  for (std::size_t k = 0; k < steps; ++k)
  {
    const bool own = k % 7 != 0;
    for (std::size_t i = 0; i < n; ++i) parents[k][i] = uint32_t(own ? i : (i * 13 + k) % n);
    for (auto* w : {&told, &plain})
    {
      auto* s = w->open(n);
      for (std::size_t i = 0; i < n; ++i) s[i] = {float(k), float(i), 0, 1, 0, 0, 0, parents[k][i]};
    }
    best[k] = (k * 5) % n;
    told.commit(best[k], own);
    plain.commit(best[k], false);
  }
  // the index at step j of the ancestor of particle a at step k
  const auto ancestor = [&](std::size_t a, std::size_t k, std::size_t j)
  {
    for (; k > j; --k) a = parents[k][a];
    return a;
  };
  for (std::size_t i = 0; i < n; ++i)
  {
    const auto a = told.trace(i), b = plain.trace(i);
    ASSERT_EQ(a.size(), steps);
    ASSERT_EQ(b.size(), steps);
    for (std::size_t j = 0; j < steps; ++j)
    {
      // a step older than the lag was kept along the best particle of the step it left at
      const std::size_t want =
          j + lag < steps ? ancestor(best[j + lag], j + lag, j) : ancestor(i, steps - 1, j);
      EXPECT_EQ(a[j].x, double(j));
      EXPECT_EQ(a[j].y, double(want)) << "told: particle " << i << " step " << j;
      EXPECT_EQ(b[j].y, double(want)) << "plain: particle " << i << " step " << j;
    }
  }
}

TEST(LineageWindow, FixedLagKeepsRecentBranchesAndOneTrunk)
{
  // no resampling (flat map, equal weights): without a lag every particle keeps its whole
  // chain in the exact store; with a lag of 20 steps the ring holds N x 21 nodes plus one
  // trunk node per older step, and X*_k is still complete
  auto map = std::make_shared<CElevationGridMap>(-5.0, -5.0, 0.02, 501, 501, 0.0f);
  mrpt::obs::CSensoryFrame sf;
  sf.insert(standingFeet());
  auto run = [&](int lag)
  {
    auto opts = defaultOptions(300);
    opts.estimate.lineage_lag = lag;
    CHapticLocalizer loc(opts, map, 4);
    loc.initialize(mrpt::poses::CPose3D(0, 0, 0.45, 0, 0, 0));
    for (int k = 0; k < 300; ++k)
      loc.step(motion(mrpt::poses::CPose3D(0.01, 0, 0, 0, 0, 0), 0.002, 0.002, 0.05), sf);
    EXPECT_EQ(loc.bestTrajectory().size(), 301u);
    for (std::size_t i = 0; i < loc.particles().size(); ++i)
      EXPECT_EQ(loc.particles().trajectory(i).size(), 301u);
    return loc.particles().lineageNodes();
  };
  const auto exact = run(0), lagged = run(20);
  EXPECT_GE(exact, std::size_t(300 * 301));   // every chain whole: nothing to collect
  EXPECT_LT(lagged, std::size_t(300 * 100));  // 300 x 21 + 280 trunk nodes
}

TEST(LineageWindow, SameTrajectoriesAsTheExactStoreWhileWithinTheLag)
{
  // resampling every step on a sloped map: with a ring longer than the run, every
  // particle's trajectory equals the exact store's node for node; with a short ring, the
  // last `lag` steps still do, and the trunk holds one pose per older step
  auto map = std::make_shared<CElevationGridMap>(-5.0, -5.0, 0.02, 501, 501, 0.0f);
  for (std::size_t iy = 0; iy < 501; ++iy)
    for (std::size_t ix = 0; ix < 501; ++ix)
      map->cell(ix, iy) = float(0.1 * std::sin(0.03 * double(ix)) * std::cos(0.02 * double(iy)));
  mrpt::obs::CSensoryFrame sf;
  sf.insert(standingFeet());
  auto run = [&](int lag)
  {
    auto opts = defaultOptions(400);
    opts.pf.BETA = 0.9;
    opts.estimate.lineage_lag = lag;
    auto loc = std::make_unique<CHapticLocalizer>(opts, map, 6);
    loc->initialize(mrpt::poses::CPose3D(0, 0, 0.5, 0, 0, 0));
    for (int k = 0; k < 60; ++k)
      loc->step(motion(mrpt::poses::CPose3D(0.03, 0, 0, 0, 0, 0), 0.004, 0.003, 0.1), sf);
    return loc;
  };
  const auto exact = run(0), ring = run(1000), shortRing = run(10);
  int resampled = 0;
  ASSERT_EQ(exact->particles().size(), ring->particles().size());
  for (std::size_t i = 0; i < exact->particles().size(); ++i)
  {
    const auto a = exact->particles().trajectory(i), b = ring->particles().trajectory(i),
               c = shortRing->particles().trajectory(i);
    ASSERT_EQ(a.size(), 61u);
    ASSERT_EQ(b.size(), 61u);
    ASSERT_EQ(c.size(), 61u);
    for (std::size_t k = 0; k < a.size(); ++k)
    {
      ASSERT_EQ(a[k].x, b[k].x) << "particle " << i << ", step " << k;
      ASSERT_EQ(a[k].yaw, b[k].yaw);
      if (k >= 50)
      {
        ASSERT_EQ(a[k].x, c[k].x) << "particle " << i << ", step " << k;
      }
    }
    resampled += a[30].x != exact->particles().trajectory(0)[30].x;
  }
  EXPECT_EQ(shortRing->particles().lineageWindow().lag(), 11u);
  EXPECT_LT(shortRing->particles().lineageNodes(), std::size_t(400 * 11 + 61));
  EXPECT_GT(resampled, 0);  // the particles do not all share one history
}
