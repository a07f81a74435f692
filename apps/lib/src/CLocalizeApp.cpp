// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/apps/CLocalizeApp.h>
#include <hmcl/apps/apps.h>
#include <hmcl/apps/run_program.h>
#include <hmcl/apps/snapshot.h>
#include <hmcl/common/ini.h>
#include <hmcl/common/progress.h>
#include <hmcl/localize/rawlog_source.h>
#include <hmcl/localize/step_source.h>
#include <hmcl/maps/BatchLikelihood.h>
#include <hmcl/maps/CTerrainClassGridMap.h>
#include <hmcl/maps/load_maps.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/terrain/TerrainClassifier.h>
#include <mrpt/3rdparty/tclap/CmdLine.h>
#include <mrpt/config/CConfigFile.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/system/datetime.h>
#include <mrpt/system/filesystem.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>

namespace hmcl::apps
{
namespace
{

void writeAteJson(std::ostream& o, const std::map<std::string, hmcl::eval::AteResult>& m,
                  const TLocalizeResult& res)
{
  o << "{";
  bool first = true;
  for (const auto& [k, a] : m)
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

/** "x y z yaw pitch roll" [m, deg]. */
mrpt::poses::CPose3D parsePose(const std::string& s)
{
  std::istringstream in(s);
  double v[6];
  for (double& x : v)
    if (!(in >> x))
      throw std::runtime_error("--initial-pose: '" + s +
                               "' is not 'x y z yaw pitch roll' [m, deg]");
  std::string rest;
  if (in >> rest) throw std::runtime_error("--initial-pose: '" + s + "' has more than six numbers");
  for (double x : v)
    if (!std::isfinite(x)) throw std::runtime_error("--initial-pose: '" + s + "' is not finite");
  const double d2r = M_PI / 180;
  return mrpt::poses::CPose3D(v[0], v[1], v[2], v[3] * d2r, v[4] * d2r, v[5] * d2r);
}

/** `v`, a comma list of step numbers given to option `opt` (empty: none). */
std::vector<int> stepList(const std::string& opt, const std::string& v)
{
  std::vector<int> out;
  std::istringstream ss(v);
  std::string tok;
  while (std::getline(ss, tok, ','))
  {
    const auto k = hmcl::common::parseInteger(tok, -1, 1 << 30);
    if (!k) throw std::runtime_error(opt + ": '" + tok + "' is not a step number");
    out.push_back(int(*k));
  }
  return out;
}
}  // namespace

/** One run: the set-up from the ini, the step, the outputs. */
struct CLocalizeApp::Session
{
  const TParams& p;
  std::ostream& log;
  std::unique_ptr<hmcl::common::IniFile> ini;
  hmcl::pf::TLocalizerOptions opts;
  std::map<std::string, hmcl::eval::Box2D> regions;
  std::optional<mrpt::math::TPoint3D> target;
  std::unique_ptr<hmcl::terrain::TerrainClassifier> classifier;
  std::shared_ptr<mrpt::maps::CMultiMetricMap> maps;
  const hmcl::maps::CTerrainClassGridMap* classMap = nullptr;
  std::unique_ptr<hmcl::pf::CHapticLocalizer> loc;

  TLocalizeResult res;
  std::unique_ptr<hmcl::eval::TumWriter> estimateTum;
  std::ofstream stats, probesCsv, hypotheses;
  mrpt::poses::CPose3D odo;
  std::size_t resamplings = 0, zonly = 0;
  std::size_t classified = 0, classChecked = 0, classAgree = 0;
  double classifySeconds = 0;
  /** Class probabilities of signals classified ahead of their step, by (foot, onset, length). */
  std::map<std::tuple<int, int64_t, std::size_t>, std::vector<float>> preclassified;
  std::size_t preclassifiedUsed = 0;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();

