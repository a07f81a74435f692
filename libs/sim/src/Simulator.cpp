// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/common/progress.h>
#include <hmcl/eval/trajectory.h>
#include <hmcl/maps/CTerrainClassGridMap.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/sim/RawlogStepWriter.h>
#include <hmcl/sim/Simulator.h>
#include <hmcl/sim/TouchdownSynthesizer.h>
#include <mrpt/config/CConfigFileMemory.h>
#include <mrpt/math/wrap2pi.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/system/filesystem.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>

namespace hmcl::sim
{
namespace
{
constexpr double kD2R = M_PI / 180.0;
constexpr double kG = 9.81;
constexpr double kT0 = 1.6e9;  // fixed epoch of simulated runs [s]

struct PlanarPose
{
  double x, y, yaw;
  std::size_t seg = 0;  ///< heading for waypoint seg + 1
};

/** Follows the closed waypoint loop: turn in place at corners, then walk straight; from
 *  `start` (heading for waypoint start->seg + 1) when given, else from waypoint 0. */
std::vector<PlanarPose> planWalk(const std::vector<mrpt::math::TPoint2D>& wp, double distance,
                                 double stepLength, double turnPerStep,
                                 const PlanarPose* start = nullptr)
{
  std::vector<PlanarPose> out;
  const std::size_t n = wp.size();
  PlanarPose p =
      start ? *start
            : PlanarPose{wp[0].x, wp[0].y, std::atan2(wp[1].y - wp[0].y, wp[1].x - wp[0].x), 0};
  out.push_back(p);
  double walked = 0;
  std::size_t seg = p.seg;
  while (walked < distance - 1e-9)
  {
    const auto& b = wp[(seg + 1) % n];
    const double h = std::atan2(b.y - p.y, b.x - p.x);
    const double dh = mrpt::math::wrapToPi(h - p.yaw);
    const double rem = std::hypot(b.x - p.x, b.y - p.y);
    if (rem < 1e-9)
    {
      seg = (seg + 1) % n;
      continue;
    }
    if (std::abs(dh) > 1e-6)
    {
      p.yaw = mrpt::math::wrapToPi(p.yaw + std::clamp(dh, -turnPerStep, turnPerStep));
    }
    else
    {
      const double adv = std::min({stepLength, rem, distance - walked});
      p.x += adv * std::cos(h);
      p.y += adv * std::sin(h);
      walked += adv;
      if (adv >= rem - 1e-9)
      {
        p.x = b.x;
        p.y = b.y;
        seg = (seg + 1) % n;
      }
    }
    p.seg = seg;
    out.push_back(p);
  }
  return out;
}

const std::array<double, 4> kSx = {+1, +1, -1, -1};  // LF RF LH RH
const std::array<double, 4> kSy = {+1, -1, +1, -1};
const std::array<int, 4> kCrawl = {3, 1, 2, 0};  // RH, RF, LH, LF

mrpt::math::TPoint3D worldFoothold(const PlanarPose& p, int foot, const TRobotOptions& r)
{
  const double lx = kSx[foot] * r.foot_x, ly = kSy[foot] * r.foot_y;
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  return {p.x + c * lx - s * ly, p.y + s * lx + c * ly, 0};
}
}  // namespace

// --- options ---------------------------------------------------------------------------
void TRobotOptions::loadFromConfigFile(const mrpt::config::CConfigFileBase& c, const std::string& s)
{
  using hmcl::common::readDoubleInRange;
  hmcl::common::checkKnownKeys(
      c, s,
      {"foot_x", "foot_y", "base_height", "step_length", "turn_per_step_deg", "foothold_search",
       "kin_noise", "kin_jitter", "kin_leg_bias", "sinkage", "contact_outlier_prob",
       "contact_outlier_std", "slip_prob", "slip_min", "slip_max", "force_std", "mass"});
  foot_x = readDoubleInRange(c, s, "foot_x", foot_x, 0.05, 2);
  foot_y = readDoubleInRange(c, s, "foot_y", foot_y, 0.05, 2);
  base_height = readDoubleInRange(c, s, "base_height", base_height, 0.1, 3);
  step_length = readDoubleInRange(c, s, "step_length", step_length, 0.005, 1);
  turn_per_step_deg = readDoubleInRange(c, s, "turn_per_step_deg", turn_per_step_deg, 0.1, 90);
  foothold_search = readDoubleInRange(c, s, "foothold_search", foothold_search, 0, 0.5);
  kin_noise = readDoubleInRange(c, s, "kin_noise", kin_noise, 0, 0.5);
  kin_jitter = readDoubleInRange(c, s, "kin_jitter", kin_jitter, 0, 0.5);
  kin_leg_bias = readDoubleInRange(c, s, "kin_leg_bias", kin_leg_bias, 0, 0.5);
  sinkage = readDoubleInRange(c, s, "sinkage", sinkage ? 1 : 0, 0, 1) > 0.5;
  contact_outlier_prob =
      readDoubleInRange(c, s, "contact_outlier_prob", contact_outlier_prob, 0, 1);
  contact_outlier_std = readDoubleInRange(c, s, "contact_outlier_std", contact_outlier_std, 0, 1);
  slip_prob = readDoubleInRange(c, s, "slip_prob", slip_prob, 0, 1);
  slip_min = readDoubleInRange(c, s, "slip_min", slip_min, 0, 1);
  slip_max = readDoubleInRange(c, s, "slip_max", slip_max, slip_min, 1);
  force_std = readDoubleInRange(c, s, "force_std", force_std, 0, 1000);
  mass = readDoubleInRange(c, s, "mass", mass, 1, 1000);
}

void TRobotOptions::dumpToTextStream(std::ostream& o) const
{
  o << "  feet at (+-" << foot_x << ", +-" << foot_y << ") m, base_height " << base_height
    << " m, step " << step_length << " m, turn " << turn_per_step_deg << " deg/step\n"
    << "  kin_leg_bias " << kin_leg_bias << " m per leg, kin_noise " << kin_noise
    << " m per stance + " << kin_jitter << " m per step, sinkage " << (sinkage ? "on" : "off")
    << ", outliers " << contact_outlier_prob << " x " << contact_outlier_std << " m, slips "
    << slip_prob << " x [" << slip_min << ", " << slip_max << "] m\n";
}

void TSimulationOptions::loadFromConfigFile(const mrpt::config::CConfigFileBase& c, int trialId)
{
  const std::string file = hmcl::common::configFileName(c);
  hmcl::common::checkKnownKeys(c, "Experiment", {"course_file", "waypoints"});
  hmcl::common::requireKey(c, "Experiment", "course_file");
  hmcl::common::requireKey(c, "Experiment", "waypoints");
  course_file = hmcl::common::resolvePath(hmcl::common::configBaseDir(c),
                                          c.read_string("Experiment", "course_file", ""));
  {
    std::istringstream s(c.read_string("Experiment", "waypoints", ""));
    double x, y;
    waypoints.clear();
    while (s >> x >> y) waypoints.push_back({x, y});
    if (!s.eof() || waypoints.size() < 2)
      throw std::runtime_error("file " + file +
                               ", section [Experiment]: key 'waypoints' needs >= 2 'x y' pairs");
  }
  robot.loadFromConfigFile(c, "Robot");
  reported_cov.loadFromConfigFile(c, "ReportedCovariance");
  hmcl::common::checkKnownKeys(
      c, "Survey",
      {"noise_std", "seed", "registration_xy", "registration_yaw_deg", "edge_smoothing",
       "outlier_share", "outlier_std", "class_shift", "class_mislabel_share"});
  using hmcl::common::readDoubleInRange;
  survey_noise = readDoubleInRange(c, "Survey", "noise_std", survey_noise, 0, 1);
  survey_seed =
      static_cast<uint32_t>(readDoubleInRange(c, "Survey", "seed", survey_seed, 0, 4294967295.0));
  auto& se = survey_errors;
  se.registration_xy = readDoubleInRange(c, "Survey", "registration_xy", se.registration_xy, 0, 1);
  se.registration_yaw_deg =
      readDoubleInRange(c, "Survey", "registration_yaw_deg", se.registration_yaw_deg, 0, 10);
  se.edge_smoothing =
      int(readDoubleInRange(c, "Survey", "edge_smoothing", se.edge_smoothing, 0, 1));
  se.outlier_share = readDoubleInRange(c, "Survey", "outlier_share", se.outlier_share, 0, 1);
  se.outlier_std = readDoubleInRange(c, "Survey", "outlier_std", se.outlier_std, 0, 1);
  se.class_shift = readDoubleInRange(c, "Survey", "class_shift", se.class_shift, 0, 1);
  se.class_mislabel_share =
      readDoubleInRange(c, "Survey", "class_mislabel_share", se.class_mislabel_share, 0, 1);
  hmcl::common::checkKnownKeys(c, "SurveyScan",
                               {"stations", "inset", "head_height", "angular_step_deg", "max_range",
                                "range_noise", "outlier_share", "outlier_range"});
  {
    const std::string ss = "SurveyScan";
    scan.stations = int(readDoubleInRange(c, ss, "stations", scan.stations, 1, 8));
    scan.inset = readDoubleInRange(c, ss, "inset", scan.inset, 0, 100);
    scan.head_height = readDoubleInRange(c, ss, "head_height", scan.head_height, 0.1, 10);
    scan.angular_step_deg =
        readDoubleInRange(c, ss, "angular_step_deg", scan.angular_step_deg, 0.01, 10);
    scan.max_range = readDoubleInRange(c, ss, "max_range", scan.max_range, 0.5, 1000);
    scan.range_noise = readDoubleInRange(c, ss, "range_noise", scan.range_noise, 0, 1);
    scan.outlier_share = readDoubleInRange(c, ss, "outlier_share", scan.outlier_share, 0, 1);
    scan.outlier_range = readDoubleInRange(c, ss, "outlier_range", scan.outlier_range, 0, 10);
  }
  hmcl::common::checkKnownKeys(c, "GroundTruth", {"noise_xyz", "noise_deg"});
  gt_noise_xyz = readDoubleInRange(c, "GroundTruth", "noise_xyz", gt_noise_xyz, 0, 1);
  gt_noise_deg = readDoubleInRange(c, "GroundTruth", "noise_deg", gt_noise_deg, 0, 10);

  materials_file.clear();
  if (c.sectionExists("Touchdown"))
  {
    hmcl::common::checkKnownKeys(c, "Touchdown", {"materials_file", "rate_hz"});
    hmcl::common::requireKey(c, "Touchdown", "materials_file");
    materials_file = hmcl::common::resolvePath(hmcl::common::configBaseDir(c),
                                               c.read_string("Touchdown", "materials_file", ""));
    signal_rate_hz =
        hmcl::common::readDoubleInRange(c, "Touchdown", "rate_hz", signal_rate_hz, 10, 1e5);
  }

  TOdometryDriftOptions odo;
  odo.loadFromConfigFile(c, "Odometry");
  const std::string ts = "Trial" + std::to_string(trialId);
  if (!c.sectionExists(ts))
    throw std::runtime_error("file " + file + ": no section [" + ts + "] for --trial " +
                             std::to_string(trialId));
  // A trial section holds its length and duration, and may override any [Odometry] key
  // (e.g. the gyro's turn-on bias, which differs from run to run).
  std::vector<std::string> keys;
  c.getAllKeys(ts, keys);
  std::set<std::string> allowed = {
      "distance",          "duration",        "gyro_bias_deg_s", "gyro_bias_rw_deg_s", "yaw_rw_deg",
      "xy_scale_error",    "xy_rw",           "z_drift_per_m",   "z_drift_per_s",      "z_rw",
      "rollpitch_std_deg", "rollpitch_tau_s", "slip_error_gain"};
  hmcl::common::checkKnownKeys(c, ts, allowed);
  hmcl::common::requireKey(c, ts, "distance");
  hmcl::common::requireKey(c, ts, "duration");
  trial.id = trialId;
  trial.distance = hmcl::common::readDoubleInRange(c, ts, "distance", 0, 0.1, 1e6);
  trial.duration = hmcl::common::readDoubleInRange(c, ts, "duration", 0, 1, 1e8);
  trial.odometry = odo;
  {
    // re-read the overridable keys from the trial section on top of [Odometry]
    mrpt::config::CConfigFileMemory merged;
    std::vector<std::string> okeys;
    c.getAllKeys("Odometry", okeys);
    for (const auto& k : okeys) merged.write("Odometry", k, c.read_string("Odometry", k, ""));
    for (const auto& k : keys)
      if (k != "distance" && k != "duration") merged.write("Odometry", k, c.read_string(ts, k, ""));
    try
    {
      trial.odometry.loadFromConfigFile(merged, "Odometry");
    }
    catch (const std::exception& e)
    {
      throw std::runtime_error("file " + file + ", section [" + ts + "]: " + e.what());
    }
  }
}

void TSimulationOptions::dumpToTextStream(std::ostream& o) const
{
  o << "[Experiment]\n  course_file = " << course_file << "\n  waypoints =";
  for (const auto& w : waypoints) o << " (" << w.x << ", " << w.y << ")";
  o << "\n[Robot]\n";
  robot.dumpToTextStream(o);
  o << "[ReportedCovariance]\n";
  reported_cov.dumpToTextStream(o);
  const auto& se = survey_errors;
  o << "[Survey]\n  noise_std = " << survey_noise << " m, seed = " << survey_seed
    << "; registration " << se.registration_xy << " m / " << se.registration_yaw_deg
    << " deg, edge_smoothing " << se.edge_smoothing << ", outliers " << se.outlier_share << " x "
    << se.outlier_std << " m, class_shift " << se.class_shift << " m, mislabels "
    << se.class_mislabel_share << "\n[GroundTruth]\n  noise " << gt_noise_xyz << " m, "
    << gt_noise_deg << " deg\n";
  if (!materials_file.empty())
    o << "[Touchdown]\n  materials_file = " << materials_file << ", rate " << signal_rate_hz
      << " Hz\n";
  o << "[Trial" << trial.id << "]\n  distance = " << trial.distance
    << " m, duration = " << trial.duration << " s\n";
  trial.odometry.dumpToTextStream(o);
}

// --- simulator -------------------------------------------------------------------------
Simulator::Simulator(const TSimulationOptions& o, uint32_t seed) : m_o(o), m_seed(seed) {}

TSimulationSummary Simulator::run(const std::string& outDir, std::ostream* progress) const
{
  const auto& R = m_o.robot;
  const TerrainCourse course = TerrainCourse::load(m_o.course_file);
  std::error_code ec;
  std::filesystem::create_directories(outDir, ec);
  if (!mrpt::system::directoryExists(outDir))
    throw std::runtime_error("cannot create output directory '" + outDir + "'");

  // The prior map: one survey of the course, independent of the run's seed.
  const auto surveyed = course.survey(m_o.survey_noise, m_o.survey_seed, m_o.survey_errors);
  surveyed.saveWithIni(outDir, "map_elevation");
  if (!course.classes().empty())
  {
    const auto cm =
        course.classMap(surveyed, course.classSurvey(m_o.survey_errors, m_o.survey_seed));
    cm.saveWithIni(outDir, "map_class");
  }
  if (m_o.write_scan)
  {
    const auto cloud = course.scan(m_o.scan, m_o.survey_seed, m_o.survey_errors);
    if (!cloud.saveToPlyFile(outDir + "/survey.ply", true))
      throw std::runtime_error("cannot write " + outDir + "/survey.ply");
  }

  // Touchdown F/T signals: the material under the landing foot, from its contact model.
  std::unique_ptr<TouchdownSynthesizer> synth;
  std::vector<std::size_t> synthIndex;  // course class -> synthesizer material
  if (!m_o.materials_file.empty() && !course.classes().empty())
  {
    const hmcl::common::IniFile mats(m_o.materials_file);
    synth = std::make_unique<TouchdownSynthesizer>(mats, m_o.signal_rate_hz);
    for (const auto& name : course.classes())
    {
      std::size_t i = 0;
      while (i < synth->materials().size() && synth->materials()[i].name != name) ++i;
      if (i == synth->materials().size())
        throw std::runtime_error("course file " + m_o.course_file + ": class '" + name +
                                 "' has no contact model in " + m_o.materials_file);
      synthIndex.push_back(i);
    }
  }
  // its own stream, so adding signals leaves the rest of a run unchanged
  // Random streams of this run: distinct per seed *and* trial (two trials with one seed are
  // two different walks), trial 1 keeping the streams it had before trials were mixed in.
  const uint32_t base = m_seed * 2654435761u + uint32_t(m_o.trial.id - 1) * 0x9E3779B9u;
  mrpt::random::CRandomGenerator sigRng(base + 3u);
  mrpt::random::CRandomGenerator slipRng(base + 4u);

  auto walk =
      planWalk(m_o.waypoints, m_o.trial.distance, R.step_length, R.turn_per_step_deg * kD2R);
  // A kidnapping: at step kidnap_at the robot is carried from where it stood (step
  // kidnap_at - 1) by (dx, dy) in the world and dyaw about its base, set down on four feet,
  // and walks on from there to the waypoint it was heading for, the rest of the distance.
  const std::size_t kidnapAt = m_o.kidnap ? m_o.kidnap->step : 0;
  if (m_o.kidnap)
  {
    if (kidnapAt < 1 || kidnapAt >= walk.size())
      throw std::runtime_error("--kidnap-at " + std::to_string(kidnapAt) + ": the run has " +
                               std::to_string(walk.size()) + " steps (1 .. " +
                               std::to_string(walk.size() - 1) + " allowed)");
    double walkedBefore = 0;
    for (std::size_t k = 1; k < kidnapAt; ++k)
      walkedBefore += std::hypot(walk[k].x - walk[k - 1].x, walk[k].y - walk[k - 1].y);
    PlanarPose carried = walk[kidnapAt - 1];
    carried.x += m_o.kidnap->dx;
    carried.y += m_o.kidnap->dy;
    carried.yaw = mrpt::math::wrapToPi(carried.yaw + m_o.kidnap->dyaw_deg * kD2R);
    const auto rest = planWalk(m_o.waypoints, m_o.trial.distance - walkedBefore, R.step_length,
                               R.turn_per_step_deg * kD2R, &carried);
    walk.resize(kidnapAt);
    walk.insert(walk.end(), rest.begin(), rest.end());
  }
  const std::size_t K = walk.size();
  const double dt = m_o.trial.duration / double(K - 1);

  mrpt::random::CRandomGenerator rng(base + 1u);
  OdometryDrift odo(m_o.trial.odometry, base + 2u);
  // per-leg calibration error, fixed for the run (its own stream)
  std::array<std::array<double, 3>, 4> legBias{};
  if (R.kin_leg_bias > 0)
  {
    mrpt::random::CRandomGenerator legRng(base + 5u);
    for (auto& leg : legBias)
      for (double& v : leg) v = R.kin_leg_bias * legRng.drawGaussian1D_normalized();
  }
  // the sole's static sinkage into the material under it, at a stance load of m g / 4
  std::vector<double> sinkage(course.classes().size(), 0.0);  // per course class [m]
  if (R.sinkage && synth)
  {
    std::ostringstream line;
    line << "sinkage under m g / 4 [mm]:" << std::fixed << std::setprecision(1);
    for (std::size_t c = 0; c < sinkage.size(); ++c)
    {
      sinkage[c] = synth->materials()[synthIndex[c]].staticSinkage(R.mass * kG / 4);
      line << " " << course.classes()[c] << " " << 1e3 * sinkage[c];
    }
    if (progress) *progress << line.str() << "\n";
  }
  auto sinkageAt = [&](double x, double y)
  {
    const int cls = course.materialAt(x, y);
    return cls < 0 ? 0.0 : sinkage[std::size_t(cls)];
  };

  std::array<mrpt::math::TPoint3D, 4> feet;
  std::array<std::array<double, 3>, 4> kinBias{};
  for (int f = 0; f < 4; ++f)
  {
    feet[f] = worldFoothold(walk[0], f, R);
    feet[f].z = course.height(feet[f].x, feet[f].y) - sinkageAt(feet[f].x, feet[f].y);
  }

  auto basePose = [&](const PlanarPose& p)
  {
    // Base attitude from a least-squares plane through the four feet.
    Eigen::Matrix<double, 4, 3> A;
    Eigen::Vector4d b;
    const double c = std::cos(p.yaw), s = std::sin(p.yaw);
    for (int f = 0; f < 4; ++f)
    {
      const double dx = feet[f].x - p.x, dy = feet[f].y - p.y;
      A(f, 0) = 1;
      A(f, 1) = c * dx + s * dy;   // forward
      A(f, 2) = -s * dx + c * dy;  // left
      b(f) = feet[f].z;
    }
    const Eigen::Vector3d k = A.colPivHouseholderQr().solve(b);
    return mrpt::poses::CPose3D(p.x, p.y, k(0) + R.base_height, p.yaw, -std::atan(k(1)),
                                std::atan(k(2)));
  };

  RawlogStepWriter writer(outDir + "/run.rawlog", m_o.reported_cov, m_o.gt_noise_xyz,
                          m_o.gt_noise_deg, base + 6u);
  hmcl::common::ProgressLine prog("simulate", K, progress ? *progress : std::cerr);
  double walked = 0;
  for (std::size_t k = 0; k < K; ++k)
  {
    double slipX = 0, slipY = 0;
    int landing = -1;
    const bool carried = m_o.kidnap && k == kidnapAt;
    if (carried)
      // set down on four feet at their nominal footholds
      for (int f = 0; f < 4; ++f)
      {
        feet[f] = worldFoothold(walk[k], f, R);
        feet[f].z = course.height(feet[f].x, feet[f].y) - sinkageAt(feet[f].x, feet[f].y);
      }
    else if (k > 0)
    {
      landing = kCrawl[(k - 1) % 4];
      // the foothold of the pose two steps ahead (not past a kidnapping: the robot does not
      // know it will be carried)
      const std::size_t ahead = std::min(k + 2, K - 1);
      const auto& target = walk[m_o.kidnap && k < kidnapAt ? std::min(ahead, kidnapAt - 1) : ahead];
      const auto nominal = worldFoothold(target, landing, R);
      // Foothold choice: the flattest spot near the nominal one (a careful planner).
      double best = 1e9;
      mrpt::math::TPoint3D chosen = nominal;
      const int ns = R.foothold_search > 0 ? 2 : 0;
      for (int i = -ns; i <= ns; ++i)
        for (int j = -ns; j <= ns; ++j)
        {
          const double x = nominal.x + R.foothold_search * i / 2.0;
          const double y = nominal.y + R.foothold_search * j / 2.0;
          const double cost =
              course.roughness(x, y, 0.04) + 0.05 * std::hypot(x - nominal.x, y - nominal.y);
          if (cost < best - 1e-9)
          {
            best = cost;
            chosen = {x, y, 0};
          }
        }
      // Slip on slopes: the foot slides downhill after touchdown.
      const double e = 0.01;
      const double gx =
          (course.height(chosen.x + e, chosen.y) - course.height(chosen.x - e, chosen.y)) / (2 * e);
      const double gy =
          (course.height(chosen.x, chosen.y + e) - course.height(chosen.x, chosen.y - e)) / (2 * e);
      const double slope = std::hypot(gx, gy);
      if (slope > std::tan(5 * kD2R) && rng.drawUniform(0.0, 1.0) < R.slip_prob)
      {
        const double d = rng.drawUniform(R.slip_min, R.slip_max);
        chosen.x -= d * gx / slope;
        chosen.y -= d * gy / slope;
        slipX = -d * gx / slope;
        slipY = -d * gy / slope;
      }
      // Loose and soft ground (sand, gravel, foam...): the foot may slide back as the
      // robot pushes off; the leg odometry counts part of the slide as motion.
      if (synth)
      {
        const int cls = course.materialAt(chosen.x, chosen.y);
        const auto& mat = cls >= 0 ? synth->materials()[synthIndex[std::size_t(cls)]] : TMaterial{};
        if (mat.slip_prob > 0 && slipRng.drawUniform(0.0, 1.0) < mat.slip_prob)
        {
          const double d = mat.slip_max * slipRng.drawUniform(0.3, 1.0);
          const double dir = walk[k].yaw + M_PI + 0.5 * slipRng.drawGaussian1D_normalized();
          chosen.x += d * std::cos(dir);
          chosen.y += d * std::sin(dir);
          slipX += d * std::cos(dir);
          slipY += d * std::sin(dir);
        }
      }
      chosen.z = course.height(chosen.x, chosen.y) - sinkageAt(chosen.x, chosen.y);
      feet[landing] = chosen;
      walked += std::hypot(walk[k].x - walk[k - 1].x, walk[k].y - walk[k - 1].y);
    }
    const mrpt::poses::CPose3D truth = basePose(walk[k]);
    if (k == 0)
      odo.reset(truth);
    else
    {
      if (carried) odo.carry(truth);  // the legs did not move: the odometry sees no motion
      odo.step(truth, dt, slipX, slipY);
    }
    const mrpt::poses::CPose3D& odom = odo.pose();
    const double t = kT0 + double(k) * dt;
    const auto stamp = mrpt::Clock::fromDouble(t);

    // Observation: the four feet in the base frame, from (noisy) kinematics.
    auto fc = hmcl::obs::CObservationFootContacts::Create();
    fc->timestamp = stamp;
    fc->sensorLabel = "feet";
    fc->touchdownFoot = static_cast<int8_t>(landing);
    fc->signalRateHz = float(m_o.signal_rate_hz);
    if (synth && landing >= 0)
    {
      const int cls = course.materialAt(feet[landing].x, feet[landing].y);
      if (cls >= 0)
      {
        auto cond = synth->drawConditions(sigRng);
        // the ground's slope under the foot (along the robot's heading)
        const double e = 0.02, hx = std::cos(walk[k].yaw), hy = std::sin(walk[k].yaw);
        const auto& q = feet[landing];
        cond.slope_rad = std::atan((course.height(q.x + e * hx, q.y + e * hy) -
                                    course.height(q.x - e * hx, q.y - e * hy)) /
                                   (2 * e));
        fc->touchdownSignal = synth->synthesize(synthIndex[std::size_t(cls)], cond, sigRng);
      }
    }
    const mrpt::poses::CPose3D inv = -truth;
    for (int f = 0; f < 4; ++f)
    {
      mrpt::math::TPoint3D local;
      inv.composePoint(feet[f], local);
      // Kinematic error: a leg-model error drawn at touchdown and kept for the stance,
      // plus encoder jitter at every step, plus rare contact outliers.
      if (f == landing || k == 0)
        for (double& e : kinBias[f]) e = R.kin_noise * rng.drawGaussian1D_normalized();
      double ez = kinBias[f][2] + R.kin_jitter * rng.drawGaussian1D_normalized();
      if (rng.drawUniform(0.0, 1.0) < R.contact_outlier_prob)
        ez += R.contact_outlier_std * rng.drawGaussian1D_normalized();
      auto& fs = fc->feet[f];
      fs.position = mrpt::math::TPoint3Df(
          float(local.x + kinBias[f][0] + R.kin_jitter * rng.drawGaussian1D_normalized() +
                legBias[f][0]),
          float(local.y + kinBias[f][1] + R.kin_jitter * rng.drawGaussian1D_normalized() +
                legBias[f][1]),
          float(local.z + ez + legBias[f][2]));
      fs.contact = true;
      fs.probe = false;
      const double share = (f == landing ? 0.15 : (landing >= 0 ? 0.85 / 3 : 0.25));
      const double fz = share * R.mass * kG + R.force_std * rng.drawGaussian1D_normalized();
      // express the vertical load in the base frame
      const mrpt::math::TVector3D fb = truth.inverseRotateVector(mrpt::math::TVector3D(0, 0, fz));
      fs.force = mrpt::math::TPoint3Df(float(fb.x), float(fb.y), float(fb.z));
    }

    writer.write(t, fc, truth, odom);
    prog.update(k + 1);
  }
  prog.finish();
  writer.finish(outDir);
  const auto& gtTraj = writer.groundTruth();
  const auto& odoTraj = writer.odometry();

  TSimulationSummary sum;
  sum.steps = K;
  sum.distance = walked;
  sum.duration = m_o.trial.duration;
  sum.odometry_ate = hmcl::eval::compute_ate(gtTraj, odoTraj).ate;
  sum.odometry_final_error = gtTraj.back().pose.distanceTo(odoTraj.back().pose);
  return sum;
}

}  // namespace hmcl::sim
