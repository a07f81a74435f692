// SPDX-License-Identifier: BSD-3-Clause
// OutputWriter: stats.csv, hypotheses.csv and probes.csv, each header and its rows from one
// table of columns, checked against literal rows; the run's files.
#include <gtest/gtest.h>
#include <hmcl/localize/OutputWriter.h>
#include <mrpt/system/filesystem.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

namespace
{
std::string readFile(const std::string& f)
{
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
std::size_t fields(const std::string& line)
{
  return std::size_t(std::count(line.begin(), line.end(), ',')) + 1;
}

hmcl::pf::TStepResult aStep()
{
  hmcl::pf::TStepResult r;
  r.estimate = mrpt::poses::CPose3D(1.5, -0.25, 0.45, M_PI / 2, 0, 0);
  r.ess = 0.5;
  r.weights_variance = 1e-7;
  r.resampled = true;
  r.std_x = 0.1, r.std_y = 0.2, r.std_z = 0.01, r.std_yaw_deg = 1.5, r.std_xy = 0.158;
  r.particles = 2000;
  r.fit.logLik = -3.25, r.fit.mean = -3, r.fit.sd = 0.5, r.fit.fast = 0.01, r.fit.slow = 0.02;
  r.fit.dropped = true;
  hmcl::pf::THypothesis h;
  h.weight = 0.75, h.particles = 1500, h.x = 1.5, h.y = -0.25, h.yaw = M_PI / 2;
  h.cov(0, 0) = 0.01, h.cov(1, 1) = 0.04, h.cov(2, 2) = std::pow(M_PI / 180, 2);
  h.cov(0, 1) = h.cov(1, 0) = 0.001;
  r.hypotheses = {h};
  return r;
}
}  // namespace

TEST(OutputWriter, StatsHeaderAndRowComeFromOneTable)
{
  const auto r = aStep();
  std::ostringstream head, row;
  const auto& t = hmcl::localize::OutputWriter::statsColumns();
  t.header(head);
  t.row(row, {7, 12.3456, 4, 0, r});
  EXPECT_EQ(head.str(),
            "step,t,ess,weights_variance,resampled,zonly,std_x,std_y,std_z,std_yaw_deg,std_xy,"
            "contacts,probes,particles,log_lik,fit_mean,fit_sd,surprising,fit_fast,fit_slow,"
            "injected,modes,from_mode,rival,rival_log_odds,verdict\n");
  EXPECT_EQ(row.str(),
            "7,12.346,0.500000,0.000000,1,0,0.100000,0.200000,0.010000,1.500000,0.158000,4,0,"
            "2000,-3.250000,-3.000000,0.500000,0,0.010000,0.020000,0,1,0,0,0.000000,-1\n");
  EXPECT_EQ(fields(head.str()), t.size());
  EXPECT_EQ(fields(row.str()), t.size());
}

TEST(OutputWriter, HypothesesAndProbesRows)
{
  const auto r = aStep();
  std::ostringstream h, p;
  hmcl::localize::OutputWriter::hypothesesColumns().row(h, {7, 12.3456, 0, r.hypotheses[0]});
  // 6 significant digits, the time with 3
  EXPECT_EQ(h.str(), "7,12.3,0,0.75,1500,1.5,-0.25,90,0.1,0.2,1,0.001,0,0\n");
  hmcl::localize::OutputWriter::probesColumns().row(p, {7, 12.3456, 4, 1, r});
  EXPECT_EQ(p.str(), "7,12.346,1,0.100000,0.200000,0.158000,0.500000\n");
}

TEST(OutputWriter, PerStepFilesAndTheRunsFiles)
{
  const std::string d = mrpt::system::getTempFileName() + "_out";
  mrpt::system::createDirectory(d);
  const auto r = aStep();
  {
    hmcl::localize::OutputWriter w(d, false);
    w.write({0, 1.0, 4, 0, r});
    EXPECT_FALSE(mrpt::system::fileExists(d + "/probes.csv"));  // no probing contact yet
    w.write({1, 2.0, 4, 1, r});
    w.close();
  }
  std::istringstream stats(readFile(d + "/stats.csv"));
  std::string line;
  std::size_t rows = 0;
  for (std::getline(stats, line); std::getline(stats, line); ++rows)
    EXPECT_EQ(fields(line), hmcl::localize::OutputWriter::statsColumns().size()) << line;
  EXPECT_EQ(rows, 2u);
  const std::string tum = readFile(d + "/estimate.tum");
  EXPECT_EQ(std::count(tum.begin(), tum.end(), '\n'), 3) << tum;  // a comment, two poses
  EXPECT_EQ(readFile(d + "/probes.csv"),
            "step,t,probe_contacts,std_x,std_y,std_xy,ess\n"
            "1,2.000,1,0.100000,0.200000,0.158000,0.500000\n");

  hmcl::localize::TLocalizeResult res;
  res.estimate = res.odometry = res.best = {{1.0, r.estimate}, {2.0, r.estimate}};
  hmcl::localize::OutputWriter::writeRun(d, res);
  EXPECT_TRUE(mrpt::system::fileExists(d + "/best_trajectory.tum"));
  EXPECT_FALSE(mrpt::system::fileExists(d + "/ate.json"));  // no ground truth
  res.has_ground_truth = true;
  res.ground_truth = res.estimate;
  res.ate["estimate"] = hmcl::eval::compute_ate(res.ground_truth, res.estimate);
  hmcl::localize::OutputWriter::writeRun(d, res);
  const auto json = readFile(d + "/ate.json");
  EXPECT_NE(json.find("\"estimate\": {\"ate\": 0,"), std::string::npos) << json;
  EXPECT_NE(json.find("\"matched\": 2}"), std::string::npos) << json;
}