  Session(const TParams& params, std::ostream& l) : p(params), log(l) {}
  void setup();
  /** Classifies a signal that waits for its step (the live source calls it while idle). */
  void preclassify(int foot, mrpt::Clock::time_point onset,
                   const std::vector<hmcl::obs::TFTSample>& signal);
  void start(const hmcl::localize::RawlogStep& first, bool live);
  void startGaussian(const hmcl::localize::RawlogStep& first, bool live);
  hmcl::pf::TStepResult step(const hmcl::localize::RawlogStep& s, std::size_t k, std::size_t total);
  void finish();
};

void CLocalizeApp::Session::setup()
{
  ini = std::make_unique<hmcl::common::IniFile>(p.config, p.overrides);
  opts.loadFromConfigFile(*ini);
  if (p.particles > 0) opts.pf.sampleSize = p.particles;
  if (p.threads > 0) opts.threads = p.threads;

  // [Evaluation] region_<name> = xmin,xmax,ymin,ymax: ATE also reported inside each box;
  // target = x,y,z: a map point the robot reaches with a foot using its final estimate.
  std::vector<std::string> keys;
  if (ini->sectionExists("Evaluation")) ini->getAllKeys("Evaluation", keys);
  for (const auto& k : keys)
  {
    if (k == "target")
    {
      std::istringstream ts(ini->read_string("Evaluation", k, ""));
      double v[3];
      char c1 = ',', c2 = ',';
      if (!(ts >> v[0] >> c1 >> v[1] >> c2 >> v[2]) || c1 != ',' || c2 != ',')
        throw std::runtime_error("file " + p.config +
                                 ", section [Evaluation]: key 'target' must be x,y,z [m]");
      target = mrpt::math::TPoint3D(v[0], v[1], v[2]);
      continue;
    }
    if (k.rfind("region_", 0) != 0)
      throw std::runtime_error("file " + p.config + ", section [Evaluation]: unknown key '" + k +
                               "' (expected region_<name> = xmin,xmax,ymin,ymax)");
    try
    {
      regions[k.substr(7)] = hmcl::eval::parse_box(ini->read_string("Evaluation", k, ""));
    }
    catch (const std::exception& e)
    {
      throw std::runtime_error("file " + p.config + ", section [Evaluation], key '" + k +
                               "': " + e.what());
    }
  }

  // [TerrainClassifier] model = FILE: run the network on every touchdown signal and add
  // its CObservationTerrainClass to the step (replacing one already in the rawlog).
  // model = none: use the class observations the rawlog carries (terrain-classify's output).
  if (ini->sectionExists("TerrainClassifier"))
  {
    hmcl::common::checkKnownKeys(*ini, "TerrainClassifier", {"model", "threads"});
    hmcl::common::requireKey(*ini, "TerrainClassifier", "model");
  }
  if (ini->sectionExists("TerrainClassifier") &&
      ini->read_string("TerrainClassifier", "model", "") != "none")
  {
    const int threads =
        int(hmcl::common::readDoubleInRange(*ini, "TerrainClassifier", "threads", 0, 0, 256));
    const std::string model = hmcl::common::resolvePath(
        hmcl::common::configBaseDir(*ini), ini->read_string("TerrainClassifier", "model", ""));
    try
    {
      classifier = std::make_unique<hmcl::terrain::TerrainClassifier>(model, threads);
    }
    catch (const std::exception& e)
    {
      throw std::runtime_error("file " + p.config +
                               ", section [TerrainClassifier], key 'model': " + e.what());
    }
    log << "[TerrainClassifier]\n  model = " << model << " (" << classifier->classes().size()
        << " classes)\n";
  }

  std::unique_ptr<hmcl::common::IniFile> mapsIni;
  if (!p.maps_ini.empty()) mapsIni = std::make_unique<hmcl::common::IniFile>(p.maps_ini);
  log << "haptic-localize: config " << p.config << ", seed " << p.seed << "\n";
  opts.dumpToTextStream(log);
  maps = hmcl::maps::load_maps(mapsIni ? *mapsIni : *ini, "MAPS", &log);
  classMap = maps->mapByClass<hmcl::maps::CTerrainClassGridMap>().get();

  std::error_code ec;
  std::filesystem::create_directories(p.out_dir, ec);
  if (!mrpt::system::directoryExists(p.out_dir))
    throw std::runtime_error("cannot create output directory '" + p.out_dir + "'");
}

void CLocalizeApp::Session::preclassify(int foot, mrpt::Clock::time_point onset,
                                        const std::vector<hmcl::obs::TFTSample>& signal)
{
  if (!classifier || signal.empty()) return;
  const auto key = std::make_tuple(foot, int64_t(onset.time_since_epoch().count()), signal.size());
  if (preclassified.count(key)) return;
  const auto t0c = std::chrono::steady_clock::now();
  preclassified[key] =
      classifier->classify(hmcl::terrain::TerrainClassifier::flatten(signal), signal.size());
  classifySeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0c).count();
}

void CLocalizeApp::Session::start(const hmcl::localize::RawlogStep& first, bool live)
{
  if (opts.init.mode == hmcl::pf::TInitOptions::Mode::Uniform && p.initial_pose.empty())
  {
    // a global start: nothing about the pose is known; the odometry's trajectory (an output
    // for comparison) starts at the ground truth when there is one
    if (!loc) loc = std::make_unique<hmcl::pf::CHapticLocalizer>(opts, maps, p.seed);
    loc->initializeUniform(*first.sf);
    const auto gt0 = hmcl::localize::find_pose(*first.sf, "ground_truth");
    odo = gt0 ? gt0->pose.mean : loc->particles().lastStats().mean;
    log << "Uniform start: " << loc->particles().size() << " particles\n";
  }
  else
    startGaussian(first, live);
  estimateTum = std::make_unique<hmcl::eval::TumWriter>(p.out_dir + "/estimate.tum", live);
  stats.open(p.out_dir + "/stats.csv");
  stats
      << "step,t,ess,weights_variance,resampled,zonly,std_x,std_y,std_z,std_yaw_deg,std_xy,"
         "contacts,probes,particles,log_lik,fit_mean,fit_sd,surprising,fit_fast,fit_slow,injected,"
         "modes,from_mode,rival,rival_log_odds,verdict\n";
  hypotheses.open(p.out_dir + "/hypotheses.csv");
  hypotheses << "step,t,mode,weight,particles,x,y,yaw_deg,std_x,std_y,std_yaw_deg,cov_xy,"
                "cov_x_yaw,cov_y_yaw\n";
}

void CLocalizeApp::Session::startGaussian(const hmcl::localize::RawlogStep& first, bool live)
{
  mrpt::poses::CPose3D x0 = opts.init.pose();
  const bool given = !p.initial_pose.empty();
  if (given)
    x0 = parsePose(p.initial_pose);
  else if (opts.init.from_ground_truth)
  {
    auto gt0 = hmcl::localize::find_pose(*first.sf, "ground_truth");
    if (!gt0)
      throw std::runtime_error("file " + p.config +
                               ", section [Initialization]: from_ground_truth=true but " +
                               (live ? std::string("no MOCAP pose had arrived by the first step")
                                     : "step 0 of '" + p.rawlog + "' has no ground_truth pose") +
                               "; give x, y, z, yaw_deg or --initial-pose instead");
    x0 = gt0->pose.mean;
  }
  if (!given) x0 = opts.init.withOffset(x0);  // --initial-pose is the pose, as given
  odo = x0;
  if (!loc) loc = std::make_unique<hmcl::pf::CHapticLocalizer>(opts, maps, p.seed);
  loc->initialize(x0);
}

hmcl::pf::TStepResult CLocalizeApp::Session::step(const hmcl::localize::RawlogStep& s,
                                                  std::size_t k, std::size_t total)
{
  static const mrpt::obs::CActionCollection kNoMotion;
  const auto& acts = s.acts ? *s.acts : kNoMotion;
  if (classifier)
    if (auto fc = s.sf->getObservationByClass<hmcl::obs::CObservationFootContacts>())
    {
      const auto tc0 = std::chrono::steady_clock::now();
      hmcl::obs::CObservationTerrainClass::Ptr tc;
      const auto key =
          std::make_tuple(int(fc->signalFoot), int64_t(fc->signalOnset.time_since_epoch().count()),
                          fc->touchdownSignal.size());
      if (auto it = preclassified.find(key); fc->signalFoot >= 0 && it != preclassified.end())
      {
        // the same network on the same samples: a replay of the step classifies it alike
        tc = classifier->observation(*fc, std::move(it->second));
        preclassified.erase(it);
        ++preclassifiedUsed;
      }
      else
        tc = classifier->classify(*fc);
      if (tc)
      {
        while (auto old = s.sf->getObservationByClass<hmcl::obs::CObservationTerrainClass>())
          s.sf->eraseByLabel(old->sensorLabel);
        s.sf->insert(tc);
        ++classified;
      }
      classifySeconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - tc0).count();
    }
  // The ground truth serves initialization and evaluation only: out of the frame before the
  // filter's update, which weighs every observation the frame holds.
  const auto truthObs = hmcl::localize::find_pose(*s.sf, "ground_truth");
  if (truthObs) s.sf->eraseByLabel("ground_truth");
  // classifier diagnostics: argmax against the class map under the true foot
  if (classMap)
    if (auto tc = s.sf->getObservationByClass<hmcl::obs::CObservationTerrainClass>())
      if (const auto& gt = truthObs)
        for (std::size_t f = 0; f < hmcl::obs::kNumFeet; ++f)
        {
          const int c = tc->argmax(f);
          if (c < 0) continue;
          const auto& q = tc->footPositions[f];
          const auto w = gt->pose.mean.composePoint(mrpt::math::TPoint3D(q.x, q.y, q.z));
          const int truth = classMap->classAt(w.x, w.y);
          if (truth < 0) continue;
          ++classChecked;
          classAgree += classMap->classes()[std::size_t(truth)] == tc->classNames[std::size_t(c)];
        }
  if (std::find(p.bursts.begin(), p.bursts.end(), int(k)) != p.bursts.end()) loc->forceBurst();
  const auto r = loc->step(acts, *s.sf);
  if (auto a = acts.getActionByClass<mrpt::obs::CActionRobotMovement3D>())
    odo = odo + a->poseChange.mean;

