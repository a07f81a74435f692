// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/eval/plots.h>
#include <mrpt/math/wrap2pi.h>
#include <mrpt/system/filesystem.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace hmcl::eval
{
namespace
{
std::string writeData(const std::string& prefix, std::size_t i, const Trajectory& t)
{
  const std::string dir = mrpt::system::extractFileDirectory(prefix);
  if (!dir.empty()) std::filesystem::create_directories(dir);
  const std::string f = prefix + "_data" + std::to_string(i) + ".txt";
  std::ofstream o(f);
  if (!o) throw std::runtime_error("cannot write plot data '" + f + "'");
  const double t0 = t.empty() ? 0.0 : t.front().t;
  // yaw unwrapped (continuous through +-180 deg), so headings near 180 deg plot as lines
  double yaw = t.empty() ? 0.0 : t.front().pose.yaw();
  for (const auto& p : t)
  {
    yaw += mrpt::math::wrapToPi(p.pose.yaw() - yaw);
    o << p.t - t0 << " " << p.pose.x() << " " << p.pose.y() << " " << p.pose.z() << " "
      << yaw * 180.0 / M_PI << "\n";
  }
  return f;
}

const char* kStyles[] = {"lw 2 lc rgb '#1a9850'",   "lw 1.5 dt 2 lc rgb '#d01c8b'",
                         "lw 1.5 lc rgb '#2166ac'", "lw 1.5 lc rgb '#d73027'",
                         "lw 1.5 lc rgb '#fdae61'", "lw 1.5 lc rgb '#542788'"};

void runGnuplot(const std::string& script)
{
  const std::string cmd = "gnuplot '" + script + "' 2>'" + script + ".log'";
  if (std::system(cmd.c_str()) != 0)
    throw std::runtime_error("gnuplot failed on '" + script + "' (see " + script + ".log)");
}

std::string esc(const std::string& s)
{
  std::string o;
  for (char c : s) o += (c == '_' ? std::string("\\\\_") : std::string(1, c));
  return o;
}
}  // namespace

std::vector<std::string> plot_trajectories(const std::string& prefix,
                                           const std::vector<NamedTrajectory>& trajs,
                                           const std::string& title, const TopViewBackground* bg)
{
  std::vector<std::string> files;
  for (std::size_t i = 0; i < trajs.size(); ++i)
    files.push_back(writeData(prefix, i, trajs[i].traj));
  const std::string axes = prefix + "_xyz_yaw.png", top = prefix + "_top.png";
  const std::string script = prefix + "_plot.gp";
  std::ofstream g(script);
  g << "set terminal pngcairo size 1000,1100 font ',10'\nset output '" << axes << "'\n"
    << "set multiplot layout 4,1 title '" << esc(title) << "'\nset grid\nset key outside right\n";
  const char* cols[] = {"2", "3", "4", "5"};
  const char* labels[] = {"x [m]", "y [m]", "z [m]", "yaw [deg]"};
  for (int a = 0; a < 4; ++a)
  {
    g << "set ylabel '" << labels[a] << "'\n"
      << (a == 3 ? "set xlabel 'time [s]'\n" : "unset xlabel\n");
    g << "plot ";
    for (std::size_t i = 0; i < trajs.size(); ++i)
      g << (i ? ", " : "") << "'" << files[i] << "' u 1:" << cols[a] << " w l " << kStyles[i % 6]
        << " t '" << esc(trajs[i].name) << "'";
    g << "\n";
  }
  g << "unset multiplot\n";
  g << "set terminal pngcairo size 900,800 font ',10'\nset output '" << top << "'\n"
    << "set title '" << esc(title) << " (top view)'\nset size ratio -1\nset grid\n"
    << "set xlabel 'x [m]'\nset ylabel 'y [m]'\nset key outside bottom center horizontal\nplot ";
  if (bg)
    g << "'" << bg->png << "' binary filetype=png dx=" << bg->cell << " dy=" << bg->cell
      << " origin=(" << bg->x0 << "," << bg->y0 << ") w rgbimage notitle, ";
  for (std::size_t i = 0; i < trajs.size(); ++i)
    g << (i ? ", " : "") << "'" << files[i] << "' u 2:3 w l " << kStyles[i % 6] << " t '"
      << esc(trajs[i].name) << "'";
  g << "\n";
  g.close();
  runGnuplot(script);
  return {axes, top};
}

std::string plot_errors(const std::string& prefix, const std::vector<NamedTrajectory>& trajs,
                        const std::string& title)
{
  if (trajs.size() < 2) throw std::invalid_argument("plot_errors: need ground truth + estimates");
  const auto& gt = trajs.front().traj;
  std::vector<std::string> files;
  for (std::size_t i = 1; i < trajs.size(); ++i)
  {
    const std::string f = prefix + "_err" + std::to_string(i) + ".txt";
    std::ofstream o(f);
    std::size_t j = 0;
    const double t0 = gt.empty() ? 0.0 : gt.front().t;
    for (const auto& e : trajs[i].traj)
    {
      while (j + 1 < gt.size() && std::abs(gt[j + 1].t - e.t) <= std::abs(gt[j].t - e.t)) ++j;
      if (gt.empty() || std::abs(gt[j].t - e.t) > 0.05) continue;
      o << e.t - t0 << " " << e.pose.distanceTo(gt[j].pose) << "\n";
    }
    files.push_back(f);
  }
  const std::string png = prefix + "_error.png", script = prefix + "_error.gp";
  std::ofstream g(script);
  g << "set terminal pngcairo size 1000,400 font ',10'\nset output '" << png << "'\n"
    << "set title '" << esc(title) << "'\nset grid\nset xlabel 'time [s]'\n"
    << "set ylabel 'translation error [m]'\nplot ";
  for (std::size_t i = 0; i < files.size(); ++i)
    g << (i ? ", " : "") << "'" << files[i] << "' u 1:2 w l " << kStyles[(i + 1) % 6] << " t '"
      << esc(trajs[i + 1].name) << "'";
  g << "\n";
  g.close();
  runGnuplot(script);
  return png;
}

std::string plot_filter_stats(const std::string& prefix,
                              const std::vector<std::pair<std::string, std::string>>& stats,
                              const std::string& title)
{
  std::vector<std::string> files;
  for (std::size_t i = 0; i < stats.size(); ++i)
  {
    const std::string& path = stats[i].second;
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open stats file '" + path + "'");
    std::string line;
    std::getline(in, line);
    std::vector<std::string> cols;
    {
      std::istringstream h(line);
      std::string c;
      while (std::getline(h, c, ',')) cols.push_back(c);
    }
    const auto col = [&](const char* name)
    {
      const auto it = std::find(cols.begin(), cols.end(), name);
      if (it == cols.end())
        throw std::runtime_error("stats file '" + path + "': no column '" + name + "'");
      return std::size_t(it - cols.begin());
    };
    const std::size_t cs = col("step"), cm = col("modes"), cp = col("particles");
    const std::string f = prefix + "_modes" + std::to_string(i) + ".txt";
    std::ofstream o(f);
    std::size_t row = 1;
    while (std::getline(in, line))
    {
      ++row;
      std::vector<std::string> v;
      std::istringstream r(line);
      std::string c;
      while (std::getline(r, c, ',')) v.push_back(c);
      if (v.size() != cols.size())
        throw std::runtime_error("stats file '" + path + "', line " + std::to_string(row) + ": " +
                                 std::to_string(v.size()) + " fields, the header has " +
                                 std::to_string(cols.size()));
      o << v[cs] << " " << v[cm] << " " << v[cp] << "\n";
    }
    files.push_back(f);
  }
  const std::string png = prefix + "_modes.png", script = prefix + "_modes.gp";
  std::ofstream g(script);
  g << "set terminal pngcairo size 1000,600 font ',10'\nset output '" << png << "'\n"
    << "set multiplot layout 2,1 title '" << esc(title) << "'\nset grid\n"
    << "set ylabel 'modes'\nset yrange [0:*]\nplot ";
  for (std::size_t i = 0; i < files.size(); ++i)
    g << (i ? ", " : "") << "'" << files[i] << "' u 1:2 w steps " << kStyles[(i + 1) % 6] << " t '"
      << esc(stats[i].first) << "'";
  g << "\nset xlabel 'step'\nset ylabel 'particles'\nset logscale y\nset yrange [*:*]\nplot ";
  for (std::size_t i = 0; i < files.size(); ++i)
    g << (i ? ", " : "") << "'" << files[i] << "' u 1:3 w steps " << kStyles[(i + 1) % 6] << " t '"
      << esc(stats[i].first) << "'";
  g << "\nunset multiplot\n";
  g.close();
  runGnuplot(script);
  return png;
}

}  // namespace hmcl::eval
