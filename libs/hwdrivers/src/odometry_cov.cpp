// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/hwdrivers/odometry_cov.h>
#include <mrpt/math/CQuaternion.h>
#include <mrpt/poses/CPose3DQuat.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hmcl::hwdrivers
{
mrpt::poses::CPose3D toPose(const protocol::Pose7& p)
{
  // normalized first: the protocol takes a norm within 1e-3 of 1, MRPT's constructor only a
  // squared norm within 1e-3 (it throws on the rest)
  const double n = std::sqrt(p.qw * p.qw + p.qx * p.qx + p.qy * p.qy + p.qz * p.qz);
  if (!(n > 0) || !std::isfinite(n))
    throw std::invalid_argument("toPose: quaternion of norm " + std::to_string(n));
  mrpt::math::CQuaternionDouble q(p.qw / n, p.qx / n, p.qy / n, p.qz / n);
  return mrpt::poses::CPose3D(mrpt::poses::CPose3DQuat(p.x, p.y, p.z, q));
}

protocol::Pose7 toPose7(const mrpt::poses::CPose3D& p)
{
  mrpt::math::CQuaternionDouble q;
  p.getAsQuaternion(q);
  return {p.x(), p.y(), p.z(), q.r(), q.x(), q.y(), q.z()};
}

mrpt::math::CMatrixDouble66 unpackCov(const protocol::Cov21& c)
{
  mrpt::math::CMatrixDouble66 m;
  std::size_t k = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) m(i, j) = m(j, i) = c[k++];
  return m;
}

protocol::Cov21 packCov(const mrpt::math::CMatrixDouble66& m)
{
  protocol::Cov21 c;
  std::size_t k = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) c[k++] = 0.5 * (m(i, j) + m(j, i));
  return c;
}

mrpt::math::CMatrixDouble66 adjoint(const mrpt::poses::CPose3D& T)
{
  const auto& R = T.getRotationMatrix().asEigen();
  Eigen::Matrix3d tx;
  tx << 0, -T.z(), T.y(), T.z(), 0, -T.x(), -T.y(), T.x(), 0;
  mrpt::math::CMatrixDouble66 A;
  A.setZero();
  A.asEigen().block<3, 3>(0, 0) = R;
  A.asEigen().block<3, 3>(0, 3) = tx * R;
  A.asEigen().block<3, 3>(3, 3) = R;
  return A;
}

mrpt::math::CMatrixDouble66 incrementCovTangent(const mrpt::math::CMatrixDouble66& prevCov,
                                                const mrpt::math::CMatrixDouble66& cov,
                                                const mrpt::poses::CPose3D& D, double floor,
                                                bool* repaired)
{
  const Eigen::Matrix<double, 6, 6> A = adjoint(-D).asEigen();
  Eigen::Matrix<double, 6, 6> Q = cov.asEigen() - A * prevCov.asEigen() * A.transpose();
  Q = 0.5 * (Q + Q.transpose()).eval();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(Q);
  Eigen::Matrix<double, 6, 1> ev = es.eigenvalues();
  // rounding of S_k - A S_{k-1} A^T is relative to the size of S_k
  const double tol = 1e-12 * std::max(1.0, cov.asEigen().cwiseAbs().maxCoeff());
  bool fixed = false;
  for (int i = 0; i < 6; ++i)
    if (ev(i) < floor)
    {
      fixed = fixed || ev(i) < -tol;
      ev(i) = floor;
    }
  if (repaired) *repaired = fixed;
  mrpt::math::CMatrixDouble66 out;
  out.asEigen() = es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
  return out;
}

}  // namespace hmcl::hwdrivers
