// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/obs/increment_cov.h>
#include <hmcl/pf/MotionModel.h>
#include <mrpt/obs/CActionRobotMovement3D.h>

#include <cmath>

namespace hmcl::pf
{
namespace
{
using VerticalModel = TMotionModelOptions::VerticalModel;
const hmcl::common::TEnumName<VerticalModel> kVerticalNames[] = {
    {VerticalModel::Sampled, "sampled"}, {VerticalModel::Marginalized, "marginalized"}};
}  // namespace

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
  vertical = hmcl::common::enumValue(
      c.read_string(s, "vertical", enumName(vertical, kVerticalNames)), kVerticalNames, "vertical",
      "file " + hmcl::common::configFileName(c) + ", section [" + s + "]");
}

void TMotionModelOptions::dumpToTextStream(std::ostream& o) const
{
  o << "  cov_scale               = " << cov_scale << "\n"
    << "  extra_std_xy            = " << extra_std_xy << " m/step\n"
    << "  extra_std_z             = " << extra_std_z << " m/step\n"
    << "  extra_std_yaw_deg       = " << extra_std_yaw_deg << " deg/step\n"
    << "  extra_std_rollpitch_deg = " << extra_std_rollpitch_deg << " deg/step\n"
    << "  vertical                = " << hmcl::common::enumName(vertical, kVerticalNames) << "\n";
}

void dropVertical(Eigen::Matrix<double, 6, 6>& C)
{
  for (int i : {2, 3, 4})
  {
    C.row(i).setZero();
    C.col(i).setZero();
  }
}

TStepMotion stepMotion(const mrpt::obs::CActionCollection* action, const TMotionModelOptions& m,
                       bool marginalized)
{
  TStepMotion out;
  mrpt::obs::CActionRobotMovement3D::Ptr act;
  if (action) act = action->getActionByClass<mrpt::obs::CActionRobotMovement3D>();
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
  if (act)
  {
    out.delta = act->poseChange.mean;
    C = hmcl::obs::covToTangent(act->poseChange.cov, out.delta).asEigen() * m.cov_scale;
  }
  const double d2r = M_PI / 180.0;
  C(0, 0) += m.extra_std_xy * m.extra_std_xy;
  C(1, 1) += m.extra_std_xy * m.extra_std_xy;
  C(2, 2) += m.extra_std_z * m.extra_std_z;
  C(3, 3) += std::pow(m.extra_std_rollpitch_deg * d2r, 2);
  C(4, 4) += std::pow(m.extra_std_rollpitch_deg * d2r, 2);
  C(5, 5) += std::pow(m.extra_std_yaw_deg * d2r, 2);
  if (marginalized)
  {
    out.Q[0] = C(2, 2);
    out.Q[1] = out.Q[2] = 0.5 * (C(3, 3) + C(4, 4));
    dropVertical(C);
  }
  // the prediction: delta, and the Cholesky factor over the dimensions with noise
  auto& pp = out.pp;
  const auto& Rd = out.delta.getRotationMatrix();
  for (int k = 0; k < 9; ++k) pp.Rd[k] = Rd(k / 3, k % 3);
  pp.td[0] = out.delta.x(), pp.td[1] = out.delta.y(), pp.td[2] = out.delta.z();
  for (int d = 0; d < 6; ++d)
    if (C(d, d) > 0) pp.dims[pp.ndims++] = d;
  if (pp.ndims > 0)
  {
    Eigen::MatrixXd Cs(pp.ndims, pp.ndims);
    for (int a = 0; a < pp.ndims; ++a)
      for (int b = 0; b < pp.ndims; ++b) Cs(a, b) = C(pp.dims[a], pp.dims[b]);
    const Eigen::MatrixXd L = choleskyL(Cs);
    for (int a = 0; a < pp.ndims; ++a)
      for (int b = 0; b <= a; ++b) pp.L[a][b] = L(a, b);
  }
  return out;
}

}  // namespace hmcl::pf
