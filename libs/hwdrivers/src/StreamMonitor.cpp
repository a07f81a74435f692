// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/hwdrivers/StreamMonitor.h>

namespace hmcl::hwdrivers
{
namespace
{
constexpr std::size_t kMaxStreams = 16;
}  // namespace

std::size_t TStreamCounters::malformedTotal() const
{
  std::size_t n = 0;
  for (std::size_t i = 1; i < malformed.size(); ++i) n += malformed[i];
  return n;
}

StreamMonitor::Verdict StreamMonitor::process(const uint8_t* data, std::size_t n,
                                              std::size_t stored, protocol::Message& msg,
                                              std::string* why)
{
  ++m_c.datagrams;
  m_newStream = false;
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
    m_newStream = true;
    m_current = id;
    if (m_streams.size() >= kMaxStreams)
    {
      // forget the longest idle stream (a late datagram of it would count as a new one)
      auto oldest = m_streams.begin();
      for (auto j = m_streams.begin(); j != m_streams.end(); ++j)
        if (j->second.order < oldest->second.order) oldest = j;
      m_streams.erase(oldest);
    }
    Stream st;
    st.base = st.newest = 0;
    st.last = seq;
    st.set(0);
    st.distinct = 1;
    st.order = ++m_order;
    m_streams.emplace(id, std::move(st));
    ++m_c.accepted;
    return Verdict::InOrder;
  }
  Stream& st = it->second;
  st.order = ++m_order;
  // unwrap: the newest number plus the signed distance to it (mod 2^32)
  const int64_t ext = st.newest + int64_t(int32_t(seq - st.last));
  const std::size_t lostBefore = st.lost();
  Verdict v;
  if (ext > st.newest)
  {
    // clear the window's bits for the numbers skipped and the new one
    const int64_t from = std::max(st.newest + 1, ext - int64_t(kWindow) + 1);
    for (int64_t k = from; k <= ext; ++k) st.clear(k);
    st.newest = ext;
    st.last = seq;
    st.set(ext);
    ++st.distinct;
    v = id == m_current ? Verdict::InOrder : Verdict::Late;
  }
  else if (ext <= st.newest - int64_t(kWindow) || ext < st.base - int64_t(kWindow))
  {
    // too old to tell: taken as late (its number is outside the window)
    v = Verdict::Late;
  }
  else if (ext >= st.base && st.test(ext))
  {
    ++m_c.duplicated;
    return Verdict::Duplicate;
  }
  else
  {
    if (ext < st.base)
    {
      for (int64_t k = ext; k < st.base; ++k) st.clear(k);
      st.base = ext;
    }
    st.set(ext);
    ++st.distinct;
    v = Verdict::Late;
  }
  if (v == Verdict::Late) ++m_c.reordered;
  ++m_c.accepted;
  m_c.m_lost = m_c.m_lost + st.lost() - lostBefore;
  return v;
}
}  // namespace hmcl::hwdrivers
