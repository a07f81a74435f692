// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/localize/Pipeline.h>
#include <hmcl/localize/evaluation.h>
#include <hmcl/maps/CTerrainClassGridMap.h>
#include <hmcl/maps/load_maps.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/system/datetime.h>
#include <mrpt/system/filesystem.h>

#include <algorithm>
#include <filesystem>
#include <ostream>
#include <stdexcept>

namespace hmcl::localize
{
namespace
{
bool listed(const std::vector<int>& steps, std::size_t k)
{
  return std::find(steps.begin(), steps.end(), int(k)) != steps.end();
}

/** X*_K at the steps' times: `before` (a pose for each of the first steps, up to the last
 *  restart), then the last poses of `best` (the filter's since its last start). */
hmcl::eval::Trajectory alignedBest(const hmcl::eval::Trajectory& estimate,
                                   const std::vector<mrpt::poses::CPose3D>& before,
                                   const std::vector<mrpt::poses::CPose3D>& best)
{
  hmcl::eval::Trajectory out;
  const std::size_t m = std::min(before.size(), estimate.size());
  for (std::size_t j = 0; j < m; ++j) out.push_back({estimate[j].t, before[j]});
  const std::size_t n = std::min(best.size(), estimate.size() - m);
  for (std::size_t j = 0; j < n; ++j)
    out.push_back({estimate[estimate.size() - n + j].t, best[best.size() - n + j]});
  return out;
}
}  // namespace

Pipeline::Pipeline(TPipelineParams p, std::ostream& log) : m_p(std::move(p)), m_log(log) {}
Pipeline::~Pipeline() = default;

void Pipeline::setup()
{
  m_config.load(m_p.config, m_p.overrides, m_p.filter);
  auto& f = m_config.filter;
  if (m_p.particles > 0) f.pf.sampleSize = m_p.particles;
  if (m_p.threads > 0) f.threads = m_p.threads;
  if (!m_config.classifier.model.empty())
  {
    m_classifier = std::make_unique<TouchdownClassifier>(m_config.classifier, m_p.config);
    m_log << "[TerrainClassifier]\n  model = " << m_config.classifier.model << " ("
          << m_classifier->classes().size() << " classes)\n";
  }
  if (!m_p.initial_pose.empty()) m_initialPose = parseInitialPose(m_p.initial_pose);
  m_log << m_p.program << ": config " << m_p.config;
  if (m_p.filter)
  {
    m_log << ", seed " << m_p.seed << "\n";
    f.dumpToTextStream(m_log);
  }
  else
    m_log << "\n";
  loadMaps();
  if (!m_p.out_dir.empty())
  {
    std::error_code ec;
    std::filesystem::create_directories(m_p.out_dir, ec);
    if (!mrpt::system::directoryExists(m_p.out_dir))
      throw std::runtime_error("cannot create output directory '" + m_p.out_dir + "'");
  }
  if (m_p.filter && !m_p.bursts.empty() && !f.recovery.enabled)
    throw std::runtime_error("--burst-at: recovery is off ([Recovery] enabled = false in " +
                             m_p.config + ")");
}

void Pipeline::loadMaps()
{
  std::unique_ptr<hmcl::common::IniFile> mapsIni;
  if (!m_p.maps_ini.empty()) mapsIni = std::make_unique<hmcl::common::IniFile>(m_p.maps_ini);
  m_maps = hmcl::maps::load_maps(mapsIni ? *mapsIni : *m_config.ini, "MAPS", &m_log);
  m_agreement = std::make_unique<ClassAgreement>(
      m_maps->mapByClass<hmcl::maps::CTerrainClassGridMap>().get());
}

void Pipeline::makeLocalizer()
{
  if (!m_p.filter) throw std::logic_error("Pipeline: the filter of a pipeline set up without it");
  if (!m_loc)
    m_loc = std::make_unique<hmcl::pf::CHapticLocalizer>(m_config.filter, m_maps, m_p.seed);
}

void Pipeline::prepare()
{
  makeLocalizer();
  m_loc->prepare();
  if (m_classifier) m_classifier->warmUp(*m_maps);
}

TObservedStep Pipeline::observe(RawlogStep& s, std::size_t k)
{
  TObservedStep o;
  o.t = double(k);
  if (m_classifier) m_classifier->classify(*s.sf);
  // the filter's update weighs every observation of the frame: the ground truth leaves it
  o.truth = take_ground_truth(*s.sf);
  if (auto fc = s.sf->getObservationByClass<hmcl::obs::CObservationFootContacts>())
  {
    o.t = mrpt::Clock::toDouble(fc->timestamp);
    o.contacts = fc->numContacts();
    o.probes = o.contacts - fc->numContacts(true);
  }
  return o;
}

void Pipeline::start(const RawlogStep& first)
{
  makeLocalizer();
  // on the step as read: the policy may start at its ground truth
  const StartPolicy policy(m_config.filter.init, m_initialPose, m_p.config,
                           m_p.live ? std::string() : m_p.source);
  m_odometry = policy.start(*m_loc, *first.sf, m_log);
  if (!m_p.out_dir.empty()) m_out = std::make_unique<OutputWriter>(m_p.out_dir, m_p.live);
  m_started = true;
}

TStepOutcome Pipeline::step(RawlogStep& s, std::size_t k)
{
  static const mrpt::obs::CActionCollection kNoMotion;
  if (!m_started) start(s);
  TStepOutcome o;
  o.observed = observe(s, k);
  m_agreement->add(*s.sf, o.observed.truth);
  const auto& acts = s.acts ? *s.acts : kNoMotion;
  if (listed(m_p.bursts, k)) m_loc->forceBurst();
  o.r = m_loc->step(acts, *s.sf);
  if (listed(m_p.restarts, k)) restartAt(k, o.observed.truth);
  if (auto a = acts.getActionByClass<mrpt::obs::CActionRobotMovement3D>())
    m_odometry = m_odometry + a->poseChange.mean;
  record(k, o);
  return o;
}

void Pipeline::restartAt(std::size_t k, const std::optional<mrpt::poses::CPose3D>& truth)
{
  if (!truth)
    throw std::runtime_error("--restart-at: step " + std::to_string(k) +
                             " has no ground truth to restart at");
  // X*_k so far: a pose for each step up to this one (its estimate not yet recorded)
  const auto b = m_loc->bestTrajectory();
  const std::size_t n = std::min(b.size(), m_res.estimate.size() + 1 - m_bestBeforeRestart.size());
  m_bestBeforeRestart.insert(m_bestBeforeRestart.end(), b.end() - long(n), b.end());
  m_loc->initialize(*truth);
}

void Pipeline::record(std::size_t k, const TStepOutcome& o)
{
  const auto& ob = o.observed;
  if (ob.truth)
  {
    m_res.has_ground_truth = true;
    m_res.ground_truth.push_back({ob.t, *ob.truth});
  }
  m_res.estimate.push_back({ob.t, o.r.estimate});
  m_res.odometry.push_back({ob.t, m_odometry});
  m_res.resamplings += o.r.resampled;
  m_res.zonly += o.r.zonly;
  ++m_res.steps;
  if (m_out) m_out->write({k, ob.t, ob.contacts, ob.probes, o.r});
}

TLocalizeResult Pipeline::finish()
{
  if (m_out) m_out->close();
  if (m_loc) m_res.best = alignedBest(m_res.estimate, m_bestBeforeRestart, m_loc->bestTrajectory());
  if (m_classifier) m_res.classifier = m_classifier->counts();
  if (m_agreement && m_agreement->checked() > 0)
  {
    m_res.class_checked = m_agreement->checked();
    m_res.class_agree = m_agreement->agreeing();
    m_res.class_agreement = double(m_res.class_agree) / double(m_res.class_checked);
  }
  evaluate(m_res, m_config.evaluation);
  m_res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - m_t0).count();
  if (!m_p.out_dir.empty()) OutputWriter::writeRun(m_p.out_dir, m_res);
  return m_res;
}

}  // namespace hmcl::localize
