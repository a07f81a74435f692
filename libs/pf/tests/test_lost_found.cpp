// SPDX-License-Identifier: BSD-3-Clause
// Global start, KLD-sampling, lost detection and recovery, the modes of the particle set, and
// the map interfaces the filter uses instead of map types.
#include <gtest/gtest.h>
#include <hmcl/common/ini.h>
#include <hmcl/maps/BatchLikelihood.h>
#include <hmcl/maps/CTerrainClassGridMap.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/obs/CObservationTerrainClass.h>
#include <hmcl/pf/CHapticLocalizer.h>
#include <mrpt/config/CConfigFileMemory.h>
#include <mrpt/maps/CMultiMetricMap.h>
#include <mrpt/math/distributions.h>
#include <mrpt/math/wrap2pi.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/random/RandomGenerators.h>

#include <cmath>
#include <functional>
#include <set>
#include <tuple>

using hmcl::maps::CTerrainClassGridMap;
using hmcl::obs::CObservationFootContacts;
using hmcl::obs::CObservationTerrainClass;

namespace
{
constexpr double kD2R = M_PI / 180;
const double kSx[4] = {1, 1, -1, -1}, kSy[4] = {1, -1, 1, -1};

/** A flat 8 m x 6 m course of 0.5 m tiles of 6 classes at random (seeded). */
std::shared_ptr<mrpt::maps::CMultiMetricMap> tiledCourse(
    hmcl::maps::HapticMode mode = hmcl::maps::HapticMode::GeometryClass)
{
  const std::vector<std::string> classes = {"a", "b", "c", "d", "e", "f"};
  auto m = CTerrainClassGridMap::Create(0.0, 0.0, 0.05, 161, 121, classes);
  mrpt::random::CRandomGenerator rng(11);
  std::vector<uint8_t> tileClass(16 * 12);
  for (auto& c : tileClass) c = uint8_t(rng.drawUniform32bit() % 6);
  std::vector<uint8_t> cls(161 * 121);
  for (std::size_t iy = 0; iy < 121; ++iy)
    for (std::size_t ix = 0; ix < 161; ++ix)
      cls[iy * 161 + ix] =
          tileClass[std::min<std::size_t>(11, iy / 10) * 16 + std::min<std::size_t>(15, ix / 10)];
  m->setClassLayer(cls);
  m->classOptions.mode = mode;
  auto mm = std::make_shared<mrpt::maps::CMultiMetricMap>();
  mm->maps.push_back(m);
  return mm;
}

/** One step's observations at `truth` on the flat course: four feet 0.45 m below the base,
 *  and the touchdown foot's class as a perfect classifier would give it. */
mrpt::obs::CSensoryFrame observe(const CTerrainClassGridMap& map, const mrpt::poses::CPose3D& truth,
                                 int foot)
{
  auto fc = CObservationFootContacts::Create();
  for (int f = 0; f < 4; ++f)
  {
    fc->feet[f].position = {float(0.34 * kSx[f]), float(0.25 * kSy[f]), -0.45f};
    fc->feet[f].contact = true;
  }
  auto tc = CObservationTerrainClass::Create();
  tc->classNames = map.classes();
  for (int f = 0; f < 4; ++f) tc->footPositions[f] = fc->feet[f].position;
  const auto w =
      truth.composePoint(mrpt::math::TPoint3D(0.34 * kSx[foot], 0.25 * kSy[foot], -0.45));
  const int c = map.classAt(w.x, w.y);
  tc->probabilities[std::size_t(foot)].assign(map.classes().size(), 0.0f);
  tc->probabilities[std::size_t(foot)][std::size_t(std::max(c, 0))] = 1.0f;
  mrpt::obs::CSensoryFrame sf;
  sf.insert(fc);
  sf.insert(tc);
  return sf;
}

mrpt::obs::CActionCollection odometry(const mrpt::poses::CPose3D& d)
{
  mrpt::obs::CActionCollection acts;
  mrpt::obs::CActionRobotMovement3D mv;
  mv.poseChange.mean = d;
  mv.poseChange.cov.setZero();
  mv.poseChange.cov(0, 0) = mv.poseChange.cov(1, 1) = std::pow(0.005, 2);
  mv.poseChange.cov(2, 2) = std::pow(0.002, 2);
  mv.poseChange.cov(3, 3) = std::pow(0.3 * kD2R, 2);
  mv.poseChange.cov(4, 4) = mv.poseChange.cov(5, 5) = std::pow(0.05 * kD2R, 2);
  acts.insert(mv);
  return acts;
}

hmcl::pf::TLocalizerOptions options(int n)
{
  hmcl::pf::TLocalizerOptions o;
  o.pf.sampleSize = n;
  o.pf.BETA = 0.5;
  o.pf.resamplingMethod = mrpt::bayes::CParticleFilter::prSystematic;
  return o;
}

/** Where the robot walks: forward, turning in place where a step would leave the inner box
 *  [x0, x1] x [y0, y1] or, carried out of it, take it farther from it; carried at step
 *  `kidnapAt` (if > 0) by (1.0, 0.5) m and 30 degrees, which the odometry does not see; a
 *  recovery burst forced at step `burstAt` (if > 0). */
struct TWalk
{
  double x0 = 1.5, x1 = 6.5, y0 = 1.5, y1 = 4.5;
  mrpt::poses::CPose3D start{2.0, 2.0, 0.45, 0, 0, 0};
  int kidnapAt = -1, burstAt = -1;
  bool globalStart = false;
  /** Called after every step with the step, its result and the true pose. */
  std::function<void(int, const hmcl::pf::TStepResult&, const mrpt::poses::CPose3D&)> onStep;
};

/** The robot walks `steps` steps of 6.5 cm as `w` says. Returns the x-y error of the
 *  estimate at each step; `estimates`, when given, gets the estimates. */
std::vector<double> walk(hmcl::pf::CHapticLocalizer& loc, const CTerrainClassGridMap& map,
                         int steps, const TWalk& w,
                         std::vector<mrpt::poses::CPose3D>* estimates = nullptr)
{
  mrpt::poses::CPose3D truth = w.start;
  const mrpt::poses::CPose3D d(0.065, 0, 0, 0, 0, 0);
  std::vector<double> err;
  for (int k = 0; k < steps; ++k)
  {
    const auto outside = [&w](const mrpt::poses::CPose3D& p)
    {
      return std::hypot(std::max({w.x0 - p.x(), p.x() - w.x1, 0.0}),
                        std::max({w.y0 - p.y(), p.y() - w.y1, 0.0}));
    };
    mrpt::poses::CPose3D step = d;
    const auto next = truth + d;
    if (outside(next) > 0 && outside(next) >= outside(truth))
      step = mrpt::poses::CPose3D(0, 0, 0, 0.3, 0, 0);
    truth = truth + step;
    if (k == w.kidnapAt && w.kidnapAt > 0)
      truth = mrpt::poses::CPose3D(truth.x() + 1.0, truth.y() + 0.5, truth.z(),
                                   mrpt::math::wrapToPi(truth.yaw() + 30 * kD2R), 0, 0);
    if (k == w.burstAt && w.burstAt > 0) loc.forceBurst();
    const auto sf = observe(map, truth, k % 4);
    if (k == 0 && w.globalStart)
      loc.initializeUniform(sf);
    else if (k == 0)
      loc.initialize(truth);
    const auto r = loc.step(odometry(step), sf);
    err.push_back(std::hypot(r.estimate.x() - truth.x(), r.estimate.y() - truth.y()));
    if (estimates) estimates->push_back(r.estimate);
    if (w.onStep) w.onStep(k, r, truth);
    if (getenv("HMCL_TEST_VERBOSE"))
      printf(
          "%d err %.2f std %.2f modes %zu l %.2f mean %.2f sd %.2f fast %.3f slow %.3f injected "
          "%zu n %zu rival %zu odds %.2f\n",
          k, err.back(), r.std_xy, r.hypotheses.size(), r.fit.logLik, r.fit.mean, r.fit.sd,
          r.fit.fast, r.fit.slow, r.fit.injected, r.particles, r.fit.rival, r.fit.rivalLogOdds);
  }
  return err;
}
}  // namespace

