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
  std::size_t duplicated = 0;       ///< a sequence number already received
  std::size_t reordered = 0;        ///< older than the newest received, not received before
  std::size_t restarts = 0;         ///< a new stream id after the first
  std::size_t unexpected = 0;       ///< a valid message of a type the localizer does not take
  std::size_t queue_overflows = 0;  ///< datagrams dropped because the queue was full
  std::size_t lost() const { return m_lost; }
  std::size_t malformedTotal() const;

  std::size_t m_lost = 0;  ///< sequence numbers never received (updated by the monitor)
};

/** Classifies datagrams by sequence number, per stream id: new in order, reordered (late),
 *  duplicate; a new stream id is a sender restart. Sequence numbers are unwrapped (they may
 *  start anywhere and wrap at 2^32); lost = numbers between the first and the newest received
 *  of a stream that never arrived (a datagram dropped by a full queue is one of them). */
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
  /** True after process() saw the first datagram of a new stream (a restart). */
  bool newStream() const { return m_newStream; }

 private:
  /** Sequence numbers within this many of the newest are told apart exactly (duplicate or
   *  late); older ones are taken as late. */
  static constexpr uint32_t kWindow = 1u << 16;
  struct Stream
  {
    int64_t base = 0, newest = 0;  ///< unwrapped sequence numbers
    uint32_t last = 0;             ///< newest, as sent
    std::size_t distinct = 0;
    std::vector<uint64_t> seen = std::vector<uint64_t>(kWindow / 64, 0);  ///< bit per number
    uint64_t order = 0;  ///< when the stream was last active (for eviction)
    /** The window's bit of number e (e may be negative: numbers before the first seen). */
    static std::size_t bit(int64_t e) { return std::size_t(uint64_t(e) % kWindow); }
    bool test(int64_t e) const { return seen[bit(e) >> 6] >> (bit(e) & 63) & 1u; }
    void set(int64_t e) { seen[bit(e) >> 6] |= uint64_t(1) << (bit(e) & 63); }
    void clear(int64_t e) { seen[bit(e) >> 6] &= ~(uint64_t(1) << (bit(e) & 63)); }
    std::size_t lost() const { return std::size_t(newest - base + 1) - distinct; }
  };
  TStreamCounters m_c;
  std::map<uint32_t, Stream> m_streams;
  uint64_t m_order = 0;
  bool m_any = false, m_newStream = false;
  uint32_t m_current = 0;
};
}  // namespace hmcl::hwdrivers
