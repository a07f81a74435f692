// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/common/progress.h>
#include <hmcl/eval/trajectory.h>
#include <hmcl/localize/Pipeline.h>
#include <hmcl/localize/StartPolicy.h>
#include <hmcl/localize/rawlog_source.h>
#include <hmcl/maps/load_maps.h>
#include <hmcl/obs/CObservationTerrainClass.h>
#include <hmcl/pf/CHapticLocalizer.h>
#include <hmcl/viewer/ViewerRun.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/system/datetime.h>
#include <mrpt/system/filesystem.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace hmcl::viewer
{
namespace
{
/** The rows of a CSV file with a header, as name -> value maps; throws naming the file and
 *  line on a malformed row. */
std::vector<std::map<std::string, double>> readCsv(const std::string& file)
{
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot read '" + file + "'");
  std::string line;
  std::vector<std::string> names;
  if (!std::getline(in, line)) throw std::runtime_error("'" + file + "' is empty");
  {
    std::istringstream h(line);
    std::string f;
    while (std::getline(h, f, ',')) names.push_back(f);
  }
  std::vector<std::map<std::string, double>> rows;
  for (std::size_t n = 2; std::getline(in, line); ++n)
  {
    if (line.empty()) continue;
    std::istringstream r(line);
    std::string f;
    std::map<std::string, double> row;
    std::size_t i = 0;
    for (; std::getline(r, f, ','); ++i)
    {
      const auto v = hmcl::common::parseNumber(f);
      if (i >= names.size() || !v)
        throw std::runtime_error("'" + file + "', line " + std::to_string(n) + ": field " +
                                 std::to_string(i + 1) + " '" + f + "' is not a number of column " +
                                 (i < names.size() ? names[i] : std::string("(none)")));
      row[names[i]] = *v;
    }
    if (i != names.size())
      throw std::runtime_error("'" + file + "', line " + std::to_string(n) + ": " +
                               std::to_string(i) + " fields, the header has " +
                               std::to_string(names.size()));
    rows.push_back(std::move(row));
  }
  return rows;
}

double field(const std::map<std::string, double>& row, const std::string& name,
             const std::string& file)
{
  const auto it = row.find(name);
  if (it == row.end()) throw std::runtime_error("'" + file + "' has no column '" + name + "'");
  return it->second;
}

/** The step's particles, subsampled, with their colour values (TParticleCloud). */
TParticleCloud cloudOf(const hmcl::pf::CHapticPF& pdf, const mrpt::obs::CSensoryFrame& sf,
                       std::size_t maxN)
{
  TParticleCloud c;
  c.total = pdf.size();
  if (pdf.size() == 0) return c;
  const std::size_t stride = std::max<std::size_t>(1, (pdf.size() + maxN - 1) / maxN);
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < pdf.size(); i += stride) idx.push_back(i);
  std::vector<double> l(idx.size());
  c.fromLikelihood = pdf.resampledLastStep();
  for (std::size_t j = 0; j < idx.size(); ++j)
  {
    const auto p = pdf.pose(idx[j]);
    c.x.push_back(float(p.x()));
    c.y.push_back(float(p.y()));
    c.z.push_back(float(p.z()));
    l[j] = c.fromLikelihood ? pdf.observationLogLikelihood(sf, p) : pdf.logWeight(idx[j]);
  }
  // jet from the 2 % quantile (a few strays do not squeeze the rest into one colour) to the
  // largest, over at most kWeightSpanNats
  std::vector<double> sorted = l;
  std::sort(sorted.begin(), sorted.end());
  const double hi = sorted.back();
  const double lo = std::max(sorted[sorted.size() / 50], hi - TParticleCloud::kWeightSpanNats);
  const double span = std::max(1e-9, hi - lo);
  for (double v : l) c.value.push_back(float(std::clamp((v - lo) / span, 0.0, 1.0)));
  return c;
}
/** What the rawlog says of step k once the pipeline has observed it: its time, the feet,
 *  the touchdown's class estimate (the classifier's, which replaces the rawlog's, when there
 *  is one) and the truth. */
void describe(const hmcl::localize::RawlogStep& s, const hmcl::localize::TObservedStep& ob,
              TStepView& v)
{
  v.t = ob.t;
  v.truth = ob.truth;
  if (auto fc = s.sf->getObservationByClass<hmcl::obs::CObservationFootContacts>())
  {
    v.feet = fc->feet;
    v.hasFeet = true;
    v.touchdownFoot = fc->touchdownFoot;
  }
  if (auto tc = s.sf->getObservationByClass<hmcl::obs::CObservationTerrainClass>())
    for (std::size_t f = 0; f < hmcl::obs::kNumFeet; ++f)
      if (!tc->probabilities[f].empty())
      {
        v.classFoot = int(f);
        v.classNames = tc->classNames;
        v.classProb = tc->probabilities[f];
        break;
      }
}

/** What the filter's step gives to draw. */
void filterStep(const hmcl::pf::TStepResult& r, const hmcl::pf::CHapticPF& pdf,
                const mrpt::obs::CSensoryFrame& sf, std::size_t maxParticles, TStepView& v)
{
  v.estimate = r.estimate;
  v.ess = r.ess;
  v.std_x = r.std_x;
  v.std_y = r.std_y;
  v.particles = double(r.particles);
  v.resampled = r.resampled;
  for (const auto& h : r.hypotheses)
    v.modes.push_back({h.weight, h.x, h.y, h.cov.topLeftCorner<2, 2>()});
  v.cloud = cloudOf(pdf, sf, std::max<std::size_t>(1, maxParticles));
}
}  // namespace