TEST(MapSet, FindsEveryInterfaceWithoutNamingAMapType)
{
  const auto mm = tiledCourse();
  const auto set = hmcl::maps::mapSet(mm.get());
  ASSERT_EQ(set.maps.size(), 1u);
  EXPECT_TRUE(set.maps[0].batch && set.maps[0].sampler);
  EXPECT_EQ(set.verticalMap, mm->maps[0].get());
  const auto e = set.extent();
  EXPECT_DOUBLE_EQ(e.x0, 0.0);
  EXPECT_DOUBLE_EQ(e.x1, 8.0);
  EXPECT_DOUBLE_EQ(e.y1, 6.0);
  // HL-C: the class map's heights are not weighed, so nothing marginalizes against it
  EXPECT_EQ(hmcl::maps::mapSet(tiledCourse(hmcl::maps::HapticMode::Class).get()).vertical, nullptr);
  EXPECT_TRUE(hmcl::maps::mapSet(nullptr).maps.empty());
}

TEST(PoseSampler, ClassProposalPutsTheFootOnItsClassWithTheRightDensity)
{
  const auto mm = tiledCourse();
  const auto& map = static_cast<const CTerrainClassGridMap&>(*mm->maps[0]);
  const auto sf = observe(map, mrpt::poses::CPose3D(3.1, 2.7, 0.45, 0.4, 0, 0), 1);
  const auto tc = sf.getObservationByClass<CObservationTerrainClass>();
  const int c = int(std::max_element(tc->probabilities[1].begin(), tc->probabilities[1].end()) -
                    tc->probabilities[1].begin());
  const std::size_t n = 4000;
  std::vector<double> x(n), y(n), yaw(n), logq(n);
  const hmcl::maps::TPoseRegion R{0, 8, 0, 6};
  ASSERT_TRUE(map.samplePoses(*tc, R, n, 5, x.data(), y.data(), yaw.data(), logq.data()));
  std::size_t onClass = 0;
  double areaC = 0;  // of class c, for the density
  for (std::size_t iy = 0; iy < map.sizeY(); ++iy)
    for (std::size_t ix = 0; ix < map.sizeX(); ++ix) areaC += map.classCell(ix, iy) == c;
  areaC *= 0.05 * 0.05;
  for (std::size_t i = 0; i < n; ++i)
  {
    const mrpt::poses::CPose3D p(x[i], y[i], 0.45, yaw[i], 0, 0);
    const auto f = p.composePoint(mrpt::math::TPoint3D(0.34, -0.25, -0.45));
    if (map.classAt(f.x, f.y) != c) continue;
    ++onClass;
    // q = (0.9 + 0.1 / 6) / area of class c / (2 pi) where the foot is on class c
    EXPECT_NEAR(logq[i], std::log((0.9 + 0.1 / 6) / areaC / (2 * M_PI)), 1e-6);
  }
  // 0.9 + 0.1 / 6 of the draws pick class c (and a pick of another class can land on c
  // only through a cell's rounding at its edge)
  EXPECT_NEAR(double(onClass) / double(n), 0.9 + 0.1 / 6, 0.02);
  // the same seed, the same draws
  std::vector<double> x2(n), y2(n), yaw2(n), logq2(n);
  map.samplePoses(*tc, R, n, 5, x2.data(), y2.data(), yaw2.data(), logq2.data());
  EXPECT_EQ(x, x2);
  EXPECT_EQ(logq, logq2);
  // the foot contacts: uniform over the known cells
  const auto fc = sf.getObservationByClass<CObservationFootContacts>();
  ASSERT_TRUE(map.samplePoses(*fc, R, n, 6, x.data(), y.data(), yaw.data(), logq.data()));
  for (std::size_t i = 0; i < n; ++i)
  {
    ASSERT_TRUE(x[i] >= 0 && x[i] <= 8 && y[i] >= 0 && y[i] <= 6);
    ASSERT_NEAR(logq[i], -std::log(48 * 2 * M_PI), 1e-9);
  }
}

