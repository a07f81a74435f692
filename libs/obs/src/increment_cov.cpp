// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/obs/increment_cov.h>

#include <Eigen/Dense>
#include <cmath>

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

mrpt::math::CMatrixDouble66 TIncrementCovModel::covariance(double d) const
{
  constexpr double kD2R = M_PI / 180.0;
  mrpt::math::CMatrixDouble66 c;
  c.setZero();
  const double sxy = std_xy + std_xy_per_m * d, sz = std_z + std_z_per_m * d;
  c(0, 0) = c(1, 1) = sxy * sxy;
  c(2, 2) = sz * sz;
  c(3, 3) = std::pow(std_yaw_deg * kD2R, 2);
  c(4, 4) = c(5, 5) = std::pow(std_rollpitch_deg * kD2R, 2);
  return c;
}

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
