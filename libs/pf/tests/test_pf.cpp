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