  double t = double(k);
  std::size_t contacts = 0, probes = 0;
  if (auto fc = s.sf->getObservationByClass<hmcl::obs::CObservationFootContacts>())
  {
    t = mrpt::Clock::toDouble(fc->timestamp);
    contacts = fc->numContacts();
    probes = contacts - fc->numContacts(true);
  }
  if (truthObs)
  {
    res.has_ground_truth = true;
    res.ground_truth.push_back({t, truthObs->pose.mean});
  }
  res.estimate.push_back({t, r.estimate});
  estimateTum->write(res.estimate.back());
  res.odometry.push_back({t, odo});
  resamplings += r.resampled;
  zonly += r.zonly;
  ++res.steps;
  stats << k << "," << std::fixed << std::setprecision(3) << t << std::setprecision(6) << ","
        << r.ess << "," << r.weights_variance << "," << int(r.resampled) << "," << int(r.zonly)
        << "," << r.std_x << "," << r.std_y << "," << r.std_z << "," << r.std_yaw_deg << ","
        << r.std_xy << "," << contacts << "," << probes << "," << r.particles << "," << r.fit.logLik
        << "," << r.fit.mean << "," << r.fit.sd << "," << int(r.fit.surprising) << "," << r.fit.fast
        << "," << r.fit.slow << "," << r.fit.injected << "," << r.hypotheses.size() << ","
        << int(r.fromMode) << "," << r.fit.rival << "," << r.fit.rivalLogOdds << ","
        << (r.fit.adopted   ? 1
            : r.fit.dropped ? -1
                            : 0)
        << "\n";
  for (std::size_t m = 0; m < r.hypotheses.size(); ++m)
  {
    const auto& h = r.hypotheses[m];
    hypotheses << k << "," << std::setprecision(3) << t << "," << m << "," << std::setprecision(6)
               << h.weight << "," << h.particles << "," << h.x << "," << h.y << ","
               << h.yaw * 180 / M_PI << "," << std::sqrt(h.cov(0, 0)) << ","
               << std::sqrt(h.cov(1, 1)) << "," << std::sqrt(h.cov(2, 2)) * 180 / M_PI << ","
               << h.cov(0, 1) << "," << h.cov(0, 2) << "," << h.cov(1, 2) << "\n";
  }
  if (probes > 0)
  {
    if (!probesCsv.is_open())
      probesCsv.open(p.out_dir + "/probes.csv"),
          probesCsv << "step,t,probe_contacts,std_x,std_y,std_xy,ess\n";
    probesCsv << k << "," << std::fixed << std::setprecision(3) << t << "," << probes << ","
              << std::setprecision(6) << r.std_x << "," << r.std_y << "," << r.std_xy << ","
              << r.ess << "\n";
  }
  for (int sk : p.snapshots)
    if (sk == int(k) || (sk < 0 && total > 0 && k + 1 == total))
    {
      const auto& gt = truthObs;
      const mrpt::poses::CPose3D truth = gt ? gt->pose.mean : mrpt::poses::CPose3D();
      const std::string f = p.out_dir + "/snapshot_" + std::to_string(k) + ".png";
      std::ostringstream title;
      title << "step " << k << (probes ? " (probe)" : "") << ", std x/y " << std::setprecision(3)
            << r.std_x << "/" << r.std_y << " m";
      render_snapshot(f, *maps, loc->particles(), *s.sf, gt ? &truth : nullptr, title.str());
      log << "Snapshot " << f << "\n";
    }
  return r;
}