TEST(Hypotheses, TwoClustersAreTwoModesWithTheirWeightsAndMoments)
{
  hmcl::pf::CHapticPF pf;
  mrpt::math::CMatrixDouble66 cov;
  cov.setIdentity();
  cov *= 1e-6;
  pf.resetGaussian(mrpt::poses::CPose3D(), cov, 1000);
  mrpt::random::CRandomGenerator rng(3);
  for (std::size_t i = 0; i < 1000; ++i)
  {
    const bool a = i < 700;
    const double cx = a ? 1.0 : 4.0, cy = a ? 1.0 : 2.0, cyaw = a ? 0.0 : M_PI / 2;
    pf.setParticle(
        i,
        mrpt::poses::CPose3D(cx + rng.drawGaussian1D(0, 0.03), cy + rng.drawGaussian1D(0, 0.03), 0,
                             cyaw + rng.drawGaussian1D(0, 0.02), 0, 0),
        0.0);
  }
  const auto h = pf.hypotheses();
  ASSERT_EQ(h.size(), 2u);
  EXPECT_NEAR(h[0].weight, 0.7, 1e-9);
  EXPECT_EQ(h[0].particles, 700u);
  EXPECT_NEAR(h[0].x, 1.0, 0.01);
  EXPECT_NEAR(h[0].y, 1.0, 0.01);
  EXPECT_NEAR(h[0].yaw, 0.0, 0.01);
  EXPECT_NEAR(h[1].x, 4.0, 0.01);
  EXPECT_NEAR(h[1].yaw, M_PI / 2, 0.01);
  EXPECT_NEAR(std::sqrt(h[0].cov(0, 0)), 0.03, 0.005);
  EXPECT_NEAR(std::sqrt(h[1].cov(2, 2)), 0.02, 0.004);
  // weights count: the second cluster 9 times heavier is the first mode
  for (std::size_t i = 700; i < 1000; ++i) pf.setParticle(i, pf.pose(i), std::log(9.0 * 7 / 3));
  const auto g = pf.hypotheses();
  ASSERT_EQ(g.size(), 2u);
  EXPECT_NEAR(g[0].weight, 0.9, 1e-9);
  EXPECT_NEAR(g[0].x, 4.0, 0.01);
  // a yaw cluster across +-180 degrees is one mode, its mean on the wrap
  for (std::size_t i = 0; i < 1000; ++i)
    pf.setParticle(i, mrpt::poses::CPose3D(2, 2, 0, M_PI + rng.drawGaussian1D(0, 0.05), 0, 0), 0.0);
  const auto w = pf.hypotheses();
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NEAR(std::abs(w[0].yaw), M_PI, 0.02);
  EXPECT_LT(std::sqrt(w[0].cov(2, 2)), 0.07);
}

