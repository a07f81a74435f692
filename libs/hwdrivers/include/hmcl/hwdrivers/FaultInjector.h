// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <mrpt/random/RandomGenerators.h>

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <vector>

namespace hmcl::hwdrivers
{
/** Probabilities of the faults a network and a sender inflict on a datagram stream. */
struct TFaultOptions
{
  double loss = 0;       ///< a datagram is not sent
  double reorder = 0;    ///< a datagram is held and sent after the next one
  double duplicate = 0;  ///< a datagram is sent twice
  double garbage = 0;    ///< a datagram of random bytes (never starting 'HMCL') is sent before
  double truncate = 0;   ///< a datagram is cut short (at 4 bytes or more) instead of sent whole
  uint32_t seed = 1;
};

/** What was done, for comparison with the receiver's counters. */
struct TFaultCounters
{
  std::size_t messages = 0;  ///< datagrams handed in
  std::size_t sent = 0;      ///< datagrams put on the wire (duplicates and garbage included)
  std::size_t dropped = 0, reordered = 0, duplicated = 0, garbage = 0, truncated = 0;
  void writeJson(std::ostream& o) const;
};

/** Applies TFaultOptions to datagrams on their way out. At most one of loss / truncate /
 *  reorder / duplicate hits a datagram; garbage is independent. `send` puts one datagram on
 *  the wire. */
class FaultInjector
{
 public:
  using Send = std::function<void(const std::vector<uint8_t>&)>;
  FaultInjector(const TFaultOptions& o, Send send);
  void push(const std::vector<uint8_t>& d);
  /** Sends a held datagram (at the end of the stream or before a restart). */
  void flush();
  const TFaultCounters& counters() const { return m_c; }

 private:
  void out(const std::vector<uint8_t>& d);
  TFaultOptions m_o;
  Send m_send;
  mrpt::random::CRandomGenerator m_rng;
  std::optional<std::vector<uint8_t>> m_held;
  TFaultCounters m_c;
};
}  // namespace hmcl::hwdrivers