void CLocalizeApp::Session::finish()
{
  if (estimateTum) estimateTum->close();
  stats.close();
  hypotheses.close();
  if (loc)
  {
    const auto bestPoses = loc->bestTrajectory();
    const auto& est = res.estimate;  // one pose a step, at the step's time
    for (std::size_t k = 0; k < bestPoses.size() && k < est.size(); ++k)
      res.best.push_back({est[k].t, bestPoses[bestPoses.size() - est.size() + k]});
  }
  hmcl::eval::save_tum(p.out_dir + "/best_trajectory.tum", res.best);
  hmcl::eval::save_tum(p.out_dir + "/odometry.tum", res.odometry);
  if (res.has_ground_truth) hmcl::eval::save_tum(p.out_dir + "/ground_truth.tum", res.ground_truth);

  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  log << "Done: " << res.steps << " steps, " << resamplings << " resamplings, " << zonly
      << " z-only steps, " << std::fixed << std::setprecision(1) << res.seconds << " s\n";
  if (classifier)
    log << "Terrain classifier: " << classified << " touchdowns classified (" << preclassifiedUsed
        << " while waiting for their step), " << std::setprecision(2)
        << 1e3 * classifySeconds / double(std::max<std::size_t>(1, classified)) << " ms each\n";
  if (classChecked > 0)
  {
    res.class_agreement = double(classAgree) / double(classChecked);
    log << "Terrain class estimates agreeing with the map under the true foot: " << classAgree
        << " of " << classChecked << " (" << std::setprecision(1) << 100.0 * res.class_agreement
        << " %)\n";
  }
  if (res.has_ground_truth)
  {
    const std::pair<const char*, const hmcl::eval::Trajectory*> named[] = {
        {"estimate", &res.estimate}, {"best", &res.best}, {"odometry", &res.odometry}};
    for (const auto& [name, traj] : named)
    {
      res.ate[name] = hmcl::eval::compute_ate(res.ground_truth, *traj);
      for (const auto& [rn, box] : regions)
        res.ate[std::string(name) + "@" + rn] = hmcl::eval::compute_ate(
            res.ground_truth, *traj, 0.05,
            [b = box](const mrpt::poses::CPose3D& q) { return b.contains(q.x(), q.y()); });
    }
    log << std::setprecision(3) << "ATE [m]  (mean translation error, no alignment)\n";
    for (const auto& [k, a] : res.ate)
      log << "  " << std::left << std::setw(22) << k << std::right << " ATE " << a.ate << "  (x "
          << a.ate_x << ", y " << a.ate_y << ", z " << a.ate_z << ", yaw " << a.yaw_deg
          << " deg, n " << a.matched << ")\n";
    if (target && !res.estimate.empty())
    {
      // The foot goes where the estimate says the target is; it lands relative to truth.
      const auto inBase = (-res.estimate.back().pose).composePoint(*target);
      const auto actual = res.ground_truth.back().pose.composePoint(inBase);
      res.target_error = actual.distanceTo(*target);
      const auto& e = res.estimate.back().pose;
      const auto& g = res.ground_truth.back().pose;
      log << "Final position error [m]: x " << e.x() - g.x() << ", y " << e.y() - g.y() << ", z "
          << e.z() - g.z() << " (norm " << e.distanceTo(g) << ")\n"
          << "Target (" << target->x << ", " << target->y << ", " << target->z << ") reached at "
          << res.target_error << " m from it\n";
    }
    std::ofstream j(p.out_dir + "/ate.json");
    writeAteJson(j, res.ate, res);
  }
  log << "Outputs in " << p.out_dir
      << ": estimate.tum best_trajectory.tum odometry.tum stats.csv hypotheses.csv"
      << (res.has_ground_truth ? " ground_truth.tum ate.json" : "") << "\n";
}

