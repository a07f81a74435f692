// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/maps/CElevationGridMap.h>
#include <hmcl/pf/LineageStore.h>
#include <mrpt/bayes/CParticleFilterCapable.h>
#include <mrpt/bayes/CParticleFilterData.h>
#include <mrpt/config/CLoadableOptions.h>
#include <mrpt/maps/CMetricMap.h>
#include <mrpt/math/CMatrixFixed.h>
#include <mrpt/math/TPose3D.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/random/RandomGenerators.h>

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

namespace hmcl::pf
{
/** A 6-DoF pose hypothesis with its trajectory lineage. */
struct THapticParticle
{
  mrpt::poses::CPose3D pose;
  /** This particle's newest node in CHapticPF::lineage(). */
  LineageStore::Id lineage = LineageStore::kNone;
  /** Covariance of the marginalized vertical components (z, rotation about world x,
   *  rotation about world y) when TMotionModelOptions::vertical is Marginalized. */
  Eigen::Matrix3d vcov = Eigen::Matrix3d::Zero();
};

/** Prediction x_k^i ~ N(dx_k * x_{k-1}^i, Sigma_k) (paper eq. 1), sampled in the SE(3)
 *  tangent space: x_k = x_{k-1} (+) dx_k (+) Exp(eps), eps ~ N(0, Sigma'), where Sigma'
 *  is the action's 6x6 covariance (MRPT order x y z yaw pitch roll, mapped to the
 *  tangent order x y z rx ry rz) scaled by `cov_scale`, plus the extra std's below. */
struct TMotionModelOptions : public mrpt::config::CLoadableOptions
{
  double cov_scale = 1.0;                 ///< multiplies the odometry covariance
  double extra_std_xy = 0.0;              ///< [m] per step, added in quadrature
  double extra_std_z = 0.0;               ///< [m] per step
  double extra_std_yaw_deg = 0.0;         ///< [deg] per step
  double extra_std_rollpitch_deg = 0.05;  ///< [deg] per step: small roll/pitch noise
  /** How the components the standing feet observe (z, roll, pitch) are handled
   *  (doc/filter.md):
   *  - Sampled: sampled from the odometry like x, y, yaw and weighted by the elevation
   *    map's likelihood (the plain eq. 1 proposal).
   *  - Marginalized (default): Rao-Blackwellized. Each particle keeps a Gaussian over
   *    its vertical components, predicted with the odometry and updated by a Kalman
   *    step on the linearized foot heights; the particle is weighted by the marginal
   *    likelihood of the feet (rho floor applied by gating each foot). Weights then no
   *    longer vary with each particle's own vertical noise, so resampling stops
   *    selecting on it and stops collapsing x, y, yaw on featureless ground. */
  enum class VerticalModel : uint8_t
  {
    Sampled = 0,
    Marginalized = 1
  };
  VerticalModel vertical = VerticalModel::Marginalized;

  void loadFromConfigFile(const mrpt::config::CConfigFileBase& c, const std::string& s) override;
  void dumpToTextStream(std::ostream& out) const override;
};

/** Maps MRPT's [x y z yaw pitch roll] covariance to tangent order [x y z rx ry rz]. */
mrpt::math::CMatrixDouble66 covToTangent(const mrpt::math::CMatrixDouble66& cov);

using THapticParticleData =
    mrpt::bayes::CParticleFilterData<THapticParticle, mrpt::bayes::particle_storage_mode::VALUE>;

/** The haptic particle filter's particle set, run by mrpt::bayes::CParticleFilter
 *  (pfStandardProposal): odometry-driven prediction in the tangent space and weights
 *  from a CMetricMap (a CMultiMetricMap sums every map's log-likelihood, so HL-G /
 *  HL-GC / 3D probing are chosen by the maps declared in the ini). */
class CHapticPF
    : public THapticParticleData,
      public mrpt::bayes::CParticleFilterDataImpl<CHapticPF, THapticParticleData::CParticleList>
{
 public:
  CHapticPF() = default;

  /** The map that weighs observations (not owned). */
  const mrpt::maps::CMetricMap* map = nullptr;
  TMotionModelOptions motion;

  /** Seeds the prediction noise (resampling uses MRPT's global generator). Each step draws
   *  from one stream per chunk of kChunk particles, seeded by (seed, step, chunk). */
  void seed(uint32_t s)
  {
    m_seed = s;
    m_rng.randomize(s);
  }
  static constexpr std::size_t kChunk = 1024;
  /** Threads for the per-particle work (OpenMP); the result does not depend on it. */
  int threads = 1;
  /** Fixed-lag ancestry: history older than this many steps is kept along the best
   *  particle's chain only (at each collection), so lineage memory is about particles x lag
   *  + steps instead of particles x steps when resampling is rare. 0 = keep it all. */
  uint32_t lineageLag = 0;

  /** N particles from N(mean, cov) with cov in tangent order [x y z rx ry rz], equal
   *  weights, lineage restarted at step 0. */
  void resetGaussian(const mrpt::poses::CPose3D& mean,
                     const mrpt::math::CMatrixDouble66& covTangent, std::size_t N);

  /** Number of prediction/update steps done since the reset. */
  uint32_t stepCount() const { return m_step; }

  /** The particles' shared trajectory ancestry (X*_k). */
  const LineageStore& lineage() const { return m_lineage; }

  /** Replaces the particles by the copies in `indx` and resets every weight to equal.
   *  MRPT 2.5.8's CParticleFilterCapable::performResampling() resets the weights only
   *  for an explicit output count, so with the default the survivors kept their old
   *  weights: counted twice, they collapsed the cloud. Resetting here is always right:
   *  substitution is only used by resampling. */
  void performSubstitution(const std::vector<size_t>& indx) override;

  /** Log-likelihood of every observation in `sf` at `pose`, summed (0 if no map). */
  double observationLogLikelihood(const mrpt::obs::CSensoryFrame& sf,
                                  const mrpt::poses::CPose3D& pose) const;

 protected:
  void prediction_and_update_pfStandardProposal(
      const mrpt::obs::CActionCollection* action, const mrpt::obs::CSensoryFrame* observation,
      const mrpt::bayes::CParticleFilter::TParticleFilterOptions& PF_options) override;

 private:
  mrpt::random::CRandomGenerator m_rng{0u};  ///< initial sampling
  uint32_t m_seed = 0;
  const hmcl::maps::CElevationGridMap* elevationMap() const;
  uint32_t m_step = 0;
  LineageStore m_lineage;
  std::vector<THapticParticleData::CParticleData> m_scratch;  ///< performSubstitution's buffer
  /** Appends this step's node of every particle; collects unreachable nodes when the
   *  pool has grown by half since the last collection. */
  void extendLineage();
};

}  // namespace hmcl::pf
