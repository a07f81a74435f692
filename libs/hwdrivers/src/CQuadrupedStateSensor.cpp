// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/hwdrivers/CQuadrupedStateSensor.h>
#include <mrpt/obs/CActionRobotMovement3D.h>

#include <ostream>

IMPLEMENTS_GENERIC_SENSOR(CQuadrupedStateSensor, hmcl::hwdrivers)

namespace hmcl::hwdrivers
{
namespace
{
int64_t steadyNs(std::chrono::steady_clock::time_point t)
{
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}
}  // namespace

CQuadrupedStateSensor::CQuadrupedStateSensor()
    : m_seg(std::make_unique<TouchdownSegmenter>(m_segOpts, m_label))
{
  m_sensorLabel = m_label;
}

CQuadrupedStateSensor::~CQuadrupedStateSensor()
{
  stop();
}

void CQuadrupedStateSensor::configure(const Endpoint& listen, const TSegmenterOptions& seg,
                                      std::size_t queueSize, const std::string& label)
{
  m_listen = listen;
  m_segOpts = seg;
  m_queueSize = std::max<std::size_t>(queueSize, 16);
  m_label = label;
  m_sensorLabel = label;
  m_seg = std::make_unique<TouchdownSegmenter>(m_segOpts, m_label);
}

void CQuadrupedStateSensor::loadConfig_sensorSpecific(const mrpt::config::CConfigFileBase& c,
                                                      const std::string& s)
{
  TSegmenterOptions seg;
  std::size_t q = 16384;
  loadInputOptions(c, s,
                   {"driver", "process_rate", "sensorLabel", "max_queue_len", "grab_decimation",
                    "listen", "rawlog-grabber-ignore"},
                   seg, q);
  hmcl::common::requireKey(c, s, "listen");
  const std::string where =
      "file " + hmcl::common::configFileName(c) + ", section [" + s + "], key 'listen'";
  configure(Endpoint::parse(c.read_string(s, "listen", ""), where), seg, q,
            c.read_string(s, "sensorLabel", "feet"));
}

void CQuadrupedStateSensor::loadInputOptions(const mrpt::config::CConfigFileBase& c,
                                             const std::string& s,
                                             const std::set<std::string>& otherKeys,
                                             TSegmenterOptions& seg, std::size_t& queueSize)
{
  std::set<std::string> allowed = otherKeys;
  allowed.insert("queue_size");
  for (const auto& k : TSegmenterOptions::keys()) allowed.insert(k);
  hmcl::common::checkKnownKeys(c, s, allowed);
  seg.loadFromConfigFile(c, s);
  queueSize = std::size_t(
      hmcl::common::readDoubleInRange(c, s, "queue_size", double(queueSize), 16, 1 << 20));
}

void CQuadrupedStateSensor::initialize()
{
  if (m_thread.joinable()) return;
  m_sock = UdpSocket::bind(m_listen);
  m_port = m_sock.localPort();
  m_ring.assign(m_queueSize, Raw{});
  m_head = m_count = 0;
  m_lastArrivalNs = 0;
  m_stop = false;
  m_thread = std::thread([this] { receiverLoop(); });
  m_state = ssWorking;
}

void CQuadrupedStateSensor::stop()
{
  m_stop = true;
  if (m_thread.joinable()) m_thread.join();
}

void CQuadrupedStateSensor::receiverLoop()
{
  Raw r;
  while (!m_stop)
  {
    const long n = m_sock.receive(r.buf.data(), r.buf.size(), 50);
    if (n < 0) continue;
    r.n = uint32_t(n);
    r.arrival = std::chrono::steady_clock::now();
    m_lastArrivalNs = steadyNs(r.arrival);
    {
      std::lock_guard<std::mutex> lk(m_mtx);
      if (m_count == m_ring.size())
      {
        ++m_overflows;
        continue;
      }
      m_ring[(m_head + m_count) % m_ring.size()] = r;
      ++m_count;
    }
    m_cv.notify_one();
  }
}

double CQuadrupedStateSensor::secondsSinceLastDatagram() const
{
  return 1e-9 * double(steadyNs(std::chrono::steady_clock::now()) - m_lastArrivalNs.load());
}

std::vector<TLiveStep> CQuadrupedStateSensor::poll(int timeoutMs)
{
  m_batch.clear();
  {
    std::unique_lock<std::mutex> lk(m_mtx);
    if (m_count == 0 && timeoutMs > 0)
      m_cv.wait_for(lk, std::chrono::milliseconds(timeoutMs), [this] { return m_count > 0; });
    while (m_count > 0)
    {
      m_batch.push_back(m_ring[m_head]);
      m_head = (m_head + 1) % m_ring.size();
      --m_count;
    }
  }
  std::vector<TLiveStep> steps;
  for (const auto& r : m_batch) handle(r, steps);
  m_monitor.counters().queue_overflows = m_overflows.load();
  return steps;
}

void CQuadrupedStateSensor::handle(const Raw& r, std::vector<TLiveStep>& out)
{
  if (m_prevArrival.time_since_epoch().count() != 0)
    m_longestGap =
        std::max(m_longestGap, std::chrono::duration<double>(r.arrival - m_prevArrival).count());
  m_prevArrival = r.arrival;
  protocol::Message msg;
  const auto v =
      m_monitor.process(r.buf.data(), r.n, std::min<std::size_t>(r.n, r.buf.size()), msg);
  if (v == StreamMonitor::Verdict::Malformed || v == StreamMonitor::Verdict::Duplicate) return;
  const bool late = v == StreamMonitor::Verdict::Late;
  if (const auto* s = std::get_if<protocol::StateMsg>(&msg.body))
  {
    if (late)
      m_seg->addLateState(msg.header.stamp_ns, *s);
    else
      m_seg->addState(msg.header.stamp_ns, *s, out, r.arrival);
  }
  else if (const auto* m = std::get_if<protocol::MocapMsg>(&msg.body))
  {
    if (!late) m_seg->addMocap(msg.header.stamp_ns, *m);  // a late one is older than the last
  }
  else
    ++m_monitor.counters().unexpected;
}

void CQuadrupedStateSensor::doProcess()
{
  for (const auto& st : poll(0))
  {
    std::vector<mrpt::serialization::CSerializable::Ptr> objs;
    if (auto a = st.acts->getActionByClass<mrpt::obs::CActionRobotMovement3D>()) objs.push_back(a);
    for (const auto& o : *st.sf) objs.push_back(o);
    appendObservations(objs);
  }
}

void CQuadrupedStateSensor::writeJson(std::ostream& o, const std::string& in) const
{
  const auto& c = m_monitor.counters();
  const auto& s = m_seg->counters();
  o << in << "\"stream\": {\"datagrams\": " << c.datagrams << ", \"accepted\": " << c.accepted
    << ", \"malformed\": " << c.malformedTotal() << ", \"malformed_by_reason\": {";
  for (std::size_t i = 1; i < protocol::kNumDecodeErrors; ++i)
    o << (i > 1 ? ", " : "") << "\"" << protocol::errorName(protocol::DecodeError(i))
      << "\": " << c.malformed[i];
  o << "}, \"duplicated\": " << c.duplicated << ", \"reordered\": " << c.reordered
    << ", \"lost\": " << c.lost() << ", \"restarts\": " << c.restarts
    << ", \"unexpected_type\": " << c.unexpected << ", \"queue_overflows\": " << c.queue_overflows
    << ", \"longest_gap_s\": " << m_longestGap << "},\n";
  o << in << "\"segmentation\": {\"states\": " << s.states
    << ", \"stale_states\": " << s.stale_states << ", \"mocaps\": " << s.mocaps
    << ", \"steps\": " << s.steps << ", \"touchdowns\": " << s.touchdowns
    << ", \"flickers\": " << s.flickers << ", \"unsettled\": " << s.unsettled
    << ", \"signals\": " << s.signals << ", \"signals_capped\": " << s.signals_capped
    << ", \"signals_short\": " << s.signals_short
    << ", \"signals_pending\": " << m_seg->pendingSignals()
    << ", \"late_samples\": " << s.late_samples << ", \"filled_samples\": " << s.filled_samples
    << ", \"cov_model\": " << s.cov_model << ", \"cov_repaired\": " << s.cov_repaired
    << ", \"steps_with_ground_truth\": " << s.steps_with_ground_truth
    << ", \"timeline_resets\": " << s.timeline_resets
    << ", \"signals_dropped\": " << s.signals_dropped
    << ", \"invalid_increments\": " << s.invalid_increments << "}";
}
}  // namespace hmcl::hwdrivers
