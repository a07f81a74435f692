// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/kernels/kernels.h>
#include <mrpt/config/CLoadableOptions.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/poses/CPose3D.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>

namespace hmcl::pf
{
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

/** One step's motion as the prediction kernel applies it: the odometry increment (none
 *  without a CActionRobotMovement3D) and the Cholesky factor of its noise in the tangent
 *  space [x y z rx ry rz], over the dimensions that have any (TMotionModelOptions). With a
 *  marginalized vertical state, the z, rx and ry noise goes into each particle's Gaussian
 *  instead: `Q`, the variances of z and of roll and pitch. */
struct TStepMotion
{
  mrpt::poses::CPose3D delta;
  hmcl::kernels::TPredictParams pp;
  double Q[3] = {0, 0, 0};
};
TStepMotion stepMotion(const mrpt::obs::CActionCollection* action, const TMotionModelOptions& m,
                       bool marginalized);

/** Lower Cholesky factor of a PSD matrix (tiny jitter when it is only semi-definite). */
template <class Matrix>
Matrix choleskyL(const Matrix& C)
{
  Eigen::LLT<Matrix> llt(C);
  if (llt.info() == Eigen::Success) return llt.matrixL();
  Matrix J = C;
  J.diagonal().array() += 1e-12 + 1e-9 * C.diagonal().cwiseAbs().maxCoeff();
  llt.compute(J);
  if (llt.info() != Eigen::Success)
    throw std::runtime_error("motion model: odometry covariance is not positive semi-definite");
  return llt.matrixL();
}

/** Removes z, rx, ry (tangent 2, 3, 4) from a covariance: they are marginalized. */
void dropVertical(Eigen::Matrix<double, 6, 6>& C);

}  // namespace hmcl::pf
