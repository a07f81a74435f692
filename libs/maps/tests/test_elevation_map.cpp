// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <hmcl/maps/CElevationGridMap.h>
#include <hmcl/maps/load_maps.h>
#include <hmcl/maps/registration.h>
#include <mrpt/config/CConfigFile.h>
#include <mrpt/config/CConfigFileMemory.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/obs/CObservationRobotPose.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/filesystem.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>

using hmcl::maps::CElevationGridMap;
using hmcl::obs::CObservationFootContacts;

namespace
{
/** z = 0.1 x + 0.2 y on a 1 cm grid over [0, 1] x [0, 1]. */
CElevationGridMap planeMap()
{
  CElevationGridMap m(0.0, 0.0, 0.01, 101, 101);
  for (std::size_t iy = 0; iy < 101; ++iy)
    for (std::size_t ix = 0; ix < 101; ++ix)
      m.cell(ix, iy) = float(0.1 * 0.01 * ix + 0.2 * 0.01 * iy);
  return m;
}

std::string tmpDir()
{
  const std::string d = mrpt::system::getTempFileName() + "_maps";
  mrpt::system::createDirectory(d);
  return d;
}
}  // namespace

TEST(CElevationGridMap, BilinearLookupIsExactOnAPlane)
{
  const auto m = planeMap();
  double z;
  ASSERT_TRUE(m.height(0.333, 0.777, z));
  EXPECT_NEAR(z, 0.1 * 0.333 + 0.2 * 0.777, 1e-6);
  ASSERT_TRUE(m.height(1.0, 1.0, z));
  EXPECT_NEAR(z, 0.3, 1e-6);
  EXPECT_FALSE(m.height(-0.001, 0.5, z));
  EXPECT_FALSE(m.height(0.5, 1.001, z));
}

TEST(CElevationGridMap, BilinearMidCell)
{
  CElevationGridMap m(0.0, 0.0, 1.0, 2, 2);
  m.cell(0, 0) = 0;
  m.cell(1, 0) = 1;
  m.cell(0, 1) = 2;
  m.cell(1, 1) = 4;
  double z;
  ASSERT_TRUE(m.height(0.5, 0.5, z));
  EXPECT_NEAR(z, (0 + 1 + 2 + 4) / 4.0, 1e-12);
  ASSERT_TRUE(m.height(0.25, 0.0, z));
  EXPECT_NEAR(z, 0.25, 1e-12);
}

TEST(CElevationGridMap, FootLikelihoodAgainstHandComputedValues)
{
  hmcl::maps::TElevationLikelihoodOptions o;             // sigma 1 cm, rho = N(3 sigma)
  EXPECT_NEAR(o.footLikelihood(0.0), 39.894228, 1e-5);   // 1/(0.01 sqrt(2 pi))
  EXPECT_NEAR(o.footLikelihood(0.01), 24.197072, 1e-5);  // peak * exp(-1/2)
  EXPECT_NEAR(o.footLikelihood(-0.02), 5.399097, 1e-5);  // peak * exp(-2)
  EXPECT_NEAR(o.footLikelihood(0.05), o.rho, 1e-12);     // the floor (max, not min)
  EXPECT_GT(o.footLikelihood(0.029), o.rho);
}

TEST(CElevationGridMap, ContactsLogLikelihoodSumsSelectedFeet)
{
  auto m = planeMap();
  CObservationFootContacts obs;
  // Robot at (0.5, 0.5, 0.5); feet 0.5 m below, one outside the map, one not in contact.
  const double dx[4] = {0.1, 0.1, -0.1, 0.7};
  for (int f = 0; f < 4; ++f)
  {
    obs.feet[f].position = {float(dx[f]), 0.0f, -0.5f};
    obs.feet[f].contact = f != 1;
  }
  const mrpt::poses::CPose3D pose(0.5, 0.5, 0.5 + 0.1 * 0.5 + 0.2 * 0.5, 0, 0, 0);
  const auto& lo = m.likelihoodOptions;
  // foot 0 at x=0.6: residual 0.15 - 0.16 = -0.01; foot 2 at x=0.4: +0.01; foot 3 outside.
  const double expected = std::log(lo.footLikelihood(-0.01)) + std::log(lo.footLikelihood(0.01)) +
                          std::log(lo.outside_likelihood);
  EXPECT_NEAR(m.footContactsLogLikelihood(obs, pose), expected, 1e-4);
  EXPECT_NEAR(m.computeObservationLikelihood(obs, pose), expected, 1e-4);
}

