// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/pf/CHapticPF.h>
#include <mrpt/maps/CMultiMetricMap.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/poses/Lie/SE.h>
#include <mrpt/poses/Lie/SO.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hmcl::pf
{
void TMotionModelOptions::loadFromConfigFile(const mrpt::config::CConfigFileBase& c,
                                             const std::string& s)
{
  using hmcl::common::readDoubleInRange;
  hmcl::common::checkKnownKeys(c, s,
                               {"cov_scale", "extra_std_xy", "extra_std_z", "extra_std_yaw_deg",
                                "extra_std_rollpitch_deg", "vertical"});
  cov_scale = readDoubleInRange(c, s, "cov_scale", cov_scale, 0.0, 1e6);
  extra_std_xy = readDoubleInRange(c, s, "extra_std_xy", extra_std_xy, 0.0, 10.0);
  extra_std_z = readDoubleInRange(c, s, "extra_std_z", extra_std_z, 0.0, 10.0);
  extra_std_yaw_deg = readDoubleInRange(c, s, "extra_std_yaw_deg", extra_std_yaw_deg, 0.0, 180.0);
  extra_std_rollpitch_deg =
      readDoubleInRange(c, s, "extra_std_rollpitch_deg", extra_std_rollpitch_deg, 0.0, 180.0);
  {
    const std::string v = c.read_string(s, "vertical", "marginalized");
    if (v == "sampled")
      vertical = VerticalModel::Sampled;
    else if (v == "marginalized")
      vertical = VerticalModel::Marginalized;
    else
      throw std::runtime_error("file " + hmcl::common::configFileName(c) + ", section [" + s +
                               "]: key 'vertical' must be sampled or marginalized, not '" + v +
                               "'");
  }
}

void TMotionModelOptions::dumpToTextStream(std::ostream& o) const
{
  o << "  cov_scale               = " << cov_scale << "\n"
    << "  extra_std_xy            = " << extra_std_xy << " m/step\n"
    << "  extra_std_z             = " << extra_std_z << " m/step\n"
    << "  extra_std_yaw_deg       = " << extra_std_yaw_deg << " deg/step\n"
    << "  extra_std_rollpitch_deg = " << extra_std_rollpitch_deg << " deg/step\n"
    << "  vertical                = "
    << (vertical == VerticalModel::Marginalized ? "marginalized" : "sampled") << "\n";
}

mrpt::math::CMatrixDouble66 covToTangent(const mrpt::math::CMatrixDouble66& cov)
{
  // MRPT order: 0 x, 1 y, 2 z, 3 yaw, 4 pitch, 5 roll; tangent: x y z rx(roll) ry(pitch) rz(yaw)
  static const int perm[6] = {0, 1, 2, 5, 4, 3};
  mrpt::math::CMatrixDouble66 t;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) t(i, j) = cov(perm[i], perm[j]);
  return t;
}

namespace
{
/** The seed of chunk c's stream at step k (splitmix64 of the three). */
uint32_t streamSeed(uint32_t seed, uint32_t step, uint32_t chunk)
{
  uint64_t z =
      (uint64_t(seed) << 32 | step) * 0x9E3779B97F4A7C15ull + chunk * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return uint32_t(z ^ (z >> 31));
}

/** Lower Cholesky factor of a PSD matrix (tiny jitter when it is only semi-definite). */
Eigen::Matrix<double, 6, 6> choleskyL(const Eigen::Matrix<double, 6, 6>& C)
{
  Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(C);
  if (llt.info() == Eigen::Success) return llt.matrixL();
  Eigen::Matrix<double, 6, 6> J = C;
  J.diagonal().array() += 1e-12 + 1e-9 * C.diagonal().cwiseAbs().maxCoeff();
  llt.compute(J);
  if (llt.info() != Eigen::Success)
    throw std::runtime_error("motion model: odometry covariance is not positive semi-definite");
  return llt.matrixL();
}

void sampleTangent(mrpt::random::CRandomGenerator& rng, const Eigen::Matrix<double, 6, 6>& L,
                   mrpt::poses::Lie::SE<3>::tangent_vector& eps)
{
  double z[6];
  for (double& v : z) v = rng.drawGaussian1D_normalized();
  for (int i = 0; i < 6; ++i)
  {
    double s = 0;
    for (int j = 0; j <= i; ++j) s += L(i, j) * z[j];
    eps[i] = s;
  }
}
}  // namespace

