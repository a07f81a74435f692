// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/hwdrivers/odometry_cov.h>
#include <hmcl/localize/step_source.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/serialization/CArchive.h>

#include <algorithm>
#include <csignal>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>

namespace hmcl::localize
{
// --- rawlog ----------------------------------------------------------------------------
RawlogStepSource::RawlogStepSource(const std::string& file, std::ostream& log)
{
  log << "Reading rawlog " << file << " ...\n";
  m_steps = read_rawlog(file, &log);
  log << "  " << m_steps.size() << " steps\n";
  for (std::size_t k = 0; k < m_steps.size(); ++k) validate_step(m_steps[k], file, k);
}

bool RawlogStepSource::next(RawlogStep& s)
{
  if (m_next >= m_steps.size()) return false;
  s = m_steps[m_next++];
  return true;
}

// --- live ------------------------------------------------------------------------------
namespace
{
void onSignal(int)
{
  LiveStepSource::stopRequested() = true;
}
}  // namespace

double percentile(std::vector<double> v, double p)
{
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, std::size_t(std::ceil(p * double(v.size())) - 1));
  return v[i];
}

std::atomic<bool>& LiveStepSource::stopRequested()
{
  static std::atomic<bool> flag{false};
  return flag;
}

LiveStepSource::LiveStepSource(const TLiveOptions& o, std::ostream& log) : m_o(o)
{
  m_sensor = std::make_unique<hmcl::hwdrivers::CQuadrupedStateSensor>();
  m_sensor->configure(o.listen, o.segmentation, o.queue_size);
  m_sensor->initialize();
  // the first Ctrl-C / SIGTERM ends the run after the current step; a second one (the
  // handler resets itself) kills as usual
  stopRequested() = false;
  struct sigaction sa
  {
  };
  sa.sa_handler = onSignal;
  sa.sa_flags = SA_RESETHAND;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &m_oldInt);
  sigaction(SIGTERM, &sa, &m_oldTerm);
  m_handlers = true;
  log << "[LiveInput]\n  listening on " << o.listen.host << ":" << m_sensor->localPort()
      << (o.reply_to ? ", POSE to " + o.reply_to->str() : std::string(", no POSE replies"))
      << (o.idle_exit_s > 0 ? ", ending after " + std::to_string(o.idle_exit_s) + " s idle"
                            : std::string())
      << "\n";
  o.segmentation.dumpToTextStream(log);
  if (o.reply_to)
  {
    m_reply = hmcl::hwdrivers::UdpSocket::sender();
    std::random_device rd;  // an identifier of this sender, not part of any result
    m_replyStream = rd();
  }
  m_receivedFile = o.out_dir + "/received.rawlog";
  m_received.open(m_receivedFile, std::ios::binary | std::ios::trunc);
  if (!m_received) throw std::runtime_error("cannot write '" + m_receivedFile + "'");
  m_latencyCsv.open(o.out_dir + "/latency.csv");
  m_latencyCsv << "step,stamp_ns,latency_ms\n";
  m_start = std::chrono::steady_clock::now();
}

LiveStepSource::~LiveStepSource()
{
  if (m_sensor) m_sensor->stop();
  if (m_handlers)
  {
    sigaction(SIGINT, &m_oldInt, nullptr);
    sigaction(SIGTERM, &m_oldTerm, nullptr);
  }
}

bool LiveStepSource::next(RawlogStep& s)
{
  auto lastReport = std::chrono::steady_clock::now();
  for (;;)
  {
    if (stopRequested())
    {
      m_end = "signal";
      return false;
    }
    if (m_queue.empty())
    {
      if (m_o.idle_exit_s > 0 && m_sensor->receivedAny() &&
          m_sensor->secondsSinceLastDatagram() > m_o.idle_exit_s)
      {
        m_end = "idle";
        return false;
      }
      if (m_waiting && std::chrono::steady_clock::now() - lastReport > std::chrono::seconds(1))
      {
        m_waiting();
        lastReport = std::chrono::steady_clock::now();
      }
      for (auto& st : m_sensor->poll(100)) m_queue.push_back(std::move(st));
      if (m_queue.empty() && m_signalWork)
        for (const auto& c : m_sensor->pending())
          m_signalWork(c.foot, hmcl::hwdrivers::TouchdownSegmenter::clockOf(c.onset), c.samples);
      continue;
    }
    auto st = std::move(m_queue.front());
    m_queue.pop_front();
    try
    {
      RawlogStep raw{st.acts, st.sf};
      validate_step(raw, "live stream", m_answered);
      if (m_carry)
      {
        // the motion of skipped steps goes into this one
        auto mv = st.acts->getActionByClass<mrpt::obs::CActionRobotMovement3D>();
        mv->poseChange = *m_carry + mv->poseChange;
        m_carry.reset();
      }
      // The filter runs on the step as read back from its serialized bytes, the bytes that
      // received.rawlog gets: a replay of the file is then this run exactly.
      m_bytes.clear();
      mrpt::io::CMemoryStream buf;
      auto out = mrpt::serialization::archiveFrom(buf);
      out << *st.acts << *st.sf;
      m_bytes.assign(static_cast<const char*>(buf.getRawBufferData()),
                     static_cast<const char*>(buf.getRawBufferData()) + buf.getTotalBytesCount());
      buf.Seek(0);
      auto in = mrpt::serialization::archiveFrom(buf);
      s.acts = mrpt::obs::CActionCollection::Create();
      s.sf = mrpt::obs::CSensoryFrame::Create();
      in >> *s.acts >> *s.sf;
      m_completed = st.completed_at;
      m_stamp = st.stamp_ns;
      return true;
    }
    catch (const std::exception& e)
    {
      ++m_invalid;
      std::cerr << "haptic-localize: skipped a step: " << e.what() << "\n";
      if (auto mv =
              st.acts ? st.acts->getActionByClass<mrpt::obs::CActionRobotMovement3D>() : nullptr)
      {
        const auto& pc = mv->poseChange;
        bool finite = true;
        for (double v : {pc.mean.x(), pc.mean.y(), pc.mean.z(), pc.mean.yaw(), pc.mean.pitch(),
                         pc.mean.roll()})
          finite = finite && std::isfinite(v);
        if (finite) m_carry = m_carry ? *m_carry + pc : pc;
      }
    }
  }
}