TEST(CElevationGridMap, OtherObservationTypesContributeNothing)
{
  auto m = planeMap();
  mrpt::obs::CObservationRobotPose rp;
  EXPECT_DOUBLE_EQ(m.computeObservationLikelihood(rp, mrpt::poses::CPose3D()), 0.0);
  EXPECT_FALSE(m.canComputeObservationLikelihood(rp));
}

TEST(CElevationGridMap, PngRoundTripKeepsHeightsToPngResolution)
{
  auto m = planeMap();
  m.likelihoodOptions.foot_radius = 0;  // raw cells: no sole smoothing at load
  const auto dir = tmpDir();
  m.saveWithIni(dir, "plane");
  mrpt::config::CConfigFile ini(dir + "/plane.ini");
  auto mm = hmcl::maps::load_maps(ini);
  auto back = mm->mapByClass<CElevationGridMap>();
  ASSERT_TRUE(back);
  ASSERT_EQ(back->sizeX(), 101u);
  ASSERT_EQ(back->sizeY(), 101u);
  for (std::size_t i = 0; i < m.data().size(); ++i) EXPECT_NEAR(back->data()[i], m.data()[i], 1e-4);
}

TEST(CElevationGridMap, SerializationRoundTrip)
{
  hmcl::maps::registerAllClasses();
  auto m = planeMap();
  m.likelihoodOptions.sigma_z = 0.02;
  mrpt::io::CMemoryStream buf;
  auto arch = mrpt::serialization::archiveFrom(buf);
  arch << m;
  buf.Seek(0);
  auto b = std::dynamic_pointer_cast<CElevationGridMap>(arch.ReadObject());
  ASSERT_TRUE(b);
  EXPECT_EQ(b->data(), m.data());
  EXPECT_DOUBLE_EQ(b->likelihoodOptions.sigma_z, 0.02);
}

TEST(CElevationGridMap, MissingMapFileIsNamed)
{
  mrpt::config::CConfigFileMemory ini(
      "[MAPS]\nelevationGridMap_count=1\n[MAPS_elevationGridMap_00_creationOpts]\n"
      "file=/nonexistent/heights.png\n");
  try
  {
    hmcl::maps::load_maps(ini);
    FAIL();
  }
  catch (const std::exception& e)
  {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/heights.png"), std::string::npos)
        << e.what();
  }
}

TEST(CElevationGridMap, MisspeltKeysAreErrors)
{
  mrpt::config::CConfigFileMemory ini1("[MAPS]\nelevatonGridMap_count=1\n");
  EXPECT_THROW(hmcl::maps::load_maps(ini1), std::runtime_error);
  mrpt::config::CConfigFileMemory ini2(
      "[MAPS]\nelevationGridMap_count=1\n[MAPS_elevationGridMap_00_creationOpts]\n"
      "file=x.png\n[MAPS_elevationGridMap_00_likelihoodOpts]\nsigmaz=0.01\n");
  try
  {
    hmcl::maps::load_maps(ini2);
    FAIL();
  }
  catch (const std::exception& e)
  {
    EXPECT_NE(std::string(e.what()).find("'sigmaz'"), std::string::npos) << e.what();
  }
}

TEST(CElevationGridMap, DiscSmoothingAveragesNoise)
{
  CElevationGridMap m(0.0, 0.0, 0.01, 50, 50);
  for (std::size_t i = 0; i < 50; ++i)
    for (std::size_t j = 0; j < 50; ++j) m.cell(i, j) = ((i + j) % 2) ? 0.003f : -0.003f;
  m.smoothDisc(0.03);
  EXPECT_LT(std::abs(m.cell(25, 25)), 0.001);
}