const hmcl::maps::CElevationGridMap* CHapticPF::elevationMap() const
{
  if (!map) return nullptr;
  // the first floor map whose height likelihood is in use (not a class map in HL-C mode)
  if (const auto* e = dynamic_cast<const hmcl::maps::CElevationGridMap*>(map))
    return e->providesGeometry() ? e : nullptr;
  if (const auto* mm = dynamic_cast<const mrpt::maps::CMultiMetricMap*>(map))
    for (const auto& m : mm->maps)
      if (const auto* e = dynamic_cast<const hmcl::maps::CElevationGridMap*>(m.get()))
        if (e->providesGeometry()) return e;
  return nullptr;
}

void CHapticPF::resetGaussian(const mrpt::poses::CPose3D& mean,
                              const mrpt::math::CMatrixDouble66& covTangent, std::size_t N)
{
  if (N == 0) throw std::invalid_argument("CHapticPF: particle count must be > 0");
  Eigen::Matrix<double, 6, 6> C0 = covTangent.asEigen();
  Eigen::Matrix3d V0 = Eigen::Matrix3d::Zero();
  if (motion.vertical == TMotionModelOptions::VerticalModel::Marginalized && elevationMap())
  {
    // z, rx, ry are carried as a Gaussian per particle instead of being sampled.
    V0.diagonal() << std::max(C0(2, 2), 1e-12), std::max(C0(3, 3), 1e-14),
        std::max(C0(4, 4), 1e-14);
    for (int i : {2, 3, 4})
    {
      C0.row(i).setZero();
      C0.col(i).setZero();
    }
  }
  const Eigen::Matrix<double, 6, 6> L = C0.isZero(0.0) ? C0 : choleskyL(C0);
  m_particles.clear();
  m_particles.resize(N);
  m_step = 0;
  m_lineage.clear();
  m_lineage.reserve(4 * N);
  mrpt::poses::Lie::SE<3>::tangent_vector eps;
  for (auto& p : m_particles)
  {
    sampleTangent(m_rng, L, eps);
    // Position noise in the world frame; rotation noise on the right (body frame).
    const mrpt::poses::CPose3D d = mrpt::poses::Lie::SE<3>::exp(eps);
    mrpt::poses::CPose3D x = mean;
    x.setRotationMatrix(mrpt::math::CMatrixDouble33(
        (mean.getRotationMatrix().asEigen() * d.getRotationMatrix().asEigen()).eval()));
    x.x(mean.x() + eps[0]);
    x.y(mean.y() + eps[1]);
    x.z(mean.z() + eps[2]);
    p.d.pose = x;
    p.d.lineage = m_lineage.add(x, 0u, LineageStore::kNone);
    p.d.vcov = V0;
    p.log_w = 0;
  }
}

void CHapticPF::performSubstitution(const std::vector<size_t>& indx)
{
  // The new set is the old particles at `indx` (sorted, as MRPT's does). Copied through a
  // scratch buffer kept between steps, so resampling allocates nothing once warm.
  std::vector<size_t> sorted(indx);
  std::sort(sorted.begin(), sorted.end());
  m_scratch.assign(m_particles.begin(), m_particles.end());
  m_particles.resize(sorted.size());
  const long n = long(sorted.size());
#pragma omp parallel for schedule(static) num_threads(threads)
  for (long i = 0; i < n; ++i)
  {
    m_particles[std::size_t(i)].d = m_scratch[sorted[std::size_t(i)]].d;
    m_particles[std::size_t(i)].log_w = 0;
  }
}

double CHapticPF::observationLogLikelihood(const mrpt::obs::CSensoryFrame& sf,
                                           const mrpt::poses::CPose3D& pose) const
{
  if (!map) return 0;
  double l = 0;
  for (const auto& o : sf)
    if (o) l += map->computeObservationLikelihood(*o, pose);
  return l;
}

namespace
{
/** Applies a world-frame correction (dz, rotation da about world x, db about world y,
 *  both through the base origin) to a pose. */
void applyVerticalCorrection(mrpt::poses::CPose3D& pose, double dz, double da, double db)
{
  const Eigen::Matrix3d Rd = (Eigen::AngleAxisd(da, Eigen::Vector3d::UnitX()) *
                              Eigen::AngleAxisd(db, Eigen::Vector3d::UnitY()))
                                 .toRotationMatrix();
  const double x = pose.x(), y = pose.y(), z = pose.z() + dz;
  pose.setRotationMatrix(
      mrpt::math::CMatrixDouble33((Rd * pose.getRotationMatrix().asEigen()).eval()));
  pose.x(x);
  pose.y(y);
  pose.z(z);
}
}  // namespace