CLocalizeApp::CLocalizeApp(TParams p) : m_p(std::move(p)) {}
CLocalizeApp::~CLocalizeApp() = default;

TLocalizeResult CLocalizeApp::run(std::ostream& log)
{
  const bool live = !m_p.listen.empty();
  if (live == !m_p.rawlog.empty())
    throw std::runtime_error("give either --rawlog FILE or --listen HOST:PORT");
  if (!live && (!m_p.reply_to.empty() || m_p.idle_exit != 0))
    throw std::runtime_error("--reply-to and --idle-exit are for a live run (--listen)");
  if (!(m_p.idle_exit >= 0)) throw std::runtime_error("--idle-exit must be >= 0 seconds");
  Session s(m_p, log);
  s.setup();
  if (!m_p.bursts.empty() && !s.opts.recovery.enabled)
    throw std::runtime_error("--burst-at: recovery is off ([Recovery] enabled = false in " +
                             m_p.config + ")");

  std::unique_ptr<hmcl::localize::IStepSource> source;
  hmcl::localize::LiveStepSource* liveSource = nullptr;
  if (live)
  {
    hmcl::localize::TLiveOptions lo;
    lo.listen = hmcl::hwdrivers::Endpoint::parse(m_p.listen, "--listen");
    if (!m_p.reply_to.empty())
      lo.reply_to = hmcl::hwdrivers::Endpoint::parse(m_p.reply_to, "--reply-to");
    lo.idle_exit_s = m_p.idle_exit;
    lo.out_dir = m_p.out_dir;
    if (s.ini->sectionExists("LiveInput"))
      hmcl::hwdrivers::CQuadrupedStateSensor::loadInputOptions(*s.ini, "LiveInput", {},
                                                               lo.segmentation, lo.queue_size);
    // memory and libtorch's first inferences before the robot's first touchdown
    s.loc = std::make_unique<hmcl::pf::CHapticLocalizer>(s.opts, s.maps, m_p.seed);
    s.loc->prepare();
    if (s.classifier)
    {
      // libtorch's first inferences of a shape allocate and pick kernels (tens of ms): run
      // them now, not on the robot's first touchdowns
      for (std::size_t len : {100, 300, 600})
        s.classifier->classify(std::vector<float>(len * s.classifier->numChannels(), 0.0f), len);
      // and the maps' tables for class observations (built on their first use)
      hmcl::obs::CObservationTerrainClass tc;
      tc.classNames = s.classifier->classes();
      tc.probabilities[0].assign(tc.classNames.size(), 1.0f / float(tc.classNames.size()));
      for (const auto& m : s.maps->maps)
        if (const auto* b = dynamic_cast<const hmcl::maps::IBatchLikelihood*>(m.get()))
          b->prepareBatch(tc);
    }
    auto ls = std::make_unique<hmcl::localize::LiveStepSource>(lo, log);
    liveSource = ls.get();
    ls->setSignalWork(
        [&s](int foot, mrpt::Clock::time_point onset, const std::vector<hmcl::obs::TFTSample>& sig)
        { s.preclassify(foot, onset, sig); });
    source = std::move(ls);
  }
  else
    source = std::make_unique<hmcl::localize::RawlogStepSource>(m_p.rawlog, log);

  hmcl::common::ProgressLine prog(live ? "live" : "localize", source->total(),
                                  m_p.quiet ? std::clog : std::cerr, m_p.quiet ? 1e9 : 1.0);
  hmcl::localize::RawlogStep step;
  std::size_t k = 0;
  if (!m_p.quiet) source->setWaiting([&]() { prog.update(k, source->status()); });
  try
  {
    while (source->next(step))
    {
      if (k == 0) s.start(step, live);
      const auto r = s.step(step, k, source->total());
      source->stepDone(step, k, r);
      ++k;
      if (!m_p.quiet)
      {
        std::ostringstream ex;
        ex << std::fixed << std::setprecision(3) << "ESS " << r.ess << ", std_xy " << r.std_xy
           << " m";
        const std::string st = source->status();
        if (!st.empty()) ex << ", " << st;
        prog.update(k, ex.str());
      }
    }
  }
  catch (...)
  {
    // a live run keeps what it recorded: every file closed and complete before the error is
    // reported (a failure while doing so must not hide the error)
    if (liveSource)
    {
      try
      {
        liveSource->finish(log);
        if (k > 0) s.finish();
      }
      catch (...)
      {
      }
    }
    throw;
  }
  if (!m_p.quiet) prog.finish();
  if (liveSource)
  {
    liveSource->finish(log);
    s.res.latency_ms = liveSource->latenciesMs();
  }
  if (k == 0)
  {
    if (!live) throw std::runtime_error("rawlog '" + m_p.rawlog + "' holds no steps");
    log << "No step arrived: nothing localized\n";
    return s.res;
  }
  s.finish();
  return s.res;
}