TEST(VerticalUpdateKernel, MatchesAPerParticleKalmanUpdateInDouble)
{
  // The filter's Rao-Blackwellized vertical update (hmcl::kernels::verticalUpdate) against
  // the same model written per particle with Eigen in double from the map's own residuals
  // and Jacobians (contactResiduals): P += Q; every foot gated by its predictive density
  // under the prior; sequential scalar Kalman updates of the accepted feet; the pose takes
  // the mean shift; logw gains the marginal log-likelihood. A bumpy slope, poses whose feet
  // fall on, above, below and off the grid, random covariances.
  CElevationGridMap map(-1.0, -1.0, 0.02, 151, 101, 0.0f);
  for (std::size_t iy = 0; iy < map.sizeY(); ++iy)
    for (std::size_t ix = 0; ix < map.sizeX(); ++ix)
      map.cell(ix, iy) = float(0.1 * double(ix) * 0.02 +
                               0.03 * std::sin(0.3 * double(ix)) * std::cos(0.2 * double(iy)));
  CObservationFootContacts fc;
  const float sx[4] = {1, 1, -1, -1}, sy[4] = {1, -1, 1, -1};
  for (int f = 0; f < 4; ++f)
  {
    fc.feet[f].position = {0.3f * sx[f], 0.2f * sy[f], -0.45f};
    fc.feet[f].contact = true;
  }
  hmcl::kernels::TVerticalParams vp;
  vp.grid = map.kernelGrid();
  for (const auto& f : fc.feet)
  {
    auto& p = vp.feet.p[vp.feet.n++];
    p[0] = f.position.x, p[1] = f.position.y, p[2] = f.position.z;
  }
  const double sigma = map.likelihoodOptions.sigma_z;
  vp.sigma2 = sigma * sigma;
  vp.rho = map.likelihoodOptions.rho;
  vp.logRho = std::log(vp.rho);
  vp.logOutside = std::log(map.likelihoodOptions.outside_likelihood);
  vp.Q[0] = 1e-5, vp.Q[1] = vp.Q[2] = 2e-6;
  vp.pw = 0.7;

  mrpt::random::CRandomGenerator rng(3);
  const std::size_t n = 300;  // more than one block of the kernel
  std::vector<mrpt::poses::CPose3D> poses;
  std::vector<std::vector<double>> f(13, std::vector<double>(n));  // x y z q(4) P(6)
  std::vector<double> logw(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    const double x = rng.drawUniform(-1.2, 2.2), y = rng.drawUniform(-1.2, 1.2);
    double h = 0;
    map.height(std::clamp(x, -1.0, 2.0), std::clamp(y, -1.0, 1.0), h);
    const mrpt::poses::CPose3D p(x, y, h + 0.45 + rng.drawGaussian1D(0, 0.02),
                                 rng.drawUniform(-M_PI, M_PI), rng.drawGaussian1D(0, 0.05),
                                 rng.drawGaussian1D(0, 0.05));
    poses.push_back(p);
    mrpt::math::CQuaternionDouble q;
    p.getAsQuaternion(q);
    const double v[7] = {p.x(), p.y(), p.z(), q.r(), q.x(), q.y(), q.z()};
    for (int k = 0; k < 7; ++k) f[k][i] = v[k];
    // P = A A' + small diagonal, in (m, rad)
    Eigen::Matrix3d A;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) A(r, c) = rng.drawGaussian1D(0, r == 0 ? 0.01 : 0.003);
    const Eigen::Matrix3d P = A * A.transpose() + 1e-7 * Eigen::Matrix3d::Identity();
    const double pv[6] = {P(0, 0), P(0, 1), P(0, 2), P(1, 1), P(1, 2), P(2, 2)};
    for (int k = 0; k < 6; ++k) f[7 + k][i] = double(float(pv[k]));  // stored as float
    logw[i] = rng.drawUniform(-3, 0);
  }
  auto g = f;
  auto lw = logw;
  const hmcl::kernels::TPoseSoA s{g[0].data(), g[1].data(), g[2].data(), g[3].data(),
                                  g[4].data(), g[5].data(), g[6].data()};
  std::vector<std::vector<float>> Pk(6);
  for (int k = 0; k < 6; ++k) Pk[k].assign(f[7 + k].begin(), f[7 + k].end());
  float* const P[6] = {Pk[0].data(), Pk[1].data(), Pk[2].data(),
                       Pk[3].data(), Pk[4].data(), Pk[5].data()};
  hmcl::kernels::verticalUpdate(vp, n, s, P, lw.data());
  for (int k = 0; k < 6; ++k) g[7 + k].assign(Pk[k].begin(), Pk[k].end());

  std::size_t accepted = 0, rejected = 0, outside = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    Eigen::Matrix3d Pm;
    Pm << f[7][i], f[8][i], f[9][i], f[8][i], f[10][i], f[11][i], f[9][i], f[11][i], f[12][i];
    Pm += Eigen::Vector3d(vp.Q[0], vp.Q[1], vp.Q[2]).asDiagonal();
    double r[4], J[4][3];
    std::size_t out = 0;
    const std::size_t m = map.contactResiduals(fc, poses[i], r, J, &out);
    outside += out;
    double dl = double(out) * vp.logOutside;
    bool acc[4];
    for (std::size_t k = 0; k < m; ++k)
    {
      const Eigen::Vector3d a(J[k][0], J[k][1], J[k][2]);
      const double s2 = a.dot(Pm * a) + vp.sigma2;
      acc[k] = std::exp(-0.5 * r[k] * r[k] / s2) / std::sqrt(2 * M_PI * s2) >= vp.rho;
      accepted += acc[k], rejected += !acc[k];
    }
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < m; ++k)
    {
      if (!acc[k])
      {
        dl += vp.logRho;
        continue;
      }
      const Eigen::Vector3d a(J[k][0], J[k][1], J[k][2]);
      const double s2 = a.dot(Pm * a) + vp.sigma2, ri = r[k] + a.dot(d);
      const Eigen::Vector3d K = Pm * a / s2;
      dl += -0.5 * ri * ri / s2 - 0.5 * std::log(2 * M_PI * s2);
      d -= K * ri;
      Pm -= K * a.transpose() * Pm;
    }
    const std::string at = "particle " + std::to_string(i);
    // the kernel's per-foot arithmetic is single precision: residuals to ~1e-7 m (1e-5
    // sigma_z), so log-weights to ~1e-5 and the height shift to ~1e-7 m
    EXPECT_NEAR(lw[i], logw[i] + vp.pw * dl, 1e-4) << at;
    EXPECT_NEAR(g[2][i], f[2][i] + d[0], 1e-6) << at;
    EXPECT_EQ(g[0][i], f[0][i]) << at;
    EXPECT_EQ(g[1][i], f[1][i]) << at;
    // P entry k is (rk, ck): 1e-5 of sqrt(P_rr P_cc)
    const int rk[6] = {0, 0, 0, 1, 1, 2}, ck[6] = {0, 1, 2, 1, 2, 2};
    for (int k = 0; k < 6; ++k)
      EXPECT_NEAR(g[7 + k][i], Pm(rk[k], ck[k]),
                  1e-5 * std::sqrt(Pm(rk[k], rk[k]) * Pm(ck[k], ck[k])))
          << at << ", P entry " << k;
    // rotation: q' = Rx(da) Ry(db) q (world-frame correction)
    const Eigen::Quaterniond qc = Eigen::AngleAxisd(d[1], Eigen::Vector3d::UnitX()) *
                                  Eigen::AngleAxisd(d[2], Eigen::Vector3d::UnitY());
    const Eigen::Quaterniond q1 = qc * Eigen::Quaterniond(f[3][i], f[4][i], f[5][i], f[6][i]);
    const Eigen::Quaterniond q2(g[3][i], g[4][i], g[5][i], g[6][i]);
    EXPECT_LT(q1.angularDistance(q2), 1e-6) << at;
  }
  // every branch was taken
  std::cout << accepted << " feet accepted, " << rejected << " rejected, " << outside
            << " outside\n";
  EXPECT_GT(accepted, 100u);
  EXPECT_GT(rejected, 50u);
  EXPECT_GT(outside, 20u);
}
