// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/maps/mapgen.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/sim/ProbingSimulator.h>
#include <hmcl/sim/RawlogStepWriter.h>
#include <mrpt/maps/CSimplePointsMap.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/system/filesystem.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace hmcl::sim
{
namespace
{
constexpr double kT0 = 1.6e9;
const std::array<double, 4> kSx = {+1, +1, -1, -1};  // LF RF LH RH
const std::array<double, 4> kSy = {+1, -1, +1, -1};
constexpr int kRF = 1;
}  // namespace

void TProbingOptions::loadFromConfigFile(const mrpt::config::CConfigFileBase& c)
{
  using hmcl::common::readDoubleInRange;
  const std::string file = hmcl::common::configFileName(c);
  hmcl::common::checkKnownKeys(
      c, "Room",
      {"front_wall_x", "right_wall_y", "right_wall_x_min", "right_wall_x_max", "wall_height",
       "room_y_min", "room_y_max", "button", "cloud_spacing", "cloud_noise"});
  front_wall_x = readDoubleInRange(c, "Room", "front_wall_x", front_wall_x, -100, 100);
  right_wall_y = readDoubleInRange(c, "Room", "right_wall_y", right_wall_y, -100, 100);
  right_wall_x_min = readDoubleInRange(c, "Room", "right_wall_x_min", right_wall_x_min, -100, 100);
  right_wall_x_max =
      readDoubleInRange(c, "Room", "right_wall_x_max", right_wall_x_max, right_wall_x_min, 100);
  wall_height = readDoubleInRange(c, "Room", "wall_height", wall_height, 0.1, 10);
  room_y_min = readDoubleInRange(c, "Room", "room_y_min", room_y_min, -100, 100);
  room_y_max = readDoubleInRange(c, "Room", "room_y_max", room_y_max, room_y_min, 100);
  cloud_spacing = readDoubleInRange(c, "Room", "cloud_spacing", cloud_spacing, 0.002, 1);
  cloud_noise = readDoubleInRange(c, "Room", "cloud_noise", cloud_noise, 0, 0.1);
  {
    std::istringstream s(c.read_string("Room", "button", "1.0 -1.0 0.4"));
    if (!(s >> button.x >> button.y >> button.z))
      throw std::runtime_error("file " + file + ", section [Room]: key 'button' needs 'x y z'");
  }
  hmcl::common::checkKnownKeys(c, "Motion",
                               {"start_x", "start_y", "lateral_steps", "lateral_step",
                                "probe_reach", "probe_height", "step_period"});
  start_x = readDoubleInRange(c, "Motion", "start_x", start_x, -100, 100);
  start_y = readDoubleInRange(c, "Motion", "start_y", start_y, -100, 100);
  lateral_steps = int(readDoubleInRange(c, "Motion", "lateral_steps", lateral_steps, 1, 1000));
  lateral_step = readDoubleInRange(c, "Motion", "lateral_step", lateral_step, 0.01, 1);
  probe_reach = readDoubleInRange(c, "Motion", "probe_reach", probe_reach, 0.01, 2);
  probe_height = readDoubleInRange(c, "Motion", "probe_height", probe_height, 0.0, 1);
  step_period = readDoubleInRange(c, "Motion", "step_period", step_period, 0.01, 100);
  robot.loadFromConfigFile(c, "Robot");
  odometry.loadFromConfigFile(c, "Odometry");
  reported_cov.loadFromConfigFile(c, "ReportedCovariance");
  hmcl::common::checkKnownKeys(
      c, "Survey",
      {"seed", "registration_xy", "registration_yaw_deg", "edge_smoothing", "outlier_share",
       "outlier_std", "class_shift", "class_mislabel_share"});
  survey_seed = uint32_t(readDoubleInRange(c, "Survey", "seed", survey_seed, 0, 4294967295.0));
  auto& se = survey_errors;
  se.registration_xy = readDoubleInRange(c, "Survey", "registration_xy", 0, 0, 1);
  se.registration_yaw_deg = readDoubleInRange(c, "Survey", "registration_yaw_deg", 0, 0, 10);
  se.outlier_share = readDoubleInRange(c, "Survey", "outlier_share", 0, 0, 1);
  se.outlier_std = readDoubleInRange(c, "Survey", "outlier_std", se.outlier_std, 0, 1);
  hmcl::common::checkKnownKeys(c, "GroundTruth", {"noise_xyz", "noise_deg"});
  gt_noise_xyz = readDoubleInRange(c, "GroundTruth", "noise_xyz", 0, 0, 1);
  gt_noise_deg = readDoubleInRange(c, "GroundTruth", "noise_deg", 0, 0, 10);
  hmcl::common::checkKnownKeys(
      c, "Probe", {"wall_roughness", "wall_tilt_deg", "overshoot", "compliance", "kin_scale"});
  wall_roughness = readDoubleInRange(c, "Probe", "wall_roughness", 0, 0, 0.1);
  wall_tilt_deg = readDoubleInRange(c, "Probe", "wall_tilt_deg", 0, 0, 10);
  probe_overshoot = readDoubleInRange(c, "Probe", "overshoot", 0, -0.1, 0.1);
  probe_compliance = readDoubleInRange(c, "Probe", "compliance", 0, 0, 0.1);
  probe_kin_scale = readDoubleInRange(c, "Probe", "kin_scale", 1, 1, 10);
}

void TProbingOptions::dumpToTextStream(std::ostream& o) const
{
  o << "[Room]\n  front wall x = " << front_wall_x << " m, right obstacle y = " << right_wall_y
    << " m (x " << right_wall_x_min << ".." << right_wall_x_max << "), button (" << button.x << ", "
    << button.y << ", " << button.z << ")\n  survey: " << cloud_spacing << " m spacing, "
    << cloud_noise << " m noise\n[Motion]\n  start (" << start_x << ", " << start_y << "), "
    << lateral_steps << " x " << lateral_step << " m to the right, probe reach " << probe_reach
    << " m\n[Robot]\n";
  robot.dumpToTextStream(o);
  o << "[Probe]\n  walls: roughness " << wall_roughness << " m, tilt " << wall_tilt_deg
    << " deg; contact read " << probe_overshoot << " +- " << probe_compliance
    << " m past the surface; outstretched-leg error x" << probe_kin_scale << "\n";
  o << "[Odometry]\n";
  odometry.dumpToTextStream(o);
  o << "[ReportedCovariance]\n";
  reported_cov.dumpToTextStream(o);
}

TProbingSummary ProbingSimulator::run(const std::string& outDir) const
{
  const auto& R = m_o.robot;
  std::error_code ec;
  std::filesystem::create_directories(outDir, ec);
  if (!mrpt::system::directoryExists(outDir))
    throw std::runtime_error("cannot create output directory '" + outDir + "'");

  // --- prior maps: the flat floor (M) and a survey cloud of the walls (M3) ---------------
  mrpt::random::CRandomGenerator srng(m_o.survey_seed);
  const double fx0 = m_o.start_x - 1.5, fy0 = m_o.room_y_min, res = 0.02;
  const auto nx = std::size_t((m_o.front_wall_x - fx0) / res) + 1;
  const auto ny = std::size_t((m_o.room_y_max - fy0) / res) + 1;
  hmcl::maps::CElevationGridMap floor(fx0, fy0, res, nx, ny, 0.0f);
  floor.saveWithIni(outDir, "map_elevation");
  mrpt::maps::CSimplePointsMap cloud;
  const double sp = m_o.cloud_spacing, nz = m_o.cloud_noise;
  auto noisy = [&](double v) { return float(v + nz * srng.drawGaussian1D_normalized()); };
  // The real walls lean (tilt) and are rough; the scan sees both. Its errors (registration,
  // outliers) and the roughness draw from a stream of their own.
  mrpt::random::CRandomGenerator erng(m_o.survey_seed * 2654435761u + 0xE7707u);
  const bool real = m_o.wall_roughness > 0 || m_o.wall_tilt_deg > 0 || m_o.survey_errors.any();
  const double lean = std::tan(m_o.wall_tilt_deg * M_PI / 180);
  auto rough = [&]() { return m_o.wall_roughness * erng.drawGaussian1D_normalized(); };
  const SurveyRegistration reg(m_o.survey_errors, erng);
  // a world point as the survey (registered with its error) has it
  auto scanned = [&](double x, double y, double z)
  {
    if (real)
    {
      reg.toMap(x, y);
      if (erng.drawUniform(0.0, 1.0) < m_o.survey_errors.outlier_share)
        x += m_o.survey_errors.outlier_std * erng.drawGaussian1D_normalized();
    }
    cloud.insertPoint(noisy(x), noisy(y), noisy(z));
  };
  for (double y = m_o.room_y_min; y <= m_o.room_y_max + 1e-9; y += sp)
    for (double z = 0; z <= m_o.wall_height + 1e-9; z += sp)
      scanned(m_o.front_wall_x + lean * z + (real ? rough() : 0.0), y, z);
  for (double x = m_o.right_wall_x_min; x <= m_o.right_wall_x_max + 1e-9; x += sp)
    for (double z = 0; z <= m_o.wall_height + 1e-9; z += sp)
      scanned(x, m_o.right_wall_y - lean * z + (real ? rough() : 0.0), z);
  if (!cloud.save3D_to_text_file(outDir + "/map_room.txt"))
    throw std::runtime_error("cannot write " + outDir + "/map_room.txt");
  hmcl::maps::writeMapsIni(outDir, "map_elevation.ini", "map_room.txt",
                           "the surveyed walls (x y z per line)");

  // --- the scripted motion: lateral steps, each followed by a front and a side probe -----
  mrpt::random::CRandomGenerator rng(m_seed * 2654435761u + 11u);
  OdometryDrift odo(m_o.odometry, m_seed * 2654435761u + 12u);
  RawlogStepWriter writer(outDir + "/run.rawlog", m_o.reported_cov, m_o.gt_noise_xyz,
                          m_o.gt_noise_deg, m_seed * 2654435761u + 14u);
  // the errors of a real robot, from their own stream
  mrpt::random::CRandomGenerator krng(m_seed * 2654435761u + 13u);
  std::array<std::array<double, 3>, 4> legBias{};
  if (R.kin_leg_bias > 0)
    for (auto& leg : legBias)
      for (double& v : leg) v = R.kin_leg_bias * krng.drawGaussian1D_normalized();

  mrpt::poses::CPose3D base(m_o.start_x, m_o.start_y, R.base_height, 0, 0, 0);
  std::array<mrpt::math::TPoint3D, 4> feet;
  auto nominal = [&](int f)
  { return mrpt::math::TPoint3D(base.x() + kSx[f] * R.foot_x, base.y() + kSy[f] * R.foot_y, 0); };
  for (int f = 0; f < 4; ++f) feet[f] = nominal(f);
  odo.reset(base);
  TProbingSummary sum;
  std::size_t k = 0;

  // One rawlog step: the standing feet (all but `probeFoot`), and the probe's contact.
  auto emit = [&](int landing, int probeFoot, const std::optional<mrpt::math::TPoint3D>& probeAt)
  {
    const double t = kT0 + double(k) * m_o.step_period;
    if (k > 0) odo.step(base, m_o.step_period);
    const mrpt::poses::CPose3D& om = odo.pose();
    auto fc = hmcl::obs::CObservationFootContacts::Create();
    fc->timestamp = mrpt::Clock::fromDouble(t);
    fc->sensorLabel = "feet";
    fc->touchdownFoot = int8_t(landing);
    const mrpt::poses::CPose3D inv = -base;
    for (int f = 0; f < 4; ++f)
    {
      auto& fs = fc->feet[f];
      mrpt::math::TPoint3D w = feet[f];
      if (f == probeFoot)
      {
        fs.probe = true;
        fs.contact = probeAt.has_value();
        if (!probeAt) continue;
        w = *probeAt;
      }
      else
        fs.contact = true;
      mrpt::math::TPoint3D l;
      inv.composePoint(w, l);
      // the outstretched leg's larger kinematic error: the excess over a standing leg's
      const double k2 = m_o.probe_kin_scale * m_o.probe_kin_scale;
      const double excess = f == probeFoot && k2 > 1 ? R.kin_jitter * std::sqrt(k2 - 1) : 0.0;
      auto extra = [&]() { return excess > 0 ? excess * krng.drawGaussian1D_normalized() : 0.0; };
      fs.position = mrpt::math::TPoint3Df(
          float(l.x + R.kin_jitter * rng.drawGaussian1D_normalized() + legBias[f][0] + extra()),
          float(l.y + R.kin_jitter * rng.drawGaussian1D_normalized() + legBias[f][1] + extra()),
          float(l.z + R.kin_jitter * rng.drawGaussian1D_normalized() + legBias[f][2] + extra()));
      fs.force = {0, 0, float(f == probeFoot ? 20.0 : R.mass * 9.81 / (probeFoot >= 0 ? 3 : 4))};
    }
    writer.write(t, fc, base, om);
    ++k;
  };

  // Probe from the RF foothold along +x (front) or -y (right): the first wall within reach.
  // On a real wall (tilted, rough) the contact is where the foot meets it, read a little
  // past or short of it (compliance).
  auto contactError = [&]()
  {
    double e = m_o.probe_overshoot;
    if (m_o.wall_roughness > 0) e -= m_o.wall_roughness * krng.drawGaussian1D_normalized();
    if (m_o.probe_compliance > 0) e += m_o.probe_compliance * krng.drawGaussian1D_normalized();
    return e;
  };
  auto probe = [&](bool front) -> std::optional<mrpt::math::TPoint3D>
  {
    const auto from = nominal(kRF);
    const double h = m_o.probe_height;
    if (front)
    {
      const double d = m_o.front_wall_x - from.x;
      if (d < 0 || d > m_o.probe_reach) return std::nullopt;
      return mrpt::math::TPoint3D(m_o.front_wall_x + lean * h + contactError(), from.y, h);
    }
    const double d = from.y - m_o.right_wall_y;
    if (d < 0 || d > m_o.probe_reach || from.x < m_o.right_wall_x_min ||
        from.x > m_o.right_wall_x_max)
      return std::nullopt;
    return mrpt::math::TPoint3D(from.x, m_o.right_wall_y - lean * h - contactError(), h);
  };

  emit(-1, -1, std::nullopt);
  const int crawl[4] = {3, 1, 2, 0};  // RH, RF, LH, LF
  for (int s = 0; s < m_o.lateral_steps; ++s)
  {
    for (int f : crawl)
    {
      base = mrpt::poses::CPose3D(base.x(), base.y() - m_o.lateral_step / 4, base.z(), 0, 0, 0);
      feet[f] = nominal(f);
      emit(f, -1, std::nullopt);
    }
    for (bool front : {true, false})
    {
      const auto at = probe(front);
      ++sum.probes;
      sum.probe_contacts += at.has_value();
      emit(-1, kRF, at);
      emit(kRF, -1, std::nullopt);  // the foot back on the floor
    }
  }
  writer.finish(outDir);
  std::ofstream(outDir + "/button.txt")
      << m_o.button.x << "," << m_o.button.y << "," << m_o.button.z << "\n";
  sum.steps = k;
  return sum;
}

}  // namespace hmcl::sim