void CHapticPF::prediction_and_update_pfStandardProposal(
    const mrpt::obs::CActionCollection* action, const mrpt::obs::CSensoryFrame* observation,
    const mrpt::bayes::CParticleFilter::TParticleFilterOptions& PF_options)
{
  ++m_step;
  // --- odometry increment and its covariance in the tangent space -----------------------
  mrpt::obs::CActionRobotMovement3D::Ptr act;
  if (action) act = action->getActionByClass<mrpt::obs::CActionRobotMovement3D>();
  mrpt::poses::CPose3D delta;
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
  if (act)
  {
    delta = act->poseChange.mean;
    C = covToTangent(act->poseChange.cov).asEigen() * motion.cov_scale;
  }
  const double d2r = M_PI / 180.0;
  C(0, 0) += motion.extra_std_xy * motion.extra_std_xy;
  C(1, 1) += motion.extra_std_xy * motion.extra_std_xy;
  C(2, 2) += motion.extra_std_z * motion.extra_std_z;
  C(3, 3) += std::pow(motion.extra_std_rollpitch_deg * d2r, 2);
  C(4, 4) += std::pow(motion.extra_std_rollpitch_deg * d2r, 2);
  C(5, 5) += std::pow(motion.extra_std_yaw_deg * d2r, 2);

  // Marginalizing needs a floor map to update the vertical components with; without one
  // they are sampled like the others.
  const hmcl::maps::CElevationGridMap* em = elevationMap();
  hmcl::obs::CObservationFootContacts::Ptr fc;
  const bool marginal = em && motion.vertical == TMotionModelOptions::VerticalModel::Marginalized;
  if (marginal && observation)
    fc = observation->getObservationByClass<hmcl::obs::CObservationFootContacts>();

  // Marginalized: z/rx/ry noise (tangent 2, 3, 4) goes into each particle's Gaussian.
  Eigen::Matrix3d Q = Eigen::Matrix3d::Zero();
  if (marginal)
  {
    Q.diagonal() << C(2, 2), 0.5 * (C(3, 3) + C(4, 4)), 0.5 * (C(3, 3) + C(4, 4));
    for (int i : {2, 3, 4})
    {
      C.row(i).setZero();
      C.col(i).setZero();
    }
  }
  const bool noNoise = C.isZero(0.0);
  const Eigen::Matrix<double, 6, 6> L = noNoise ? C : choleskyL(C);

  double sigma2 = 0, logRho = 0, logOutside = 0;
  if (em)
  {
    const auto& lo = em->likelihoodOptions;
    sigma2 = lo.sigma_z * lo.sigma_z;
    logRho = std::log(std::max(lo.rho, 1e-300));
    logOutside = std::log(std::max(lo.outside_likelihood, 1e-300));
  }
  const double pw = PF_options.powFactor;
  const Eigen::Matrix3d Rd = delta.getRotationMatrix().asEigen();
  const Eigen::Vector3d td(delta.x(), delta.y(), delta.z());

  // The (map, observation) pairs weighed per particle, chosen once per step: those the map
  // can weigh (the others add exactly 0), minus the foot heights already in the marginal.
  std::vector<std::pair<const mrpt::maps::CMetricMap*, const mrpt::obs::CObservation*>> pairs;
  if (observation && map)
  {
    std::vector<const mrpt::maps::CMetricMap*> maps;
    if (const auto* mm = dynamic_cast<const mrpt::maps::CMultiMetricMap*>(map))
      for (const auto& m : mm->maps) maps.push_back(m.get());
    else
      maps.push_back(map);
    for (const auto* m : maps)
      for (const auto& o : *observation)
        if (o && m->canComputeObservationLikelihood(*o) &&
            !(marginal && m == em && IS_CLASS(*o, hmcl::obs::CObservationFootContacts)))
          pairs.emplace_back(m, o.get());
  }
  const auto predict = [&](THapticParticleData::CParticleData& p,
                           mrpt::random::CRandomGenerator& rng,
                           mrpt::poses::Lie::SE<3>::tangent_vector& eps)
  {
    // x_k = x_{k-1} (+) dx_k (+) Exp(eps) (MRPT's SE<3>::exp: rotation Exp(eps_rot),
    // translation eps_xyz), composed with fixed-size Eigen on the pose's own matrix: no
    // CPose3D temporaries, no angles.
    const Eigen::Matrix3d R = p.d.pose.getRotationMatrix().asEigen();
    Eigen::Matrix3d R1 = R * Rd;
    Eigen::Vector3d t1 = Eigen::Vector3d(p.d.pose.x(), p.d.pose.y(), p.d.pose.z()) + R * td;
    if (!noNoise)
    {
      sampleTangent(rng, L, eps);
      t1 += R1 * Eigen::Vector3d(eps[0], eps[1], eps[2]);
      mrpt::math::CVectorFixedDouble<3> w;
      w[0] = eps[3], w[1] = eps[4], w[2] = eps[5];
      R1 = (R1 * mrpt::poses::Lie::SO<3>::exp(w).asEigen()).eval();
    }
    p.d.pose.setRotationMatrix(mrpt::math::CMatrixDouble33(R1));
    p.d.pose.x(t1.x());
    p.d.pose.y(t1.y());
    p.d.pose.z(t1.z());
  };
  const auto updateVertical = [&](THapticParticleData::CParticleData& p)
  {
    // --- Kalman update of the vertical components, marginal likelihood weight ------------
    double r[4], J[4][3];
    std::size_t outside = 0;
    std::size_t n = em->contactResiduals(*fc, p.d.pose, r, J, &outside);
    double logw = double(outside) * logOutside;
    // Gate: a foot whose predicted likelihood is below the rho floor counts as rho.
    for (std::size_t i = 0; i < n;)
    {
      const Eigen::Vector3d a(J[i][0], J[i][1], J[i][2]);
      const double s2 = a.dot(p.d.vcov * a) + sigma2;
      const double logN = -0.5 * (r[i] * r[i] / s2 + std::log(2 * M_PI * s2));
      if (logN < logRho)
      {
        logw += logRho;
        --n;
        r[i] = r[n];
        for (int j = 0; j < 3; ++j) J[i][j] = J[n][j];
      }
      else
        ++i;
    }
    // Sequential scalar updates, one per accepted foot (equal to the joint update for
    // independent foot noise): the marginal likelihood is the product of each foot's
    // predictive density given the feet before it.
    Eigen::Matrix3d P = p.d.vcov;
    Eigen::Vector3d dlt = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < n; ++i)
    {
      const Eigen::Vector3d a(J[i][0], J[i][1], J[i][2]);
      const Eigen::Vector3d Pa = P * a;
      const double s2 = a.dot(Pa) + sigma2;
      const double ri = r[i] + a.dot(dlt);  // residual after the corrections so far
      logw += -0.5 * (ri * ri / s2 + std::log(2 * M_PI * s2));
      const Eigen::Vector3d K = Pa / s2;
      dlt -= K * ri;
      P -= K * Pa.transpose();
    }
    if (n > 0)
    {
      p.d.vcov = 0.5 * (P + P.transpose());
      applyVerticalCorrection(p.d.pose, dlt[0], dlt[1], dlt[2]);
    }
    p.log_w += pw * logw;
  };
  // --- the per-particle work, in chunks of kChunk particles: each chunk draws from its own
  // stream, seeded by (seed, step, chunk), so the result does not depend on how the chunks
  // are spread over threads. ---------------------------------------------------------------
  const std::size_t N = m_particles.size();
  const std::size_t nChunks = (N + kChunk - 1) / kChunk;
  const auto work = [&](std::size_t c)
  {
    mrpt::random::CRandomGenerator rng(streamSeed(m_seed, m_step, uint32_t(c)));
    mrpt::poses::Lie::SE<3>::tangent_vector eps;
    for (std::size_t i = c * kChunk, end = std::min(N, (c + 1) * kChunk); i < end; ++i)
    {
      auto& p = m_particles[i];
      predict(p, rng, eps);
      if (marginal)
      {
        p.d.vcov += Q;
        if (fc) updateVertical(p);
      }
      if (!pairs.empty())
      {
        double l = 0;
        for (const auto& [m, o] : pairs) l += m->computeObservationLikelihood(*o, p.d.pose);
        p.log_w += pw * l;
      }
    }
  };
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t c = 0; c < nChunks; ++c) work(c);
  extendLineage();
}

