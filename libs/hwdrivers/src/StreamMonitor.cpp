// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/hwdrivers/StreamMonitor.h>

namespace hmcl::hwdrivers
{
namespace
{
/** A stream whose sequence jumps this far ahead is refused (its bitmap would be huge). */
constexpr uint32_t kMaxSeq = 1u << 28;
}  // namespace

std::size_t TStreamCounters::malformedTotal() const
{
  std::size_t n = 0;
  for (std::size_t i = 1; i < malformed.size(); ++i) n += malformed[i];
  return n;
}

void StreamMonitor::Stream::set(uint32_t s)
{
  if ((s >> 6) >= seen.size()) seen.resize((s >> 6) + 1 + seen.size() / 2, 0);
  seen[s >> 6] |= uint64_t(1) << (s & 63);
  ++distinct;
}

StreamMonitor::Verdict StreamMonitor::process(const uint8_t* data, std::size_t n,
                                              std::size_t stored, protocol::Message& msg,
                                              std::string* why)
{
  ++m_c.datagrams;
  protocol::DecodeError e;
  if (stored < n)
  {
    // larger than any message: only its head was kept
    e = protocol::decode(data, stored, msg, why);
    if (e == protocol::DecodeError::None || e == protocol::DecodeError::Truncated)
      e = protocol::DecodeError::Oversized;
  }
  else
    e = protocol::decode(data, n, msg, why);
  if (e == protocol::DecodeError::None && msg.header.seq >= kMaxSeq)
  {
    e = protocol::DecodeError::BadValue;
    if (why) *why = "sequence number beyond 2^28";
  }
  if (e != protocol::DecodeError::None)
  {
    ++m_c.malformed[std::size_t(e)];
    return Verdict::Malformed;
  }
  const uint32_t id = msg.header.stream_id, seq = msg.header.seq;
  auto it = m_streams.find(id);
  if (it == m_streams.end())
  {
    if (m_any) ++m_c.restarts;
    m_any = true;
    m_current = id;
    it = m_streams.emplace(id, Stream{}).first;
  }
  Stream& st = it->second;
  if (st.test(seq))
  {
    ++m_c.duplicated;
    return Verdict::Duplicate;
  }
  const bool late = st.distinct > 0 && seq < st.maxSeq;
  // datagrams of an earlier stream arriving after a restart are late too
  const bool oldStream = id != m_current;
  st.set(seq);
  if (st.distinct == 1 || seq > st.maxSeq) st.maxSeq = seq;
  ++m_c.accepted;
  updateLost();
  if (late || oldStream)
  {
    ++m_c.reordered;
    return Verdict::Late;
  }
  return Verdict::InOrder;
}

void StreamMonitor::updateLost()
{
  std::size_t lost = 0;
  for (const auto& [id, st] : m_streams) lost += std::size_t(st.maxSeq) + 1 - st.distinct;
  m_c.m_lost = lost;
}
}  // namespace hmcl::hwdrivers
