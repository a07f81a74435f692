// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/hwdrivers/protocol.h>
#include <mrpt/math/CMatrixFixed.h>
#include <mrpt/poses/CPose3D.h>

namespace hmcl::hwdrivers
{
/** Pose of the wire format (position + unit quaternion w x y z) as an MRPT pose. */
mrpt::poses::CPose3D toPose(const protocol::Pose7& p);
protocol::Pose7 toPose7(const mrpt::poses::CPose3D& p);

/** 6x6 symmetric matrix from / to the protocol's upper-triangle packing. */
mrpt::math::CMatrixDouble66 unpackCov(const protocol::Cov21& c);
protocol::Cov21 packCov(const mrpt::math::CMatrixDouble66& m);

/** Adjoint of SE(3) for tangent vectors (x, y, z, rx, ry, rz):
 *  T Exp(e) T^-1 = Exp(Ad(T) e), Ad(T) = [R, [t]x R; 0, R]. */
mrpt::math::CMatrixDouble66 adjoint(const mrpt::poses::CPose3D& T);

/** Covariance of the increment D = T_{k-1}^-1 T_k as a right perturbation of D, from the
 *  covariances the robot reports for T_{k-1} and T_k (right perturbations of each pose):
 *  S_k = Ad(D^-1) S_{k-1} Ad(D^-1)^T + Q  =>  Q = S_k - Ad(D^-1) S_{k-1} Ad(D^-1)^T,
 *  made symmetric and positive semi-definite (eigenvalues below `floor` raised to it);
 *  `repaired` is set when an eigenvalue had to be raised by more than rounding. */
mrpt::math::CMatrixDouble66 incrementCovTangent(const mrpt::math::CMatrixDouble66& prevCov,
                                                const mrpt::math::CMatrixDouble66& cov,
                                                const mrpt::poses::CPose3D& D, double floor,
                                                bool* repaired = nullptr);

}  // namespace hmcl::hwdrivers