hmcl::localize::TPipelineParams ViewerRun::pipelineParams() const
{
  hmcl::localize::TPipelineParams p;
  p.config = m_o.config;
  p.maps_ini = m_o.maps_ini;
  p.program = "haptic-viewer";
  p.source = m_o.rawlog;
  p.filter = m_o.localize;
  p.seed = m_o.seed;
  p.initial_pose = m_o.initial_pose;
  return p;
}

void ViewerRun::load(const TRunOptions& o, std::ostream& log)
{
  m_o = o;
  if (o.localize && !o.run_dir.empty())
    throw std::runtime_error("give --run DIR (a localizer's outputs) or --localize, not both");
  if (!o.localize && !o.initial_pose.empty())
    throw std::runtime_error("--initial-pose is the start of --localize's filter");
  std::ostream silent(nullptr);
  hmcl::localize::Pipeline pipeline(pipelineParams(), o.quiet ? silent : log);
  pipeline.setup();
  maps = pipeline.maps();
  auto raw = hmcl::localize::read_rawlog(o.rawlog, &log);
  if (raw.empty()) throw std::runtime_error("rawlog '" + o.rawlog + "' holds no steps");
  for (std::size_t k = 0; k < raw.size(); ++k) hmcl::localize::validate_step(raw[k], o.rawlog, k);
  replay(pipeline, raw);
  if (o.localize)
  {
    hasEstimate = hasStats = hasParticles = true;
    const auto best = pipeline.finish().best;  // aligned to the last steps
    for (std::size_t j = 0; j < best.size(); ++j)
      steps[steps.size() - best.size() + j].best = best[j].pose;
    hasBest = best.size() == steps.size();
  }
  if (!o.run_dir.empty()) loadRunDir(log);
  computeErrors();

  std::ostringstream t;
  t << mrpt::system::extractFileName(o.rawlog) << " (" << o.rawlog << "), " << steps.size()
    << " steps";
  if (o.localize) t << ", localized in process";
  if (!o.run_dir.empty()) t << ", run " << o.run_dir;
  title = t.str();
}

void ViewerRun::replay(hmcl::localize::Pipeline& pipeline,
                       std::vector<hmcl::localize::RawlogStep>& raw)
{
  steps.assign(raw.size(), {});
  // the odometry integrated from the first true pose (else the given one, else the origin)
  std::optional<mrpt::poses::CPose3D> odo;
  const mrpt::poses::CPose3D given = m_o.initial_pose.empty()
                                         ? mrpt::poses::CPose3D()
                                         : hmcl::localize::parseInitialPose(m_o.initial_pose);
  hmcl::common::ProgressLine prog("localize", raw.size(), std::cerr, m_o.quiet ? 1e9 : 1.0);
  for (std::size_t k = 0; k < raw.size(); ++k)
  {
    auto& s = raw[k];
    auto& v = steps[k];
    hmcl::localize::TStepOutcome out;
    if (m_o.localize)
      out = pipeline.step(s, k);
    else
      out.observed = pipeline.observe(s, k);
    describe(s, out.observed, v);
    hasFeet |= v.hasFeet;
    hasClasses |= v.classFoot >= 0;
    hasTruth |= v.truth.has_value();
    if (!odo) odo = v.truth ? *v.truth : given;
    if (s.acts)
      if (auto a = s.acts->getActionByClass<mrpt::obs::CActionRobotMovement3D>())
        *odo = *odo + a->poseChange.mean;
    v.odometry = *odo;
    hasOdometry = true;
    if (!m_o.localize) continue;
    filterStep(out.r, pipeline.localizer().particles(), *s.sf, m_o.max_particles, v);
    if (m_o.quiet) continue;
    std::ostringstream ex;
    ex.setf(std::ios::fixed);
    ex.precision(3);
    ex << "ESS " << out.r.ess << ", std_xy " << out.r.std_xy << " m";
    prog.update(k + 1, ex.str());
  }
  if (m_o.localize && !m_o.quiet) prog.finish();
}

void ViewerRun::loadMaps(std::ostream& log)
{
  const hmcl::common::IniFile ini(m_o.maps_ini.empty() ? m_o.config : m_o.maps_ini);
  maps = hmcl::maps::load_maps(ini, "MAPS", m_o.quiet ? nullptr : &log);
}

void ViewerRun::loadLive(const TRunOptions& o, std::ostream& log)
{
  m_o = o;
  loadMaps(log);
  hasEstimate = hasStats = true;
  title = "live POSE stream on " + o.listen;
}