TEST(Recovery, TheBurstsLocalPartIsDrawnAroundTheParticlesByWeight)
{
  hmcl::pf::CHapticPF pf;
  mrpt::math::CMatrixDouble66 cov;
  cov.setIdentity();
  cov *= 1e-10;
  pf.resetGaussian(mrpt::poses::CPose3D(), cov, 1000);
  // a cluster at (1, 1), yaw 0, and one at (4, 2), yaw 2.5, each particle 3 times heavier
  for (std::size_t i = 0; i < 1000; ++i)
    pf.setParticle(
        i,
        i < 500 ? mrpt::poses::CPose3D(1, 1, 0, 0, 0, 0) : mrpt::poses::CPose3D(4, 2, 0, 2.5, 0, 0),
        i < 500 ? 0.0 : std::log(3.0));
  const std::size_t n = 40000;
  std::vector<double> x(n), y(n), yaw(n), q(n, 1.0);
  pf.drawAround(n, 11, 0.2, 0.1, x.data(), y.data(), yaw.data(), q.data());
  std::size_t nb = 0;
  double sa = 0, sa2 = 0, sb = 0, sb2 = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    EXPECT_EQ(q[i], 0.0);
    if (x[i] > 2.5)
      ++nb, sb += yaw[i], sb2 += yaw[i] * yaw[i];
    else
      sa += x[i], sa2 += x[i] * x[i];
  }
  EXPECT_NEAR(double(nb) / n, 0.75, 0.005) << "drawn by weight";
  const double na = double(n - nb), ma = sa / na, mb = sb / double(nb);
  EXPECT_NEAR(ma, 1.0, 0.01);
  EXPECT_NEAR(std::sqrt(sa2 / na - ma * ma), 0.2, 0.01) << "moved by sxy";
  EXPECT_NEAR(mb, 2.5, 0.01);
  EXPECT_NEAR(std::sqrt(sb2 / double(nb) - mb * mb), 0.1, 0.005) << "turned by syaw";
  // its own stream: the same seed, the same draws; another seed, others
  std::vector<double> x2(n), y2(n), yaw2(n), q2(n);
  pf.drawAround(n, 11, 0.2, 0.1, x2.data(), y2.data(), yaw2.data(), q2.data());
  EXPECT_EQ(x, x2);
  pf.drawAround(n, 12, 0.2, 0.1, x2.data(), y2.data(), yaw2.data(), q2.data());
  EXPECT_NE(x, x2);
}

TEST(Hypotheses, AStridedSearchOfALargeCloudKeepsTheModesAndIgnoresTheThreadCount)
{
  // 200k particles, three clusters of 50 %, 30 % and 20 % of the weight (the last over
  // +-180 degrees): the search looks at every 7th (max_particles 32768), and its modes are
  // those of the whole cloud; 1 and 2 threads give the same numbers
  constexpr std::size_t N = 200000;
  std::vector<hmcl::pf::THypothesis> h[2];
  for (int threads = 1; threads <= 2; ++threads)
  {
    hmcl::pf::CHapticPF pf;
    pf.threads = threads;
    mrpt::math::CMatrixDouble66 cov;
    cov.setIdentity();
    cov *= 1e-6;
    pf.resetGaussian(mrpt::poses::CPose3D(), cov, N);
    mrpt::random::CRandomGenerator rng(5);
    for (std::size_t i = 0; i < N; ++i)
    {
      const int k = int(i % 10) < 5 ? 0 : (int(i % 10) < 8 ? 1 : 2);
      const double cx[3] = {1.0, 6.0, 3.0}, cy[3] = {1.0, 1.0, 5.0}, cyaw[3] = {0.3, -1.2, M_PI};
      pf.setParticle(i,
                     mrpt::poses::CPose3D(cx[k] + rng.drawGaussian1D(0, 0.05),
                                          cy[k] + rng.drawGaussian1D(0, 0.05), 0,
                                          cyaw[k] + rng.drawGaussian1D(0, 0.03), 0, 0),
                     0.0);
    }
    h[threads - 1] = pf.hypotheses();
  }
  ASSERT_EQ(h[0].size(), 3u);
  const double weight[3] = {0.5, 0.3, 0.2}, x[3] = {1.0, 6.0, 3.0}, yaw[3] = {0.3, -1.2, M_PI};
  for (int k = 0; k < 3; ++k)
  {
    EXPECT_NEAR(h[0][std::size_t(k)].weight, weight[k], 0.01) << k;
    EXPECT_NEAR(double(h[0][std::size_t(k)].particles), weight[k] * double(N), 0.01 * double(N));
    EXPECT_NEAR(h[0][std::size_t(k)].x, x[k], 0.005) << k;
    EXPECT_NEAR(std::abs(mrpt::math::wrapToPi(h[0][std::size_t(k)].yaw - yaw[k])), 0.0, 0.005);
    EXPECT_NEAR(std::sqrt(h[0][std::size_t(k)].cov(0, 0)), 0.05, 0.003) << k;
    EXPECT_NEAR(std::sqrt(h[0][std::size_t(k)].cov(2, 2)), 0.03, 0.002) << k;
  }
  ASSERT_EQ(h[1].size(), h[0].size());
  for (std::size_t k = 0; k < h[0].size(); ++k)
  {
    EXPECT_EQ(h[1][k].weight, h[0][k].weight);
    EXPECT_EQ(h[1][k].x, h[0][k].x);
    EXPECT_EQ(h[1][k].yaw, h[0][k].yaw);
    EXPECT_EQ(h[1][k].cov, h[0][k].cov);
  }
}

