// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/obs/increment_cov.h>

#include <Eigen/Dense>

namespace hmcl::obs
{
namespace
{
/** tangent = M * mrpt. M is orthogonal (a rotation block and a permutation). */
Eigen::Matrix<double, 6, 6> mrptToTangent(const mrpt::poses::CPose3D& delta)
{
  // MRPT order: 0 x, 1 y, 2 z, 3 yaw, 4 pitch, 5 roll; tangent: x y z rx(roll) ry(pitch) rz(yaw)
  static const int perm[6] = {0, 1, 2, 5, 4, 3};
  Eigen::Matrix<double, 6, 6> M = Eigen::Matrix<double, 6, 6>::Zero();
  const auto& R = delta.getRotationMatrix();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M(i, perm[j]) = R(j, i);  // R^T
  for (int i = 3; i < 6; ++i) M(i, perm[i]) = 1;
  return M;
}
}  // namespace

mrpt::math::CMatrixDouble66 covToTangent(const mrpt::math::CMatrixDouble66& cov,
                                         const mrpt::poses::CPose3D& delta)
{
  const auto M = mrptToTangent(delta);
  mrpt::math::CMatrixDouble66 t;
  t.asEigen() = M * cov.asEigen() * M.transpose();
  return t;
}

mrpt::math::CMatrixDouble66 tangentToCov(const mrpt::math::CMatrixDouble66& tangentCov,
                                         const mrpt::poses::CPose3D& delta)
{
  const auto M = mrptToTangent(delta);
  mrpt::math::CMatrixDouble66 c;
  c.asEigen() = M.transpose() * tangentCov.asEigen() * M;
  return c;
}
}  // namespace hmcl::obs
