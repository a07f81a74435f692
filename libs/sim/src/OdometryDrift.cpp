// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/sim/OdometryDrift.h>
#include <mrpt/math/wrap2pi.h>

#include <cmath>

namespace hmcl::sim
{
namespace
{
constexpr double kD2R = M_PI / 180.0;
}

void TOdometryDriftOptions::loadFromConfigFile(const mrpt::config::CConfigFileBase& c,
                                               const std::string& s)
{
  using hmcl::common::readDoubleInRange;
  hmcl::common::checkKnownKeys(c, s,
                               {"gyro_bias_deg_s", "gyro_bias_rw_deg_s", "yaw_rw_deg",
                                "xy_scale_error", "xy_rw", "z_drift_per_m", "z_drift_per_s", "z_rw",
                                "rollpitch_std_deg", "rollpitch_tau_s", "slip_error_gain"});
  gyro_bias_deg_s = readDoubleInRange(c, s, "gyro_bias_deg_s", gyro_bias_deg_s, -10, 10);
  gyro_bias_rw_deg_s = readDoubleInRange(c, s, "gyro_bias_rw_deg_s", gyro_bias_rw_deg_s, 0, 10);
  yaw_rw_deg = readDoubleInRange(c, s, "yaw_rw_deg", yaw_rw_deg, 0, 10);
  xy_scale_error = readDoubleInRange(c, s, "xy_scale_error", xy_scale_error, -0.5, 0.5);
  xy_rw = readDoubleInRange(c, s, "xy_rw", xy_rw, 0, 1);
  z_drift_per_m = readDoubleInRange(c, s, "z_drift_per_m", z_drift_per_m, -1, 1);
  z_drift_per_s = readDoubleInRange(c, s, "z_drift_per_s", z_drift_per_s, -1, 1);
  z_rw = readDoubleInRange(c, s, "z_rw", z_rw, 0, 1);
  rollpitch_std_deg = readDoubleInRange(c, s, "rollpitch_std_deg", rollpitch_std_deg, 0, 45);
  rollpitch_tau_s = readDoubleInRange(c, s, "rollpitch_tau_s", rollpitch_tau_s, 1e-3, 1e6);
  slip_error_gain = readDoubleInRange(c, s, "slip_error_gain", slip_error_gain, 0, 10);
}

void TOdometryDriftOptions::dumpToTextStream(std::ostream& o) const
{
  o << "  gyro_bias = " << gyro_bias_deg_s << " deg/s (rw " << gyro_bias_rw_deg_s
    << "), yaw_rw = " << yaw_rw_deg << " deg/sqrt(s)\n"
    << "  xy_scale_error = " << xy_scale_error << ", xy_rw = " << xy_rw << " m/sqrt(m)\n"
    << "  z_drift = " << z_drift_per_m << " m/m + " << z_drift_per_s << " m/s, z_rw = " << z_rw
    << " m/sqrt(m)\n"
    << "  rollpitch error = " << rollpitch_std_deg << " deg (tau " << rollpitch_tau_s
    << " s), slip_error_gain = " << slip_error_gain << "\n";
}

void TReportedCovOptions::loadFromConfigFile(const mrpt::config::CConfigFileBase& c,
                                             const std::string& s)
{
  using hmcl::common::readDoubleInRange;
  hmcl::common::checkKnownKeys(
      c, s, {"std_xy", "std_xy_per_m", "std_z", "std_z_per_m", "std_yaw_deg", "std_rollpitch_deg"});
  std_xy = readDoubleInRange(c, s, "std_xy", std_xy, 1e-6, 10);
  std_xy_per_m = readDoubleInRange(c, s, "std_xy_per_m", std_xy_per_m, 0, 10);
  std_z = readDoubleInRange(c, s, "std_z", std_z, 1e-6, 10);
  std_z_per_m = readDoubleInRange(c, s, "std_z_per_m", std_z_per_m, 0, 10);
  std_yaw_deg = readDoubleInRange(c, s, "std_yaw_deg", std_yaw_deg, 1e-6, 90);
  std_rollpitch_deg = readDoubleInRange(c, s, "std_rollpitch_deg", std_rollpitch_deg, 1e-6, 90);
}

void TReportedCovOptions::dumpToTextStream(std::ostream& o) const
{
  o << "  std_xy = " << std_xy << " m + " << std_xy_per_m << " x step, std_z = " << std_z << " m + "
    << std_z_per_m << " x step\n  std_yaw = " << std_yaw_deg
    << " deg, std_rollpitch = " << std_rollpitch_deg << " deg (per step)\n";
}

OdometryDrift::OdometryDrift(const TOdometryDriftOptions& o, uint32_t seed) : m_o(o), m_rng(seed) {}

void OdometryDrift::reset(const mrpt::poses::CPose3D& truePose)
{
  m_prevTrue = truePose;
  m_odo = truePose;
  m_yawErr = 0;
  m_bias = m_o.gyro_bias_deg_s * kD2R;
  m_rollErr = m_pitchErr = 0;
}

void OdometryDrift::carry(const mrpt::poses::CPose3D& truePose)
{
  // the odometry's yaw is the true yaw plus its error: the error takes the carried turn
  m_yawErr = mrpt::math::wrapToPi(m_yawErr - (truePose.yaw() - m_prevTrue.yaw()));
  m_prevTrue = truePose;
}

const mrpt::poses::CPose3D& OdometryDrift::step(const mrpt::poses::CPose3D& truePose, double dt,
                                                double slipX, double slipY)
{
  const double dx = truePose.x() - m_prevTrue.x(), dy = truePose.y() - m_prevTrue.y();
  const double dz = truePose.z() - m_prevTrue.z();
  const double d = std::hypot(dx, dy);
  // Yaw: integrate the gyro bias and rate noise.
  m_bias += m_o.gyro_bias_rw_deg_s * kD2R * std::sqrt(dt) * m_rng.drawGaussian1D_normalized();
  m_yawErr +=
      m_bias * dt + m_o.yaw_rw_deg * kD2R * std::sqrt(dt) * m_rng.drawGaussian1D_normalized();
  // xy: the displacement seen through the yaw error, scaled, plus a random walk.
  const double c = std::cos(m_yawErr), s = std::sin(m_yawErr), k = 1.0 + m_o.xy_scale_error;
  const double ex = dx + m_o.slip_error_gain * slipX, ey = dy + m_o.slip_error_gain * slipY;
  const double sq = std::sqrt(d);
  const double ox =
      m_odo.x() + k * (c * ex - s * ey) + m_o.xy_rw * sq * m_rng.drawGaussian1D_normalized();
  const double oy =
      m_odo.y() + k * (s * ex + c * ey) + m_o.xy_rw * sq * m_rng.drawGaussian1D_normalized();
  const double oz = m_odo.z() + dz + m_o.z_drift_per_m * d + m_o.z_drift_per_s * dt +
                    m_o.z_rw * sq * m_rng.drawGaussian1D_normalized();
  // Roll/pitch: first-order Gauss-Markov error around the truth.
  const double a = std::exp(-dt / m_o.rollpitch_tau_s);
  const double q = m_o.rollpitch_std_deg * kD2R * std::sqrt(1 - a * a);
  m_rollErr = a * m_rollErr + q * m_rng.drawGaussian1D_normalized();
  m_pitchErr = a * m_pitchErr + q * m_rng.drawGaussian1D_normalized();
  m_odo = mrpt::poses::CPose3D(ox, oy, oz, truePose.yaw() + m_yawErr, truePose.pitch() + m_pitchErr,
                               truePose.roll() + m_rollErr);
  m_prevTrue = truePose;
  return m_odo;
}

}  // namespace hmcl::sim