TEST(KldSampling, SystematicDrawGivesEachParticleItsShareOnAnyThreadCount)
{
  // 5000 particles (the last chunk partial), log-weights over 30 nats, the second chunk of
  // 1024 with no weight at all
  constexpr std::size_t N = 5000;
  mrpt::random::CRandomGenerator rng(5);
  std::vector<double> logw(N);
  for (std::size_t i = 0; i < N; ++i)
    logw[i] = i >= 1024 && i < 2048 ? -HUGE_VAL : rng.drawUniform(-30.0, 0.0);
  std::vector<long double> w(N);
  const double mx = *std::max_element(logw.begin(), logw.end());
  long double total = 0;
  for (std::size_t i = 0; i < N; ++i) total += (w[i] = std::exp((long double)(logw[i] - mx)));
  for (const std::size_t n : {std::size_t(3000), std::size_t(12345)})
  {
    std::vector<std::vector<std::size_t>> draws;
    for (int threads : {1, 2})
    {
      hmcl::pf::CHapticPF pf;
      pf.threads = threads;
      mrpt::math::CMatrixDouble66 cov;
      cov.setZero();
      pf.resetGaussian(mrpt::poses::CPose3D(), cov, N);
      for (std::size_t i = 0; i < N; ++i) pf.setParticle(i, pf.pose(i), logw[i]);
      draws.push_back(pf.systematicDraw(n, 0.37));
    }
    EXPECT_EQ(draws[0], draws[1]) << "1 and 2 threads";
    const auto& idx = draws[0];
    ASSERT_EQ(idx.size(), n);
    EXPECT_TRUE(std::is_sorted(idx.begin(), idx.end()));
    std::vector<std::size_t> copies(N, 0);
    for (std::size_t i : idx) ++copies[i];
    for (std::size_t i = 0; i < N; ++i)
    {
      const long double share = (long double)n * w[i] / total;
      EXPECT_GE(double(copies[i]), std::floor(double(share) - 1e-6)) << i;
      EXPECT_LE(double(copies[i]), std::ceil(double(share) + 1e-6)) << i;
    }
    EXPECT_EQ(
        std::count_if(idx.begin(), idx.end(), [](std::size_t i) { return i >= 1024 && i < 2048; }),
        0);
  }
  // no weight anywhere: evenly over all
  hmcl::pf::CHapticPF pf;
  mrpt::math::CMatrixDouble66 cov;
  cov.setZero();
  pf.resetGaussian(mrpt::poses::CPose3D(), cov, 100);
  for (std::size_t i = 0; i < 100; ++i) pf.setParticle(i, pf.pose(i), -HUGE_VAL);
  const auto& idx = pf.systematicDraw(50, 0.5);
  ASSERT_EQ(idx.size(), 50u);
  for (std::size_t k = 0; k < 50; ++k) EXPECT_EQ(idx[k], 2 * k + 1);
}