void LiveStepSource::stepDone(const RawlogStep& /*s*/, std::size_t k,
                              const hmcl::pf::TStepResult& r)
{
  const int64_t stamp = m_stamp;
  if (m_o.reply_to)
  {
    namespace P = hmcl::hwdrivers::protocol;
    P::Message m;
    m.header.type = P::MsgType::Pose;
    m.header.stream_id = m_replyStream;
    m.header.seq = m_replySeq++;
    m.header.stamp_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                            std::chrono::system_clock::now().time_since_epoch())
                            .count();
    P::PoseMsg p;
    p.step = uint32_t(k);
    p.flags = (r.zonly ? 1u : 0u) | (r.resampled ? 2u : 0u);
    p.touchdown_stamp_ns = stamp;
    p.pose = hmcl::hwdrivers::toPose7(r.estimate);
    mrpt::math::CMatrixDouble66 cov;
    cov.setZero();
    const double yaw = r.std_yaw_deg * M_PI / 180;
    cov(0, 0) = r.std_x * r.std_x;
    cov(1, 1) = r.std_y * r.std_y;
    cov(2, 2) = r.std_z * r.std_z;
    cov(5, 5) = yaw * yaw;
    p.cov = hmcl::hwdrivers::packCov(cov);
    p.std_xy = float(r.std_xy);
    p.ess = float(r.ess);
    m.body = p;
    const auto d = P::encode(m);
    m_reply.sendTo(*m_o.reply_to, d.data(), d.size());
  }
  m_latMs.push_back(
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - m_completed)
          .count());
  m_latencyCsv << k << "," << stamp << "," << std::fixed << std::setprecision(3) << m_latMs.back()
               << "\n";
  ++m_answered;
  // the step as it went into the filter, flushed: a replay of the file is this run
  m_received.write(m_bytes.data(), std::streamsize(m_bytes.size()));
  m_received.flush();
  if (!m_received) throw std::runtime_error("error writing '" + m_receivedFile + "'");
}

std::string LiveStepSource::status() const
{
  std::ostringstream o;
  const auto& c = m_sensor->streamCounters();
  o << std::fixed << std::setprecision(1);
  const double idle = m_sensor->secondsSinceLastDatagram();
  if (m_sensor->receivedAny() && idle > m_o.stall_s) o << "STREAM STALLED " << idle << " s, ";
  if (!m_sensor->receivedAny()) o << "waiting for the robot, ";
  o << c.datagrams << " datagrams";
  if (c.lost() || c.malformedTotal() || c.duplicated || c.reordered || c.restarts)
    o << " (lost " << c.lost() << ", bad " << c.malformedTotal() << ", dup " << c.duplicated
      << ", reord " << c.reordered << ", restarts " << c.restarts << ")";
  if (!m_latMs.empty()) o << std::setprecision(2) << ", latency " << m_latMs.back() << " ms";
  return o.str();
}

void LiveStepSource::finish(std::ostream& log)
{
  if (m_finished) return;
  m_finished = true;
  m_sensor->stop();
  // a last look at what arrived: counters complete (steps still queued are not run)
  for (auto& st : m_sensor->poll(0)) m_queue.push_back(std::move(st));
  m_received.close();
  m_latencyCsv.close();
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
  std::ofstream j(m_o.out_dir + "/live_stats.json");
  j << std::setprecision(6) << "{\n  \"steps\": " << m_answered
    << ",\n  \"steps_not_run\": " << m_queue.size() << ",\n  \"invalid_steps\": " << m_invalid
    << ",\n  \"end\": \"" << (m_end.empty() ? "error" : m_end) << "\",\n  \"seconds\": " << secs
    << ",\n";
  m_sensor->writeJson(j, "  ");
  j << ",\n  \"latency_ms\": {\"p50\": " << percentile(m_latMs, 0.5)
    << ", \"p90\": " << percentile(m_latMs, 0.9) << ", \"p99\": " << percentile(m_latMs, 0.99)
    << ", \"max\": " << percentile(m_latMs, 1.0) << "}\n}\n";
  const auto& c = m_sensor->streamCounters();
  log << "Live input (" << (m_end.empty() ? "error" : m_end) << "): " << m_answered
      << " steps answered, " << c.datagrams << " datagrams, " << c.accepted << " accepted, "
      << c.malformedTotal() << " malformed, " << c.duplicated << " duplicated, " << c.reordered
      << " reordered, " << c.lost() << " lost, " << c.restarts << " restarts, " << c.queue_overflows
      << " queue overflows\n"
      << std::fixed << std::setprecision(2) << "  latency touchdown datagram -> POSE [ms]: p50 "
      << percentile(m_latMs, 0.5) << ", p99 " << percentile(m_latMs, 0.99) << ", max "
      << percentile(m_latMs, 1.0) << "\n";
}

}  // namespace hmcl::localize
