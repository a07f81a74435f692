// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/eval/trajectory.h>
#include <mrpt/math/CQuaternion.h>
#include <mrpt/math/wrap2pi.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace hmcl::eval
{
TumWriter::TumWriter(const std::string& file, bool flushEachPose)
    : m_file(file), m_flush(flushEachPose)
{
  m_out.open(file);
  if (!m_out) throw std::runtime_error("cannot write trajectory file '" + file + "'");
  m_out << "# timestamp tx ty tz qx qy qz qw\n" << std::fixed;
  if (m_flush) m_out.flush();
}

void TumWriter::write(const StampedPose& p)
{
  mrpt::math::CQuaternionDouble q;
  p.pose.getAsQuaternion(q);
  m_out << std::setprecision(6) << p.t << " " << p.pose.x() << " " << p.pose.y() << " "
        << p.pose.z() << " " << std::setprecision(9) << q.x() << " " << q.y() << " " << q.z() << " "
        << q.r() << "\n";
  if (m_flush) m_out.flush();
  if (!m_out) throw std::runtime_error("error writing trajectory file '" + m_file + "'");
}

void TumWriter::close()
{
  m_out.close();
  if (!m_out) throw std::runtime_error("error writing trajectory file '" + m_file + "'");
}

void save_tum(const std::string& file, const Trajectory& traj)
{
  TumWriter w(file);
  for (const auto& p : traj) w.write(p);
  w.close();
}

Trajectory load_tum(const std::string& file)
{
  std::ifstream f(file);
  if (!f) throw std::runtime_error("cannot open trajectory file '" + file + "'");
  Trajectory out;
  std::string line;
  std::size_t n = 0;
  while (std::getline(f, line))
  {
    ++n;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream s(line);
    double v[8];
    for (double& x : v)
      if (!(s >> x))
        throw std::runtime_error(file + ":" + std::to_string(n) +
                                 ": expected 8 numbers 't x y z qx qy qz qw'");
    std::string extra;
    if (s >> extra) throw std::runtime_error(file + ":" + std::to_string(n) + ": trailing text");
    for (double x : v)
      if (!std::isfinite(x))
        throw std::runtime_error(file + ":" + std::to_string(n) + ": non-finite value");
    const double qn = std::sqrt(v[4] * v[4] + v[5] * v[5] + v[6] * v[6] + v[7] * v[7]);
    if (qn < 1e-6) throw std::runtime_error(file + ":" + std::to_string(n) + ": zero quaternion");
    mrpt::math::CQuaternionDouble q(v[7] / qn, v[4] / qn, v[5] / qn, v[6] / qn);
    out.push_back({v[0], mrpt::poses::CPose3D(q, v[1], v[2], v[3])});
  }
  return out;
}

AteResult compute_ate(const Trajectory& gt, const Trajectory& est, double max_dt,
                      const std::function<bool(const mrpt::poses::CPose3D&)>& keep)
{
  AteResult r;
  if (gt.empty() || est.empty()) return r;
  std::vector<double> gtT(gt.size());
  for (std::size_t i = 0; i < gt.size(); ++i) gtT[i] = gt[i].t;
  for (const auto& e : est)
  {
    auto it = std::lower_bound(gtT.begin(), gtT.end(), e.t);
    std::size_t j = std::size_t(std::distance(gtT.begin(), it));
    if (j == gtT.size() || (j > 0 && std::abs(gtT[j - 1] - e.t) < std::abs(gtT[j] - e.t))) --j;
    if (std::abs(gtT[j] - e.t) > max_dt) continue;
    const auto& g = gt[j].pose;
    if (keep && !keep(g)) continue;
    const double dx = e.pose.x() - g.x(), dy = e.pose.y() - g.y(), dz = e.pose.z() - g.z();
    // ||trans(T^-1 That)|| = ||R^T (t_hat - t)|| = ||t_hat - t||
    const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
    r.ate += d;
    r.ate_x += std::abs(dx);
    r.ate_y += std::abs(dy);
    r.ate_z += std::abs(dz);
    r.ate_xy += std::hypot(dx, dy);
    r.yaw_deg += std::abs(mrpt::math::wrapToPi(e.pose.yaw() - g.yaw())) * 180.0 / M_PI;
    r.max = std::max(r.max, d);
    ++r.matched;
  }
  if (r.matched)
  {
    const double n = double(r.matched);
    r.ate /= n;
    r.ate_x /= n;
    r.ate_y /= n;
    r.ate_z /= n;
    r.ate_xy /= n;
    r.yaw_deg /= n;
  }
  return r;
}

Box2D parse_box(const std::string& s)
{
  Box2D b;
  char c1, c2, c3;
  std::istringstream is(s);
  if (!(is >> b.x_min >> c1 >> b.x_max >> c2 >> b.y_min >> c3 >> b.y_max) || c1 != ',' ||
      c2 != ',' || c3 != ',' || b.x_min > b.x_max || b.y_min > b.y_max)
    throw std::runtime_error("bad box '" + s + "': expected xmin,xmax,ymin,ymax");
  return b;
}

}  // namespace hmcl::eval