TEST(KldSampling, CountFollowsTheOccupiedBins)
{
  mrpt::slam::TKLDParams k;
  k.KLD_minSampleSize = 300;
  k.KLD_maxSampleSize = 1000000;
  const auto bound = [&](std::size_t bins)
  {
    return std::clamp(
        std::round(0.5 / k.KLD_epsilon * mrpt::math::chi2inv(1 - k.KLD_delta, unsigned(bins - 1))),
        double(k.KLD_minSampleSize), double(k.KLD_maxSampleSize));
  };
  const mrpt::obs::CActionCollection still = odometry(mrpt::poses::CPose3D());
  mrpt::bayes::CParticleFilter filter;
  filter.m_options.BETA = 1.0;  // resample whenever the weights differ at all
  filter.m_options.resamplingMethod = mrpt::bayes::CParticleFilter::prSystematic;
  // a compact cloud (one bin): down to the minimum
  {
    hmcl::pf::CHapticPF pf;
    pf.kld = k;
    mrpt::math::CMatrixDouble66 cov;
    cov.setIdentity();
    cov *= 1e-8;
    pf.resetGaussian(mrpt::poses::CPose3D(0.1, 0.1, 0, 0.01, 0, 0), cov, 20000);
    filter.executeOn(pf, &still, nullptr);
    EXPECT_EQ(pf.size(), 300u);
  }
  // a cloud over 6 m x 4 m and every yaw, weights almost equal: the systematic draw takes
  // almost every particle, so the count is the bound for about the particles' own bins
  hmcl::pf::CHapticPF pf;
  pf.kld = k;
  mrpt::math::CMatrixDouble66 cov;
  cov.setZero();
  pf.resetGaussian(mrpt::poses::CPose3D(), cov, 5000);
  mrpt::random::CRandomGenerator rng(9);
  std::set<std::tuple<long, long, long>> bins;
  for (std::size_t i = 0; i < 5000; ++i)
  {
    const mrpt::poses::CPose3D p(rng.drawUniform(0, 6), rng.drawUniform(0, 4), 0,
                                 rng.drawUniform(-M_PI, M_PI), 0, 0);
    pf.setParticle(i, p, rng.drawUniform(-1e-3, 0.0));
    bins.insert({long(std::floor(p.x() / k.KLD_binSize_XY)),
                 long(std::floor(p.y() / k.KLD_binSize_XY)),
                 long(std::floor(p.yaw() / k.KLD_binSize_PHI))});
  }
  filter.executeOn(pf, &still, nullptr);
  EXPECT_GE(double(pf.size()), bound(std::size_t(0.95 * double(bins.size()))));
  // (a particle on a bin's edge may fall either side in the filter's own yaw)
  EXPECT_LE(double(pf.size()), bound(std::size_t(1.01 * double(bins.size()))));
  EXPECT_GT(pf.size(), 50000u);  // the bound is far above the 5000 particles
}

TEST(GlobalStart, ClassesFindTheRobotFromNowhereAndKldShrinksTheCloud)
{
  const auto mm = tiledCourse();
  const auto& map = static_cast<const CTerrainClassGridMap&>(*mm->maps[0]);
  auto o = options(200000);
  o.kld = mrpt::slam::TKLDParams();
  o.kld->KLD_minSampleSize = 1000;
  o.kld->KLD_maxSampleSize = 200000;
  o.init.std_z = 0.05;
  o.init.std_rollpitch_deg = 2;
  o.threads = 2;
  hmcl::pf::CHapticLocalizer loc(o, mm, 4);
  TWalk w;
  w.globalStart = true;
  const auto err = walk(loc, map, 120, w);
  // found, and a cloud of the minimum count (0.5 % of the start) from then on
  ASSERT_LT(err.back(), 0.1);
  EXPECT_EQ(loc.particles().size(), 1000u);
  std::size_t found = err.size();
  while (found > 0 && err[found - 1] < 0.2) --found;
  EXPECT_LT(found, 80u) << "the estimate stays within 20 cm only from step " << found;
}

namespace
{
/** The robot on `mm`'s course carried at step 60 of 200 (1000 particles, bursts of 50000
 *  when `recover`); checks that it was tracked before and that the estimate did not see
 *  the carry; returns the error of every step. */
std::vector<double> kidnapped(const std::shared_ptr<mrpt::maps::CMultiMetricMap>& mm, bool recover)
{
  const auto& map = static_cast<const CTerrainClassGridMap&>(*mm->maps[0]);
  auto o = options(1000);
  o.recovery.enabled = recover;
  o.recovery.particles = 50000;
  o.threads = 2;
  hmcl::pf::CHapticLocalizer loc(o, mm, 7);
  TWalk w;
  w.kidnapAt = 60;
  const auto err = walk(loc, map, 200, w);
  if (getenv("HMCL_TEST_VERBOSE"))
    for (std::size_t k = 55; k < err.size(); k += 3) printf("%zu:%.2f ", k, err[k]);
  EXPECT_LT(err[59], 0.1) << "tracked before the kidnapping";
  EXPECT_GT(err[60], 0.9) << "the estimate does not see the carry";
  return err;
}

/** The largest error of the last 40 steps. */
double lastError(const std::vector<double>& err)
{
  return *std::max_element(err.end() - 40, err.end());
}
}  // namespace

TEST(Recovery, AKidnappedRobotIsFoundAgainAndWithoutRecoveryItIsNot)
{
  const auto mm = tiledCourse();
  EXPECT_LT(lastError(kidnapped(mm, true)), 0.2) << "with recovery: found again";
  EXPECT_GT(lastError(kidnapped(mm, false)), 0.5) << "without recovery: still lost";
}

TEST(Recovery, OnATiledMapTheInjectedParticlesAreWeighedOverTheirOwnRegion)
{
  // the same carry on the course stored in tiles: each step weighs the cloud in a window of
  // the tiles around it, so a burst's new particles, all over the map, must be weighed in a
  // window of their own
  const auto mm = tiledCourse();
  auto& map = static_cast<CTerrainClassGridMap&>(*mm->maps[0]);
  map.makeTiled();
  ASSERT_TRUE(map.isTiled());
  EXPECT_LT(lastError(kidnapped(mm, true)), 0.2) << "found again";
}