void CHapticPF::extendLineage()
{
  const std::size_t N = m_particles.size();
  const LineageStore::Id first = m_lineage.grow(N);
  const long n = long(N);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (long i = 0; i < n; ++i)
  {
    auto& p = m_particles[std::size_t(i)];
    const auto id = LineageStore::Id(first + LineageStore::Id(i));
    m_lineage.set(id, p.d.pose, m_step, p.d.lineage);
    p.d.lineage = id;
  }
  const auto limit = [&]()
  {
    const std::size_t kept = m_lineage.keptAtLastCollect();
    return kept + std::max(kept / 2, 4 * N);
  };
  if (m_lineage.size() > limit())
  {
    std::vector<LineageStore::Id> ids(N);
    std::size_t best = 0;
    for (std::size_t i = 0; i < N; ++i)
    {
      ids[i] = m_particles[i].d.lineage;
      if (m_particles[i].log_w > m_particles[best].log_w) best = i;
    }
    if (lineageLag > 0 && m_step > lineageLag)
      m_lineage.collect(ids.data(), N, ids[best], m_step - lineageLag);
    else
      m_lineage.collect(ids.data(), N);
    // room for the steps until the next collection, and no more (no vector doubling)
    m_lineage.setCapacity(limit() + N);
    for (std::size_t i = 0; i < N; ++i) m_particles[i].d.lineage = ids[i];
  }
}

}  // namespace hmcl::pf
