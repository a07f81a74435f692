// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <mrpt/math/CMatrixFixed.h>
#include <mrpt/poses/CPose3D.h>

namespace hmcl::obs
{
/** A covariance for an odometry increment from its length alone (MRPT order x, y, z, yaw,
 *  pitch, roll; diagonal): what an estimator reports per step (the simulator), or what the
 *  live driver assumes when the robot reports none. */
struct TIncrementCovModel
{
  double std_xy = 0.003;            ///< [m] per step ...
  double std_xy_per_m = 0.05;       ///< ... plus this per m of step
  double std_z = 0.003;             ///< [m] per step ...
  double std_z_per_m = 0.05;        ///< ... plus this per m of step
  double std_yaw_deg = 0.15;        ///< [deg] per step
  double std_rollpitch_deg = 0.05;  ///< [deg] per step

  mrpt::math::CMatrixDouble66 covariance(double stepLength) const;
};

/** The covariance of an increment `delta` (MRPT's, as CActionRobotMovement3D holds it: of
 *  its [x y z yaw pitch roll], the translation in the frame before it) as the covariance of
 *  the tangent perturbation eps in delta (+) Exp(eps), order [x y z rx ry rz]: the
 *  translation block turned into the frame after delta (R_delta^T), the angles mapped to
 *  rotation components (first order, exact for small increments of roll and pitch). This
 *  is how the filter reads the odometry's covariance. */
mrpt::math::CMatrixDouble66 covToTangent(const mrpt::math::CMatrixDouble66& cov,
                                         const mrpt::poses::CPose3D& delta);

/** The inverse of covToTangent: a tangent covariance of an increment as the MRPT covariance
 *  to store in a CActionRobotMovement3D. */
mrpt::math::CMatrixDouble66 tangentToCov(const mrpt::math::CMatrixDouble66& tangentCov,
                                         const mrpt::poses::CPose3D& delta);
}  // namespace hmcl::obs
