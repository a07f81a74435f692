// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/pf/CHapticPF.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <mrpt/maps/CMultiMetricMap.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/poses/Lie/SE.h>

#include <Eigen/Cholesky>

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
  hmcl::common::checkKnownKeys(c, s, {"cov_scale", "extra_std_xy", "extra_std_z",
                                      "extra_std_yaw_deg", "extra_std_rollpitch_deg",
                                      "contact_proposal"});
  cov_scale = readDoubleInRange(c, s, "cov_scale", cov_scale, 0.0, 1e6);
  extra_std_xy = readDoubleInRange(c, s, "extra_std_xy", extra_std_xy, 0.0, 10.0);
  extra_std_z = readDoubleInRange(c, s, "extra_std_z", extra_std_z, 0.0, 10.0);
  extra_std_yaw_deg = readDoubleInRange(c, s, "extra_std_yaw_deg", extra_std_yaw_deg, 0.0, 180.0);
  extra_std_rollpitch_deg =
      readDoubleInRange(c, s, "extra_std_rollpitch_deg", extra_std_rollpitch_deg, 0.0, 180.0);
  {
    const std::string v = c.read_string(s, "contact_proposal", "plane");
    if (v == "none") contact_proposal = ContactProposal::None;
    else if (v == "z") contact_proposal = ContactProposal::Z;
    else if (v == "plane") contact_proposal = ContactProposal::Plane;
    else
      throw std::runtime_error("file " + hmcl::common::configFileName(c) + ", section [" + s +
                               "]: key 'contact_proposal' must be none, z or plane, not '" + v + "'");
  }
}

void TMotionModelOptions::dumpToTextStream(std::ostream& o) const
{
  o << "  cov_scale               = " << cov_scale << "\n"
    << "  extra_std_xy            = " << extra_std_xy << " m/step\n"
    << "  extra_std_z             = " << extra_std_z << " m/step\n"
    << "  extra_std_yaw_deg       = " << extra_std_yaw_deg << " deg/step\n"
    << "  extra_std_rollpitch_deg = " << extra_std_rollpitch_deg << " deg/step\n"
    << "  contact_proposal        = "
    << (contact_proposal == ContactProposal::None ? "none"
                                                   : contact_proposal == ContactProposal::Z ? "z" : "plane")
    << "\n";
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
  if (const auto* e = dynamic_cast<const hmcl::maps::CElevationGridMap*>(map)) return e;
  if (const auto* mm = dynamic_cast<const mrpt::maps::CMultiMetricMap*>(map))
    if (auto e = mm->mapByClass<hmcl::maps::CElevationGridMap>()) return e.get();
  return nullptr;
}

void CHapticPF::resetGaussian(const mrpt::poses::CPose3D& mean,
                              const mrpt::math::CMatrixDouble66& covTangent, std::size_t N)
{
  if (N == 0) throw std::invalid_argument("CHapticPF: particle count must be > 0");
  const Eigen::Matrix<double, 6, 6> L = choleskyL(covTangent.asEigen());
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
    p.log_w = 0;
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

void CHapticPF::prediction_and_update_pfStandardProposal(
    const mrpt::obs::CActionCollection* action, const mrpt::obs::CSensoryFrame* observation,
    const mrpt::bayes::CParticleFilter::TParticleFilterOptions& PF_options)
{
  ++m_step;
  // --- prediction ---------------------------------------------------------------------
  mrpt::obs::CActionRobotMovement3D::Ptr act;
  if (action)
    act = action->getActionByClass<mrpt::obs::CActionRobotMovement3D>();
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
  const bool noNoise = C.isZero(0.0);
  const Eigen::Matrix<double, 6, 6> L = noNoise ? C : choleskyL(C);

  mrpt::poses::Lie::SE<3>::tangent_vector eps;
  for (auto& p : m_particles)
  {
    if (noNoise)
      p.d.pose = p.d.pose + delta;
    else
    {
      sampleTangent(m_rng, L, eps);
      p.d.pose = p.d.pose + delta + mrpt::poses::Lie::SE<3>::exp(eps);
    }
  }

  // --- z proposal from the contacts ---------------------------------------------------
  if (motion.contact_proposal != TMotionModelOptions::ContactProposal::None && observation)
  {
    const auto* em = elevationMap();
    const auto fc = observation->getObservationByClass<hmcl::obs::CObservationFootContacts>();
    if (em && fc)
    {
      const bool plane = motion.contact_proposal == TMotionModelOptions::ContactProposal::Plane;
      for (auto& p : m_particles)
      {
        double dz;
        if (plane)
          em->fitContactPlane(*fc, p.d.pose);
        else if (em->verticalOffset(*fc, p.d.pose, dz))
          p.d.pose.z(p.d.pose.z() - dz);
      }
    }
  }

  // --- update ---------------------------------------------------------------------------
  if (observation && map)
  {
    const double pw = PF_options.powFactor;
    for (auto& p : m_particles)
      p.log_w += pw * observationLogLikelihood(*observation, p.d.pose);
  }
  for (auto& p : m_particles)
    p.d.history = std::make_shared<const TLineageNode>(p.d.pose.asTPose(), m_step,
                                                       std::move(p.d.history));
}

}  // namespace hmcl::pf