int localize_main(int argc, char** argv)
{
  return run_program(
      "haptic-localize",
      [&]() -> int
      {
        TCLAP::CmdLine cmd(
            "haptic-localize: haptic Monte Carlo localization of a rawlog or of the live robot",
            ' ', "0.1");
        TCLAP::ValueArg<std::string> cfg("c", "config", "ini file (filter, maps, evaluation)", true,
                                         "", "FILE", cmd);
        TCLAP::ValueArg<std::string> rawlog("r", "rawlog", "input rawlog (or --listen)", false, "",
                                            "FILE", cmd);
        TCLAP::ValueArg<std::string> listen(
            "", "listen",
            "localize live: receive the robot's stream (doc/protocol.md) on HOST:PORT; writes "
            "OUT/received.rawlog and OUT/live_stats.json; ends on Ctrl-C / SIGTERM",
            false, "", "HOST:PORT", cmd);
        TCLAP::ValueArg<std::string> replyTo("", "reply-to",
                                             "live: send a POSE datagram per step to HOST:PORT",
                                             false, "", "HOST:PORT", cmd);
        TCLAP::ValueArg<double> idleExit(
            "", "idle-exit",
            "live: end S seconds after the last datagram (default: run until Ctrl-C)", false, 0,
            "S", cmd);
        TCLAP::ValueArg<std::string> initialPose(
            "", "initial-pose",
            "initial pose \"x y z yaw pitch roll\" [m, deg] (instead of [Initialization]'s pose "
            "and offsets; its std_* still spread the particles)",
            false, "", "\"X Y Z YAW PITCH ROLL\"", cmd);
        TCLAP::ValueArg<std::string> out("o", "out-dir", "output directory", true, "", "DIR", cmd);
        TCLAP::ValueArg<unsigned> seed("s", "seed", "random seed (default 1)", false, 1, "N", cmd);
        TCLAP::ValueArg<std::string> mapsIni(
            "m", "maps-ini",
            "read the [MAPS] section from this ini instead of --config "
            "(e.g. the map_elevation.ini haptic-simulate writes)",
            false, "", "FILE", cmd);
        TCLAP::ValueArg<int> particles("n", "particles", "override [PF_options] sampleSize", false,
                                       0, "N", cmd);
        TCLAP::MultiArg<std::string> set(
            "", "set",
            "override an ini value, e.g. --set PF_options.sampleSize=5000 "
            "(repeatable; the file is not modified)",
            false, "Section.key=value", cmd);
        TCLAP::ValueArg<std::string> burstAt(
            "", "burst-at",
            "steps (comma list) at which a recovery burst is forced, whatever the lost detector "
            "says: what recovery would do there ([Recovery] enabled)",
            false, "", "K1,K2,...", cmd);
        TCLAP::ValueArg<std::string> snaps("", "snapshots",
                                           "steps (comma list, -1 = last) at which to render the "
                                           "particle cloud to OUT/snapshot_<step>.png",
                                           false, "", "K1,K2,...", cmd);
        TCLAP::ValueArg<int> threads("t", "threads",
                                     "threads for the per-particle work (override [Execution] "
                                     "threads; the result does not depend on it)",
                                     false, 0, "N", cmd);
        TCLAP::SwitchArg quiet("q", "quiet", "no progress line", cmd);
        if (!cmd.parse(argc, argv)) return 2;  // MRPT's TCLAP prints the error and returns false
        CLocalizeApp::TParams p;
        p.config = cfg.getValue();
        p.rawlog = rawlog.getValue();
        p.listen = listen.getValue();
        p.reply_to = replyTo.getValue();
        p.idle_exit = idleExit.getValue();
        p.initial_pose = initialPose.getValue();
        if (p.rawlog.empty() == p.listen.empty())
          throw std::runtime_error("give either --rawlog FILE or --listen HOST:PORT");
        p.out_dir = out.getValue();
        p.maps_ini = mapsIni.getValue();
        p.seed = seed.getValue();
        p.particles = particles.getValue();
        p.quiet = quiet.getValue();
        p.threads = threads.getValue();
        p.overrides = set.getValue();
        p.snapshots = stepList("--snapshots", snaps.getValue());
        p.bursts = stepList("--burst-at", burstAt.getValue());
        CLocalizeApp app(p);
        app.run(std::cout);
        return 0;
      });
}

}  // namespace hmcl::apps
