// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/localize/OutputWriter.h>

#include <cmath>
#include <iomanip>
#include <stdexcept>

namespace hmcl::localize
{
namespace
{
/** A step's time: 3 digits after the point. */
void writeTime(std::ostream& o, double t)
{
  const auto p = o.precision(3);
  o << t;
  o.precision(p);
}
int verdict(const hmcl::pf::TFitStats& f)
{
  return f.adopted ? 1 : f.dropped ? -1 : 0;
}
double deg(double rad)
{
  return rad * 180 / M_PI;
}
}  // namespace

const CsvTable<TStepRecord>& OutputWriter::statsColumns()
{
  using O = std::ostream;
  using S = TStepRecord;
  static const CsvTable<TStepRecord> t(
      {{"step", [](O& o, const S& s) { o << s.k; }},
       {"t", [](O& o, const S& s) { writeTime(o, s.t); }},
       {"ess", [](O& o, const S& s) { o << s.r.ess; }},
       {"weights_variance", [](O& o, const S& s) { o << s.r.weights_variance; }},
       {"resampled", [](O& o, const S& s) { o << int(s.r.resampled); }},
       {"zonly", [](O& o, const S& s) { o << int(s.r.zonly); }},
       {"std_x", [](O& o, const S& s) { o << s.r.std_x; }},
       {"std_y", [](O& o, const S& s) { o << s.r.std_y; }},
       {"std_z", [](O& o, const S& s) { o << s.r.std_z; }},
       {"std_yaw_deg", [](O& o, const S& s) { o << s.r.std_yaw_deg; }},
       {"std_xy", [](O& o, const S& s) { o << s.r.std_xy; }},
       {"contacts", [](O& o, const S& s) { o << s.contacts; }},
       {"probes", [](O& o, const S& s) { o << s.probes; }},
       {"particles", [](O& o, const S& s) { o << s.r.particles; }},
       {"log_lik", [](O& o, const S& s) { o << s.r.fit.logLik; }},
       {"fit_mean", [](O& o, const S& s) { o << s.r.fit.mean; }},
       {"fit_sd", [](O& o, const S& s) { o << s.r.fit.sd; }},
       {"surprising", [](O& o, const S& s) { o << int(s.r.fit.surprising); }},
       {"fit_fast", [](O& o, const S& s) { o << s.r.fit.fast; }},
       {"fit_slow", [](O& o, const S& s) { o << s.r.fit.slow; }},
       {"injected", [](O& o, const S& s) { o << s.r.fit.injected; }},
       {"modes", [](O& o, const S& s) { o << s.r.hypotheses.size(); }},
       {"from_mode", [](O& o, const S& s) { o << int(s.r.fromMode); }},
       {"rival", [](O& o, const S& s) { o << s.r.fit.rival; }},
       {"rival_log_odds", [](O& o, const S& s) { o << s.r.fit.rivalLogOdds; }},
       {"verdict", [](O& o, const S& s) { o << verdict(s.r.fit); }}},
      std::ios_base::fixed);
  return t;
}

const CsvTable<THypothesisRecord>& OutputWriter::hypothesesColumns()
{
  using O = std::ostream;
  using H = THypothesisRecord;
  static const CsvTable<THypothesisRecord> t(
      {{"step", [](O& o, const H& h) { o << h.k; }},
       {"t", [](O& o, const H& h) { writeTime(o, h.t); }},
       {"mode", [](O& o, const H& h) { o << h.mode; }},
       {"weight", [](O& o, const H& h) { o << h.h.weight; }},
       {"particles", [](O& o, const H& h) { o << h.h.particles; }},
       {"x", [](O& o, const H& h) { o << h.h.x; }},
       {"y", [](O& o, const H& h) { o << h.h.y; }},
       {"yaw_deg", [](O& o, const H& h) { o << deg(h.h.yaw); }},
       {"std_x", [](O& o, const H& h) { o << std::sqrt(h.h.cov(0, 0)); }},
       {"std_y", [](O& o, const H& h) { o << std::sqrt(h.h.cov(1, 1)); }},
       {"std_yaw_deg", [](O& o, const H& h) { o << deg(std::sqrt(h.h.cov(2, 2))); }},
       {"cov_xy", [](O& o, const H& h) { o << h.h.cov(0, 1); }},
       {"cov_x_yaw", [](O& o, const H& h) { o << h.h.cov(0, 2); }},
       {"cov_y_yaw", [](O& o, const H& h) { o << h.h.cov(1, 2); }}},
      std::ios_base::fmtflags{});
  return t;
}

const CsvTable<TStepRecord>& OutputWriter::probesColumns()
{
  using O = std::ostream;
  using S = TStepRecord;
  static const CsvTable<TStepRecord> t({{"step", [](O& o, const S& s) { o << s.k; }},
                                        {"t", [](O& o, const S& s) { writeTime(o, s.t); }},
                                        {"probe_contacts", [](O& o, const S& s) { o << s.probes; }},
                                        {"std_x", [](O& o, const S& s) { o << s.r.std_x; }},
                                        {"std_y", [](O& o, const S& s) { o << s.r.std_y; }},
                                        {"std_xy", [](O& o, const S& s) { o << s.r.std_xy; }},
                                        {"ess", [](O& o, const S& s) { o << s.r.ess; }}},
                                       std::ios_base::fixed);
  return t;
}

OutputWriter::OutputWriter(const std::string& outDir, bool flush) : m_dir(outDir)
{
  m_estimate = std::make_unique<hmcl::eval::TumWriter>(m_dir + "/estimate.tum", flush);
  m_stats.open(m_dir + "/stats.csv");
  statsColumns().header(m_stats);
  m_hypotheses.open(m_dir + "/hypotheses.csv");
  hypothesesColumns().header(m_hypotheses);
}

void OutputWriter::write(const TStepRecord& s)
{
  m_estimate->write({s.t, s.r.estimate});
  statsColumns().row(m_stats, s);
  for (std::size_t m = 0; m < s.r.hypotheses.size(); ++m)
    hypothesesColumns().row(m_hypotheses, {s.k, s.t, m, s.r.hypotheses[m]});
  if (s.probes == 0) return;
  if (!m_probes.is_open())
  {
    m_probes.open(m_dir + "/probes.csv");
    probesColumns().header(m_probes);
  }
  probesColumns().row(m_probes, s);
}

void OutputWriter::close()
{
  if (m_estimate) m_estimate->close();
  m_stats.close();
  m_hypotheses.close();
  m_probes.close();
}

void OutputWriter::writeRun(const std::string& outDir, const TLocalizeResult& res)
{
  hmcl::eval::save_tum(outDir + "/best_trajectory.tum", res.best);
  hmcl::eval::save_tum(outDir + "/odometry.tum", res.odometry);
  if (!res.has_ground_truth) return;
  hmcl::eval::save_tum(outDir + "/ground_truth.tum", res.ground_truth);
  std::ofstream j(outDir + "/ate.json");
  writeAteJson(j, res);
}

void writeAteJson(std::ostream& o, const TLocalizeResult& res)
{
  o << "{";
  bool first = true;
  for (const auto& [k, a] : res.ate)
  {
    o << (first ? "" : ",") << "\n  \"" << k << "\": {\"ate\": " << a.ate
      << ", \"ate_x\": " << a.ate_x << ", \"ate_y\": " << a.ate_y << ", \"ate_z\": " << a.ate_z
      << ", \"ate_xy\": " << a.ate_xy << ", \"yaw_deg\": " << a.yaw_deg << ", \"max\": " << a.max
      << ", \"matched\": " << a.matched << "}";
    first = false;
  }
  if (res.target_error >= 0 && !res.estimate.empty())
  {
    const auto& e = res.estimate.back().pose;
    const auto& g = res.ground_truth.back().pose;
    o << ",\n  \"final_error\": {\"x\": " << e.x() - g.x() << ", \"y\": " << e.y() - g.y()
      << ", \"z\": " << e.z() - g.z() << ", \"norm\": " << e.distanceTo(g)
      << "},\n  \"target_error\": " << res.target_error;
  }
  if (res.class_agreement >= 0) o << ",\n  \"class_agreement\": " << res.class_agreement;
  o << "\n}\n";
}

}  // namespace hmcl::localize
