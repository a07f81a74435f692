// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/hwdrivers/FaultInjector.h>

#include <ostream>

namespace hmcl::hwdrivers
{
void TFaultCounters::writeJson(std::ostream& o) const
{
  o << "{\"messages\": " << messages << ", \"sent\": " << sent << ", \"dropped\": " << dropped
    << ", \"reordered\": " << reordered << ", \"duplicated\": " << duplicated
    << ", \"garbage\": " << garbage << ", \"truncated\": " << truncated << "}";
}

FaultInjector::FaultInjector(const TFaultOptions& o, Send send) : m_o(o), m_send(std::move(send))
{
  m_rng.randomize(o.seed);
}

void FaultInjector::out(const std::vector<uint8_t>& d)
{
  m_send(d);
  ++m_c.sent;
}

void FaultInjector::push(const std::vector<uint8_t>& d)
{
  ++m_c.messages;
  if (m_rng.drawUniform(0.0, 1.0) < m_o.garbage)
  {
    std::vector<uint8_t> g(1 + m_rng.drawUniform32bit() % 600);
    for (auto& b : g) b = uint8_t(m_rng.drawUniform32bit());
    if (g[0] == 'H') g[0] = 'X';  // never the magic
    out(g);
    ++m_c.garbage;
  }
  const double u = m_rng.drawUniform(0.0, 1.0);
  double acc = m_o.loss;
  if (u < acc)
  {
    ++m_c.dropped;
    return;
  }
  if (u < (acc += m_o.truncate) && d.size() > 4)
  {
    std::vector<uint8_t> now(
        d.begin(), d.begin() + std::ptrdiff_t(4 + m_rng.drawUniform32bit() % (d.size() - 4)));
    ++m_c.truncated;
    out(now);
    return;  // a held datagram waits for a whole one: the receiver does not see this one's number
  }
  const bool reorder = u < (acc += m_o.reorder);
  const bool duplicate = !reorder && u < acc + m_o.duplicate;
  if (reorder && !m_held)
  {
    m_held = d;  // goes out after the next datagram
    return;
  }
  out(d);  // (a reorder drawn while one is held: sent as it is)
  if (duplicate)
  {
    out(d);
    ++m_c.duplicated;
  }
  if (m_held)
  {
    out(*m_held);
    m_held.reset();
    ++m_c.reordered;
  }
}

void FaultInjector::flush()
{
  if (m_held) out(*m_held);  // nothing came after it: not reordered
  m_held.reset();
}
}  // namespace hmcl::hwdrivers
