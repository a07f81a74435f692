// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/hwdrivers/protocol.h>

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace hmcl::hwdrivers
{
/** What the receiver saw, datagram by datagram. */
struct TStreamCounters
{
  std::size_t datagrams = 0;  ///< everything that arrived
  std::size_t accepted = 0;   ///< decoded, new, passed on (in order or reordered)
  std::array<std::size_t, protocol::kNumDecodeErrors> malformed{};  ///< by DecodeError
  std::size_t duplicated = 0;  ///< a sequence number already received
  std::size_t reordered = 0;   ///< older than the newest received, not received before
  std::size_t restarts = 0;    ///< a new stream id after the first
  std::size_t unexpected = 0;  ///< a valid message of a type the localizer does not take
  std::size_t queue_overflows = 0;  ///< datagrams dropped because the queue was full
  std::size_t lost() const { return m_lost; }
  std::size_t malformedTotal() const;

  std::size_t m_lost = 0;  ///< sequence numbers never received (updated by the monitor)
};

/** Classifies datagrams by sequence number, per stream id: new in order, reordered (late),
 *  duplicate; a new stream id is a sender restart. Lost = sequence numbers below the
 *  newest received that never arrived. */
class StreamMonitor
{
 public:
  enum class Verdict
  {
    Malformed,
    Duplicate,
    InOrder,
    Late
  };
  /** Decodes one datagram of `n` bytes (`stored` of them in `data`) and counts it. */
  Verdict process(const uint8_t* data, std::size_t n, std::size_t stored, protocol::Message& msg,
                  std::string* why = nullptr);
  const TStreamCounters& counters() const { return m_c; }
  TStreamCounters& counters() { return m_c; }

 private:
  struct Stream
  {
    uint32_t maxSeq = 0;
    std::size_t distinct = 0;
    std::vector<uint64_t> seen;  ///< bit per sequence number
    bool test(uint32_t s) const
    {
      return (s >> 6) < seen.size() && (seen[s >> 6] >> (s & 63) & 1u);
    }
    void set(uint32_t s);
  };
  void updateLost();
  TStreamCounters m_c;
  std::map<uint32_t, Stream> m_streams;
  bool m_any = false;
  uint32_t m_current = 0;
};
}  // namespace hmcl::hwdrivers
