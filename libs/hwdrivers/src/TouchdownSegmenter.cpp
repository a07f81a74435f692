// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/hwdrivers/TouchdownSegmenter.h>
#include <hmcl/hwdrivers/odometry_cov.h>
#include <hmcl/obs/increment_cov.h>
#include <hmcl/obs/robot_pose.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/obs/CObservationRobotPose.h>

#include <algorithm>
#include <cmath>
#include <ostream>

namespace hmcl::hwdrivers
{
namespace
{
int64_t ns(double s)
{
  return int64_t(std::llround(s * 1e9));
}
}  // namespace

bool TouchdownSegmenter::rawContact(const protocol::FootSample& fs, bool before) const
{
  if (fs.contact != protocol::Contact::Unknown) return fs.contact != protocol::Contact::None;
  // from the normal force, with hysteresis
  return fs.normal_force > m_o.force_on ? true : fs.normal_force < m_o.force_off ? false : before;
}

mrpt::Clock::time_point TouchdownSegmenter::clockOf(int64_t stamp_ns)
{
  // MRPT's clock counts 100 ns from 1601-01-01; Unix time starts 11644473600 s later
  return mrpt::Clock::time_point(
      mrpt::Clock::duration(stamp_ns / 100 + INT64_C(116444736) * INT64_C(1000000000)));
}

// --- options ---------------------------------------------------------------------------
const std::vector<std::string>& TSegmenterOptions::keys()
{
  static const std::vector<std::string> k = {"debounce_s",
                                             "settle_s",
                                             "max_signal_s",
                                             "min_signal_s",
                                             "force_on",
                                             "force_off",
                                             "mocap_max_age_s",
                                             "cov_std_xy",
                                             "cov_std_xy_per_m",
                                             "cov_std_z",
                                             "cov_std_z_per_m",
                                             "cov_std_yaw_deg",
                                             "cov_std_rollpitch_deg",
                                             "cov_floor",
                                             "max_gap_s"};
  return k;
}

void TSegmenterOptions::loadFromConfigFile(const mrpt::config::CConfigFileBase& c,
                                           const std::string& s)
{
  using hmcl::common::readDoubleInRange;
  debounce_s = readDoubleInRange(c, s, "debounce_s", debounce_s, 0, 1);
  settle_s = readDoubleInRange(c, s, "settle_s", settle_s, 0, 5);
  max_signal_s = readDoubleInRange(c, s, "max_signal_s", max_signal_s, 0.01, 60);
  min_signal_s = readDoubleInRange(c, s, "min_signal_s", min_signal_s, 0, max_signal_s);
  force_on = readDoubleInRange(c, s, "force_on", force_on, 0, 1e5);
  force_off = readDoubleInRange(c, s, "force_off", force_off, 0, force_on);
  mocap_max_age_s = readDoubleInRange(c, s, "mocap_max_age_s", mocap_max_age_s, 0, 10);
  auto& m = cov_model;
  m.std_xy = readDoubleInRange(c, s, "cov_std_xy", m.std_xy, 0, 10);
  m.std_xy_per_m = readDoubleInRange(c, s, "cov_std_xy_per_m", m.std_xy_per_m, 0, 10);
  m.std_z = readDoubleInRange(c, s, "cov_std_z", m.std_z, 0, 10);
  m.std_z_per_m = readDoubleInRange(c, s, "cov_std_z_per_m", m.std_z_per_m, 0, 10);
  m.std_yaw_deg = readDoubleInRange(c, s, "cov_std_yaw_deg", m.std_yaw_deg, 0, 90);
  m.std_rollpitch_deg =
      readDoubleInRange(c, s, "cov_std_rollpitch_deg", m.std_rollpitch_deg, 0, 90);
  cov_floor = readDoubleInRange(c, s, "cov_floor", cov_floor, 0, 1);
  max_gap_s = readDoubleInRange(c, s, "max_gap_s", max_gap_s, 0.01, 1e6);
  if (max_signal_s <= settle_s)
    throw std::runtime_error("file " + hmcl::common::configFileName(c) + ", section [" + s +
                             "]: key 'max_signal_s' (" + std::to_string(max_signal_s) +
                             ") must exceed settle_s (" + std::to_string(settle_s) +
                             "): a signal must outlast its foot's settling");
}

void TSegmenterOptions::dumpToTextStream(std::ostream& o) const
{
  o << "  debounce_s = " << debounce_s << ", settle_s = " << settle_s
    << ", max_signal_s = " << max_signal_s << ", min_signal_s = " << min_signal_s << "\n"
    << "  force_on / force_off = " << force_on << " / " << force_off
    << " N (contact state unknown), mocap_max_age_s = " << mocap_max_age_s << "\n"
    << "  covariance model (robot reports none): xy " << cov_model.std_xy << " + "
    << cov_model.std_xy_per_m << "/m, z " << cov_model.std_z << " + " << cov_model.std_z_per_m
    << "/m, yaw " << cov_model.std_yaw_deg << " deg, roll/pitch " << cov_model.std_rollpitch_deg
    << " deg per step\n";
}

// --- segmenter -------------------------------------------------------------------------
TouchdownSegmenter::TouchdownSegmenter(const TSegmenterOptions& o, std::string label)
    : m_o(o), m_label(std::move(label))
{
}

void TouchdownSegmenter::addMocap(int64_t stamp_ns, const protocol::MocapMsg& m)
{
  ++m_count.mocaps;
  m_haveMocap = true;
  m_mocapStamp = stamp_ns;
  m_mocap = toPose(m.pose);
}

float TouchdownSegmenter::rateHz() const
{
  if (m_dts.empty()) return 0.0f;
  std::vector<int64_t> d(m_dts.begin(), m_dts.end());
  std::nth_element(d.begin(), d.begin() + std::ptrdiff_t(d.size() / 2), d.end());
  const int64_t med = d[d.size() / 2];
  return med > 0 ? float(1e9 / double(med)) : 0.0f;
}

void TouchdownSegmenter::addState(int64_t t, const protocol::StateMsg& s,
                                  std::vector<TLiveStep>& out,
                                  std::chrono::steady_clock::time_point arrival)
{
  if (m_started && t <= m_lastStamp)
  {
    ++m_count.stale_states;
    // the robot's clock went back (a restart, or one datagram stamped far ahead before):
    // after kStaleToReset in a row, follow the new clock
    if (++m_staleRun < kStaleToReset) return;
    resetTimeline();
  }
  else if (m_started && t - m_lastStamp > ns(m_o.max_gap_s))
    resetTimeline();  // a jump ahead: the steps before and after share no odometry
  m_staleRun = 0;
  ++m_count.states;
  const mrpt::poses::CPose3D odo = toPose(s.pose);
  if (!m_started)
  {
    m_started = true;
    m_firstStamp = t;
    // feet already standing when the stream starts: in stance, their onset unseen
    for (std::size_t f = 0; f < 4; ++f)
    {
      auto& foot = m_feet[f];
      const auto& fs = s.feet[f];
      foot.raw = rawContact(fs, false);
      foot.probe = fs.contact == protocol::Contact::Probe;
      foot.phase = foot.raw ? Phase::Stance : Phase::Air;
      foot.settled = true;
      foot.recording = false;
    }
  }
  else
  {
    m_dts.push_back(t - m_lastStamp);
    if (m_dts.size() > 64) m_dts.pop_front();
  }
  m_lastStamp = t;

  std::vector<int> settledNow;
  for (std::size_t f = 0; f < 4; ++f) updateFoot(f, t, s, odo, settledNow);

  const bool firstDue = t - m_firstStamp >= ns(m_o.debounce_s + m_o.settle_s);
  if (!m_firstEmitted && (firstDue || !settledNow.empty()))
  {
    out.push_back(makeStep(t, s, odo, -1, arrival));
    m_firstEmitted = true;
  }
  for (int f : settledNow) out.push_back(makeStep(t, s, odo, f, arrival));
}

void TouchdownSegmenter::resetTimeline()
{
  ++m_count.timeline_resets;
  m_started = false;
  m_staleRun = 0;
  m_dts.clear();
  m_prevCov.reset();
  m_zeroNext = true;  // no increment across the break
  m_count.signals_dropped += m_completed.size();
  m_completed.clear();
  for (auto& f : m_feet) f = Foot{};
}

void TouchdownSegmenter::updateFoot(std::size_t f, int64_t t, const protocol::StateMsg& s,
                                    const mrpt::poses::CPose3D& odo, std::vector<int>& settledNow)
{
  auto& foot = m_feet[f];
  const auto& fs = s.feet[f];
  const bool raw = rawContact(fs, foot.raw);
  foot.raw = raw;
  const int64_t debounce = ns(m_o.debounce_s);
  auto record = [&]()
  {
    if (foot.recording && fs.ft_valid) foot.signal.push_back({t, fs.ft});
  };

  switch (foot.phase)
  {
    case Phase::Air:
      if (raw)
      {
        foot.phase = Phase::Onset;
        foot.changeSince = t;
        foot.probe = fs.contact == protocol::Contact::Probe;
        foot.signal.clear();
        foot.recording = true;
        foot.settled = false;
        record();
      }
      break;
    case Phase::Onset:
      if (!raw)
      {
        ++m_count.flickers;
        foot.phase = Phase::Air;
        foot.recording = false;
        foot.signal.clear();
        break;
      }
      record();
      if (t - foot.changeSince >= debounce)
      {
        ++m_count.touchdowns;
        foot.phase = Phase::Stance;
        foot.onset = foot.changeSince;
      }
      break;
    case Phase::Stance:
      if (!raw)
      {
        foot.phase = Phase::LiftPending;
        foot.changeSince = t;
      }
      record();
      break;
    case Phase::LiftPending:
      record();
      if (raw)
      {
        ++m_count.flickers;
        foot.phase = Phase::Stance;
      }
      else if (t - foot.changeSince >= debounce)
      {
        // lift-off at the first sample without contact
        if (foot.recording) finishSignal(foot, f, foot.changeSince);
        if (!foot.settled) ++m_count.unsettled;
        foot.phase = Phase::Air;
        foot.recording = false;
      }
      break;
  }
  if (foot.phase == Phase::Stance && !foot.settled && t - foot.onset >= ns(m_o.settle_s))
  {
    foot.settled = true;
    const auto& p = fs.position;
    foot.footholdOdo = odo.composePoint(mrpt::math::TPoint3D(p[0], p[1], p[2]));
    settledNow.push_back(int(f));
  }
  if (foot.recording && foot.phase != Phase::Onset && t - foot.onset >= ns(m_o.max_signal_s))
  {
    if (finishSignal(foot, f, foot.onset + ns(m_o.max_signal_s))) ++m_count.signals_capped;
  }
}

bool TouchdownSegmenter::finishSignal(Foot& foot, std::size_t f, int64_t end)
{
  foot.recording = false;
  auto& sig = foot.signal;
  sig.erase(std::lower_bound(sig.begin(), sig.end(), end,
                             [](const Sample& a, int64_t v) { return a.t < v; }),
            sig.end());
  if (sig.empty()) return false;  // a foot without an F/T sensor
  const bool shortSignal = sig.size() < 2 || end - foot.onset < ns(m_o.min_signal_s);
  if (!foot.settled || shortSignal)
  {
    // a touchdown lifted before it settled (counted as unsettled) or a bounce
    m_count.signals_short += foot.settled;
    sig.clear();
    return false;
  }
  TCompletedSignal c{int(f), foot.onset, {}, foot.footholdOdo};
  resample(sig, end, c.samples);
  m_completed.push_back(std::move(c));
  sig.clear();
  return true;
}

void TouchdownSegmenter::resample(const std::vector<Sample>& sig, int64_t end,
                                  std::vector<hmcl::obs::TFTSample>& out)
{
  // The signal on the stream's sample grid from its first sample: a sample within a quarter
  // of a period of a grid point is taken as it is; a grid point with none (a datagram lost
  // on the way) gets the linear interpolation of its neighbours.
  const float hz = rateHz();
  const int64_t period = hz > 0 ? int64_t(std::llround(1e9 / double(hz))) : 0;
  out.clear();
  if (period <= 0 || sig.size() < 2)
  {
    for (const auto& smp : sig) out.push_back(smp.ft);
    return;
  }
  std::size_t j = 0;
  for (int64_t t = sig.front().t; t < end; t += period)
  {
    while (j + 1 < sig.size() && sig[j + 1].t <= t + period / 4) ++j;
    if (std::abs(sig[j].t - t) <= period / 4)
      out.push_back(sig[j].ft);
    else if (j + 1 < sig.size() && sig[j].t < t)
    {
      const auto& a = sig[j];
      const auto& b = sig[j + 1];
      const float u = float(double(t - a.t) / double(b.t - a.t));
      hmcl::obs::TFTSample v;
      for (std::size_t i = 0; i < 6; ++i) v[i] = a.ft[i] + u * (b.ft[i] - a.ft[i]);
      out.push_back(v);
      ++m_count.filled_samples;
    }
    else
      break;  // past the last sample
  }
}

void TouchdownSegmenter::addLateState(int64_t t, const protocol::StateMsg& s)
{
  for (std::size_t f = 0; f < 4; ++f)
  {
    auto& foot = m_feet[f];
    if (!foot.recording || !s.feet[f].ft_valid || foot.phase == Phase::Air) continue;
    const int64_t start = foot.phase == Phase::Onset ? foot.changeSince : foot.onset;
    if (t < start) continue;
    auto& sig = foot.signal;
    const auto it = std::lower_bound(sig.begin(), sig.end(), t,
                                     [](const Sample& a, int64_t v) { return a.t < v; });
    if (it != sig.end() && it->t == t) continue;
    sig.insert(it, {t, s.feet[f].ft});
    ++m_count.late_samples;
  }
}

TLiveStep TouchdownSegmenter::makeStep(int64_t t, const protocol::StateMsg& s,
                                       const mrpt::poses::CPose3D& odo, int landing,
                                       std::chrono::steady_clock::time_point arrival)
{
  const auto stamp = clockOf(t);
  const bool first = m_count.steps == 0;
  const bool zero = first || m_zeroNext;
  m_zeroNext = false;
  const mrpt::poses::CPose3D inc = zero ? mrpt::poses::CPose3D() : odo - m_prevOdo;
  std::optional<mrpt::math::CMatrixDouble66> cov;
  if (s.has_cov)
  {
    cov = unpackCov(s.cov);
    for (int i = 0; i < 6; ++i)
      if (!((*cov)(i, i) >= 0)) cov.reset();  // a negative variance: no covariance
  }

  auto mv = mrpt::obs::CActionRobotMovement3D::Create();
  mv->timestamp = stamp;
  mv->estimationMethod = mrpt::obs::CActionRobotMovement3D::emOdometry;
  mv->poseChange.mean = inc;
  if (first)
  {
    // the first step: a zero increment, with a negligible spread (the filter factors it)
    mv->poseChange.cov = m_o.cov_model.covariance(inc.norm());
    mv->poseChange.cov *= 1e-6;
  }
  else if (zero)
  {
    // after a break in the timeline: no motion known, the model's spread
    ++m_count.cov_model;
    mv->poseChange.cov = m_o.cov_model.covariance(inc.norm());
  }
  else if (cov && m_prevCov)
  {
    bool repaired = false;
    const auto Q = incrementCovTangent(*m_prevCov, *cov, inc, m_o.cov_floor, &repaired);
    if (repaired)
    {
      // the robot's covariance shrank (it re-anchored): the difference says nothing of this
      // increment, the model does
      ++m_count.cov_repaired;
      mv->poseChange.cov = m_o.cov_model.covariance(inc.norm());
    }
    else
      mv->poseChange.cov = hmcl::obs::tangentToCov(Q, inc);
  }
  else
  {
    ++m_count.cov_model;
    mv->poseChange.cov = m_o.cov_model.covariance(inc.norm());
  }
  // a robot's pose or covariance far out of range (finite, so the decoder passed it) makes
  // the increment or its covariance overflow or lose its sign: the model's covariance, and no
  // motion if the increment itself is not finite
  const auto valid = [](const mrpt::poses::CPose3DPDFGaussian& g)
  {
    bool ok = true;
    for (double v :
         {g.mean.x(), g.mean.y(), g.mean.z(), g.mean.yaw(), g.mean.pitch(), g.mean.roll()})
      ok = ok && std::isfinite(v);
    for (int i = 0; i < 6; ++i)
    {
      ok = ok && g.cov(i, i) >= 0;
      for (int j = 0; j < 6; ++j) ok = ok && std::isfinite(g.cov(i, j));
    }
    return ok;
  };
  if (!valid(mv->poseChange))
  {
    ++m_count.invalid_increments;
    mv->poseChange.cov = m_o.cov_model.covariance(inc.norm());
    if (!valid(mv->poseChange))
    {
      mv->poseChange.mean = mrpt::poses::CPose3D();
      mv->poseChange.cov = m_o.cov_model.covariance(0);
    }
  }
  m_prevOdo = odo;
  m_prevCov = cov;
  auto acts = mrpt::obs::CActionCollection::Create();
  acts->insert(*mv);

  auto fc = hmcl::obs::CObservationFootContacts::Create();
  fc->timestamp = stamp;
  fc->sensorLabel = m_label;
  fc->touchdownFoot = int8_t(landing);
  for (std::size_t f = 0; f < 4; ++f)
  {
    const auto& foot = m_feet[f];
    const auto& fs = s.feet[f];
    auto& o = fc->feet[f];
    o.position = mrpt::math::TPoint3Df(fs.position[0], fs.position[1], fs.position[2]);
    o.force = mrpt::math::TPoint3Df(0, 0, fs.normal_force);
    o.contact = foot.phase == Phase::Stance || foot.phase == Phase::LiftPending;
    o.probe = o.contact && foot.probe;
  }
  // a completed signal whose foothold, in this step's base frame, is out of a float's range
  // (odometry far out) is dropped: the step stays valid
  while (!m_completed.empty())
  {
    mrpt::math::TPoint3D local;
    odo.inverseComposePoint(m_completed.front().footholdOdo, local);
    const auto ok = [](double v) { return std::isfinite(float(v)); };
    if (ok(local.x) && ok(local.y) && ok(local.z)) break;
    m_completed.pop_front();
    ++m_count.signals_dropped;
  }
  if (!m_completed.empty())
  {
    auto& c = m_completed.front();
    fc->signalFoot = int8_t(c.foot);
    mrpt::math::TPoint3D local;
    odo.inverseComposePoint(c.footholdOdo, local);
    fc->signalPosition = mrpt::math::TPoint3Df(float(local.x), float(local.y), float(local.z));
    fc->signalOnset = clockOf(c.onset);
    fc->signalRateHz = rateHz();
    fc->touchdownSignal = std::move(c.samples);
    m_completed.pop_front();
    ++m_count.signals;
  }
  auto sf = mrpt::obs::CSensoryFrame::Create();
  sf->insert(fc);
  if (m_haveMocap && std::abs(t - m_mocapStamp) <= ns(m_o.mocap_max_age_s))
  {
    sf->insert(hmcl::obs::robotPose("ground_truth", m_mocap, stamp));
    ++m_count.steps_with_ground_truth;
  }
  sf->insert(hmcl::obs::robotPose("odometry", odo, stamp));
  ++m_count.steps;

  TLiveStep st;
  st.acts = acts;
  st.sf = sf;
  st.stamp_ns = t;
  st.touchdown_foot = landing;
  st.completed_at = arrival;
  return st;
}

}  // namespace hmcl::hwdrivers
