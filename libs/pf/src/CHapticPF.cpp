// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/pf/CHapticPF.h>
#include <mrpt/maps/CMultiMetricMap.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/poses/Lie/SE.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

namespace hmcl::pf
{
TLineageNode::~TLineageNode()
{
  auto p = std::move(parent);
  while (p && p.use_count() == 1)
  {
    auto next = std::move(p->parent);
    p = std::move(next);
  }
}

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
    p.d.history = std::make_shared<const TLineageNode>(x.asTPose(), 0u, nullptr);
    p.d.vcov = V0;
    p.log_w = 0;
  }
}

void CHapticPF::performSubstitution(const std::vector<size_t>& indx)
{
  mrpt::bayes::CParticleFilterDataImpl<
      CHapticPF, THapticParticleData::CParticleList>::performSubstitution(indx);
  for (auto& p : m_particles) p.log_w = 0;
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

  mrpt::poses::Lie::SE<3>::tangent_vector eps;
  for (auto& p : m_particles)
  {
    // --- prediction x_k = x_{k-1} (+) dx_k (+) Exp(eps) ---------------------------------
    if (noNoise)
      p.d.pose = p.d.pose + delta;
    else
    {
      sampleTangent(m_rng, L, eps);
      p.d.pose = p.d.pose + delta + mrpt::poses::Lie::SE<3>::exp(eps);
    }
    if (!marginal) continue;
    p.d.vcov += Q;
    if (!fc) continue;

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
    if (n > 0)
    {
      // At most 4 feet: fixed-capacity matrices, no heap allocation per particle.
      using MatN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 4, 4>;
      using MatN3 = Eigen::Matrix<double, Eigen::Dynamic, 3, 0, 4, 3>;
      using VecN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 4, 1>;
      const auto N = Eigen::Index(n);
      MatN3 H(N, 3);
      VecN rn(N);
      for (Eigen::Index i = 0; i < N; ++i)
      {
        H.row(i) << J[i][0], J[i][1], J[i][2];
        rn[i] = r[i];
      }
      const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, 4> PHt = p.d.vcov * H.transpose();
      MatN S = H * PHt;
      S.diagonal().array() += sigma2;
      const Eigen::LLT<MatN> llt(S);
      const VecN Sr = llt.solve(rn);
      const double logDetS = 2.0 * MatN(llt.matrixL()).diagonal().array().log().sum();
      logw += -0.5 * (rn.dot(Sr) + logDetS + double(n) * std::log(2 * M_PI));
      const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, 4> K =
          llt.solve(PHt.transpose()).transpose();
      const Eigen::Vector3d dlt = -K * rn;
      p.d.vcov = ((Eigen::Matrix3d::Identity() - K * H) * p.d.vcov).eval();
      p.d.vcov = (0.5 * (p.d.vcov + p.d.vcov.transpose())).eval();
      applyVerticalCorrection(p.d.pose, dlt[0], dlt[1], dlt[2]);
    }
    p.log_w += pw * logw;
  }

  // --- update: w *= p(z | x) from every map (the floor map's foot heights are already in
  // the marginal when the vertical components are marginalized) -----------------------------
  if (observation && map)
  {
    const auto* mm = dynamic_cast<const mrpt::maps::CMultiMetricMap*>(map);
    std::vector<const mrpt::maps::CMetricMap*> maps;
    if (mm)
      for (const auto& m : mm->maps) maps.push_back(m.get());
    else
      maps.push_back(map);
    for (auto& p : m_particles)
    {
      double l = 0;
      for (const auto* m : maps)
        for (const auto& o : *observation)
        {
          if (!o) continue;
          if (marginal && m == em && IS_CLASS(*o, hmcl::obs::CObservationFootContacts)) continue;
          l += m->computeObservationLikelihood(*o, p.d.pose);
        }
      p.log_w += pw * l;
    }
  }
  for (auto& p : m_particles)
    p.d.history =
        std::make_shared<const TLineageNode>(p.d.pose.asTPose(), m_step, std::move(p.d.history));
}

}  // namespace hmcl::pf