namespace
{
/** A flat channel 20 m x 2 m whose floor repeats: a gutter along it (y 0.95-1.2 m), a 0.3 m
 *  grate across it every 2 m, and only two material changes (gravel over x 6.0-8.4 m, sand
 *  over 13.1-14.0 m) that tell one stretch from another. Between them the grates alias every
 *  2 m. */
std::shared_ptr<mrpt::maps::CMultiMetricMap> channelCourse()
{
  const std::vector<std::string> classes = {"floor", "grate", "gravel", "sand", "gutter"};
  const std::size_t nx = 401, ny = 41;
  auto m = CTerrainClassGridMap::Create(0.0, 0.0, 0.05, nx, ny, classes);
  std::vector<uint8_t> cls(nx * ny);
  for (std::size_t ix = 0; ix < nx; ++ix)
  {
    const double x = 0.05 * double(ix), u = std::fmod(x, 2.0);
    uint8_t c = u > 0.85 && u < 1.15 ? 1 : 0;
    if (x >= 6.0 && x < 8.4) c = 2;
    if (x >= 13.1 && x < 14.0) c = 3;
    for (std::size_t iy = 0; iy < ny; ++iy)
    {
      const double y = 0.05 * double(iy);
      cls[iy * nx + ix] = c == 0 && y > 0.95 && y < 1.2 ? 4 : c;
    }
  }
  m->setClassLayer(cls);
  auto mm = std::make_shared<mrpt::maps::CMultiMetricMap>();
  mm->maps.push_back(m);
  return mm;
}

/** Up and down the channel (1000 particles, rivals of 50000), from x = 1.5 m. */
TWalk channelWalk()
{
  TWalk w;
  w.x0 = 1.5, w.x1 = 18.5, w.y0 = 0.6, w.y1 = 1.4;
  w.start = mrpt::poses::CPose3D(1.5, 0.8, 0.45, 0, 0, 0);
  return w;
}

hmcl::pf::TLocalizerOptions channelOptions(bool recover)
{
  auto o = options(1000);
  o.recovery.enabled = recover;
  o.recovery.particles = 50000;
  o.threads = 2;
  return o;
}
}  // namespace

TEST(Recovery, AForcedFalseAlarmOnARepeatingChannelLeavesTheEstimateWhereItWas)
{
  // a burst among aliasing grates (x 9.3 m, between the two material changes): its rival
  // holds places 2 m and more away that fit the feet as well as the truth, and must neither
  // take the estimate nor disturb the tracked particles
  const auto mm = channelCourse();
  const auto& map = static_cast<const CTerrainClassGridMap&>(*mm->maps[0]);
  TWalk w = channelWalk();
  std::vector<mrpt::poses::CPose3D> off, on;
  hmcl::pf::CHapticLocalizer a(channelOptions(false), mm, 3);
  walk(a, map, 400, w, &off);
  w.burstAt = 120;
  std::size_t rivalSteps = 0, dropped = 0, adopted = 0, bursts = 0, aliases = 0;
  hmcl::pf::CHapticLocalizer b(channelOptions(true), mm, 3);
  w.onStep = [&](int k, const hmcl::pf::TStepResult& r, const mrpt::poses::CPose3D& truth)
  {
    rivalSteps += r.fit.rival > 0;
    dropped += r.fit.dropped, adopted += r.fit.adopted, bursts += r.fit.burst;
    // a few steps into the test: the rival's modes that hold a tenth of its weight 1.5 m or
    // more from the truth
    if (k == 125 && b.particles().rival())
      for (const auto& h : b.particles().rival()->hypotheses())
        aliases += h.weight > 0.1 && std::hypot(h.x - truth.x(), h.y - truth.y()) > 1.5;
  };
  walk(b, map, 400, w, &on);
  EXPECT_GE(aliases, 1u) << "the rival holds aliases of the truth";
  ASSERT_EQ(on.size(), off.size());
  EXPECT_GE(bursts, 1u);
  EXPECT_GT(rivalSteps, 0u) << "the burst drew a rival";
  EXPECT_EQ(adopted, 0u);
  EXPECT_EQ(dropped, bursts) << "every rival was dropped";
  for (std::size_t k = 0; k < on.size(); ++k)
    ASSERT_EQ(on[k].asTPose(), off[k].asTPose()) << "step " << k << ": the estimate moved";
}

TEST(Recovery, AStartDropsTheRivalOfTheParticlesBeforeIt)
{
  // a rival drawn at step 120 and the filter started again at the truth at step 122: the
  // rival is gone (it tested the particles before the start), and a later burst draws anew
  const auto mm = channelCourse();
  const auto& map = static_cast<const CTerrainClassGridMap&>(*mm->maps[0]);
  TWalk w = channelWalk();
  w.burstAt = 120;
  hmcl::pf::CHapticLocalizer b(channelOptions(true), mm, 3);
  std::size_t rivalAt121 = 0, rivalAt123 = 1, burstsAfter = 0;
  w.onStep = [&](int k, const hmcl::pf::TStepResult& r, const mrpt::poses::CPose3D& truth)
  {
    if (k == 121) rivalAt121 = r.fit.rival;
    if (k == 122) b.initialize(truth);
    if (k == 123) rivalAt123 = r.fit.rival;
    if (k == 150) b.forceBurst();
    if (k >= 150) burstsAfter += r.fit.burst;
  };
  walk(b, map, 160, w);
  EXPECT_GT(rivalAt121, 0u) << "the burst drew a rival";
  EXPECT_EQ(rivalAt123, 0u) << "the start dropped it";
  EXPECT_EQ(burstsAfter, 1u) << "a new burst is not held back by the old rival";
}