void ViewerRun::addLive(double t, const mrpt::poses::CPose3D& estimate, double var_x, double var_y,
                        double ess, bool resampled)
{
  TStepView v;
  v.t = t;
  v.estimate = estimate;
  v.std_x = std::sqrt(std::max(0.0, var_x));
  v.std_y = std::sqrt(std::max(0.0, var_y));
  v.ess = ess;
  v.resampled = resampled;
  TMode m;
  m.weight = 1;
  m.x = estimate.x(), m.y = estimate.y();
  m.cov_xy << std::max(0.0, var_x), 0, 0, std::max(0.0, var_y);
  v.modes.push_back(m);
  steps.push_back(std::move(v));
  errEstimate.push_back(std::numeric_limits<double>::quiet_NaN());
  errOdometry.push_back(std::numeric_limits<double>::quiet_NaN());
}

void ViewerRun::loadRunDir(std::ostream& log)
{
  const std::string& d = m_o.run_dir;
  if (!mrpt::system::directoryExists(d))
    throw std::runtime_error("run directory '" + d + "' does not exist");
  const std::string est = d + "/estimate.tum";
  if (!mrpt::system::fileExists(est))
    throw std::runtime_error("run directory '" + d +
                             "' has no estimate.tum (not a haptic-localize output directory)");
  auto attach = [&](const std::string& file, auto set)
  {
    hmcl::eval::Trajectory tr;
    try
    {
      tr = hmcl::eval::load_tum(file);
    }
    catch (const std::exception& e)
    {
      throw std::runtime_error(std::string(e.what()).find(file) == std::string::npos
                                   ? "'" + file + "': " + e.what()
                                   : std::string(e.what()));
    }
    if (tr.size() != steps.size())
      throw std::runtime_error("'" + file + "' has " + std::to_string(tr.size()) +
                               " poses, the rawlog '" + m_o.rawlog + "' " +
                               std::to_string(steps.size()) + " steps: not this rawlog's run");
    for (std::size_t k = 0; k < tr.size(); ++k) set(steps[k], tr[k].pose);
  };
  attach(est, [](TStepView& v, const mrpt::poses::CPose3D& p) { v.estimate = p; });
  hasEstimate = true;
  const std::string best = d + "/best_trajectory.tum";
  if (mrpt::system::fileExists(best))
  {
    attach(best, [](TStepView& v, const mrpt::poses::CPose3D& p) { v.best = p; });
    hasBest = true;
  }
  const std::string stats = d + "/stats.csv";
  if (mrpt::system::fileExists(stats))
  {
    const auto rows = readCsv(stats);
    for (const auto& r : rows)
    {
      const double k = field(r, "step", stats);
      if (!(k >= 0 && k < double(steps.size())) || k != std::floor(k))
        throw std::runtime_error("'" + stats + "': step " + std::to_string(k) +
                                 " is not a step of the rawlog '" + m_o.rawlog + "'");
      auto& v = steps[std::size_t(k)];
      v.ess = field(r, "ess", stats);
      v.std_x = field(r, "std_x", stats);
      v.std_y = field(r, "std_y", stats);
      v.particles = field(r, "particles", stats);
      v.resampled = field(r, "resampled", stats) != 0;
    }
    hasStats = !rows.empty();
  }
  const std::string hyp = d + "/hypotheses.csv";
  if (mrpt::system::fileExists(hyp))
    for (const auto& r : readCsv(hyp))
    {
      const double k = field(r, "step", hyp);
      if (!(k >= 0 && k < double(steps.size())) || k != std::floor(k))
        throw std::runtime_error("'" + hyp + "': step " + std::to_string(k) +
                                 " is not a step of the rawlog '" + m_o.rawlog + "'");
      TMode m;
      m.weight = field(r, "weight", hyp);
      m.x = field(r, "x", hyp);
      m.y = field(r, "y", hyp);
      const double sx = field(r, "std_x", hyp), sy = field(r, "std_y", hyp);
      m.cov_xy << sx * sx, field(r, "cov_xy", hyp), field(r, "cov_xy", hyp), sy * sy;
      steps[std::size_t(k)].modes.push_back(m);
    }
  log << "Run " << d << ": estimate.tum" << (hasBest ? ", best_trajectory.tum" : "")
      << (hasStats ? ", stats.csv" : "")
      << (mrpt::system::fileExists(hyp) ? ", hypotheses.csv" : "") << "\n";
}

void ViewerRun::computeErrors()
{
  errEstimate.assign(steps.size(), std::numeric_limits<double>::quiet_NaN());
  errOdometry = errEstimate;
  for (std::size_t k = 0; k < steps.size(); ++k)
  {
    const auto& v = steps[k];
    if (!v.truth) continue;
    if (v.estimate) errEstimate[k] = v.estimate->distanceTo(*v.truth);
    if (v.odometry) errOdometry[k] = v.odometry->distanceTo(*v.truth);
  }
}

}  // namespace hmcl::viewer