TEST(Recovery, AKidnappedRobotOnTheRepeatingChannelIsFoundAgain)
{
  // carried at the same place as the false alarm above: the rival must win its test there
  const auto mm = channelCourse();
  const auto& map = static_cast<const CTerrainClassGridMap&>(*mm->maps[0]);
  TWalk w = channelWalk();
  w.kidnapAt = 120;
  std::size_t adopted = 0;
  w.onStep = [&](int, const hmcl::pf::TStepResult& r, const mrpt::poses::CPose3D&)
  { adopted += r.fit.adopted; };
  hmcl::pf::CHapticLocalizer on(channelOptions(true), mm, 3);
  const auto err = walk(on, map, 400, w);
  EXPECT_LT(err[119], 0.1) << "tracked before the kidnapping";
  EXPECT_GT(err[120], 0.9) << "the estimate does not see the carry";
  EXPECT_GE(adopted, 1u) << "a rival won its test";
  EXPECT_LT(lastError(err), 0.2) << "with recovery: found again";
  w.onStep = nullptr;
  hmcl::pf::CHapticLocalizer off(channelOptions(false), mm, 3);
  EXPECT_GT(lastError(walk(off, map, 400, w)), 0.5) << "without recovery: still lost";
}

TEST(LocalizerOptions, GlobalKldAndRecoveryKeysAreCheckedWithTheirNames)
{
  const auto load = [](const std::string& extra)
  {
    const bool kld = extra.find("KLD_") != std::string::npos;
    mrpt::config::CConfigFileMemory c(
        std::string("[PF_options]\nPF_algorithm = pfStandardProposal\n"
                    "resamplingMethod = prSystematic\nadaptiveSampleSize = ") +
        (kld ? "true" : "false") + "\nBETA = 0.5\nsampleSize = 100\n" + extra);
    hmcl::pf::TLocalizerOptions o;
    o.loadFromConfigFile(c);
    return o;
  };
  const auto throwsWith = [&](const std::string& extra, const std::string& what)
  {
    try
    {
      load(extra);
      ADD_FAILURE() << "accepted: " << extra;
    }
    catch (const std::exception& e)
    {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  const auto g = load("[Initialization]\nmode = uniform\nregion = 0, 7, -1, 3.5\n");
  EXPECT_EQ(g.init.mode, hmcl::pf::TInitOptions::Mode::Uniform);
  ASSERT_TRUE(g.init.region);
  EXPECT_DOUBLE_EQ(g.init.region->y0, -1);
  throwsWith("[Initialization]\nmode = everywhere\n", "mode");
  throwsWith("[Initialization]\nregion = 0,7,3.5\n", "region");
  throwsWith("[Initialization]\nregion = 0,7,3,1\n", "region");
  throwsWith("[Initialization]\nregion = 0,7,x,3\n", "region");
  throwsWith("[Recovery]\nalpha_slow = 0.5\nalpha_fast = 0.1\n", "alpha_fast");
  throwsWith("[Recovery]\nmax_share = 2\n", "max_share");
  throwsWith("[Recovery]\nbursts = 3\n", "bursts");
  // KLD: MRPT's keys, in [KLD_options]
  mrpt::config::CConfigFileMemory c(
      "[PF_options]\nPF_algorithm = pfStandardProposal\nresamplingMethod = prSystematic\n"
      "adaptiveSampleSize = true\nBETA = 0.5\nsampleSize = 100\n"
      "[KLD_options]\nKLD_binSize_XY = 0.3\nKLD_binSize_PHI = 10\nKLD_minSampleSize = 50\n"
      "KLD_maxSampleSize = 5000\n");
  hmcl::pf::TLocalizerOptions o;
  o.loadFromConfigFile(c);
  ASSERT_TRUE(o.kld);
  EXPECT_FALSE(o.pf.adaptiveSampleSize);  // MRPT's own KLD path is not used
  EXPECT_DOUBLE_EQ(o.kld->KLD_binSize_XY, 0.3);
  EXPECT_NEAR(o.kld->KLD_binSize_PHI, 10 * kD2R, 1e-12);
  EXPECT_EQ(o.kld->KLD_maxSampleSize, 5000u);
  throwsWith("[KLD_options]\nKLD_minSampleSize = 10\nKLD_maxSampleSize = 5\n", "KLD_minSampleSize");
  throwsWith("[KLD_options]\nKLD_bin = 3\n", "KLD_bin");
}
