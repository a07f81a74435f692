// SPDX-License-Identifier: BSD-3-Clause
// Target: a sequence of datagrams through the live receive path as CQuadrupedStateSensor
// runs it: StreamMonitor (decode, duplicates, reordering, restarts) then TouchdownSegmenter
// (contacts, foothold, F/T signals, increments). Every step it makes must pass the checks
// a rawlog step passes (validate_step), since a live run is recorded as a rawlog.
// Input: records of a little-endian u16 (bit 15: keep the datagram's CRC as it is, else it
// is made right; bits 0-14: length) and the datagram.
#include <hmcl/hwdrivers/StreamMonitor.h>
#include <hmcl/hwdrivers/TouchdownSegmenter.h>
#include <hmcl/localize/rawlog_source.h>
#include <hmcl/obs/registration.h>

#include "fuzz_common.h"
#include "protocol_seeds.h"

namespace
{
namespace p = hmcl::hwdrivers::protocol;
using hmcl::hwdrivers::StreamMonitor;

std::string record(const std::vector<uint8_t>& d, bool keepCrc = false)
{
  const uint16_t n = uint16_t(d.size() | (keepCrc ? 0x8000u : 0u));
  std::string s = {char(n & 0xff), char(n >> 8)};
  return s + std::string(d.begin(), d.end());
}
}  // namespace

std::vector<hmcl::fuzz::Seed> hmcl::fuzz::seeds()
{
  std::string walk, faults;
  const auto msgs = walkMessages(40, 0xabcd, 4294967290u);  // wraps at 2^32
  for (const auto& m : msgs) walk += record(p::encode(m));
  // lost, duplicated and reordered datagrams, a corrupt one, then a restart
  for (std::size_t i = 0; i < msgs.size(); ++i)
  {
    if (i % 9 == 4) continue;
    if (i % 11 == 5 && i + 1 < msgs.size()) faults += record(p::encode(msgs[i + 1]));
    faults += record(p::encode(msgs[i]));
    if (i % 13 == 6) faults += record(p::encode(msgs[i]));
  }
  auto bad = p::encode(msgs[3]);
  bad[40] ^= 0x10;
  faults += record(bad, true);
  for (const auto& m : walkMessages(15, 0x1234, 0)) faults += record(p::encode(m));
  return {{"walk", walk}, {"faults", faults}};
}

int hmcl::fuzz::testOneInput(const uint8_t* data, std::size_t size)
{
  hmcl::obs::registerAllClasses();
  StreamMonitor monitor;
  hmcl::hwdrivers::TouchdownSegmenter seg(hmcl::hwdrivers::TSegmenterOptions{});
  std::vector<hmcl::hwdrivers::TLiveStep> steps;
  auto arrival = std::chrono::steady_clock::time_point{} + std::chrono::hours(1);
  for (std::size_t pos = 0; pos + 2 <= size;)
  {
    const uint16_t head = uint16_t(data[pos] | data[pos + 1] << 8);
    const std::size_t n = std::min<std::size_t>(head & 0x7fff, size - pos - 2);
    std::vector<uint8_t> d(data + pos + 2, data + pos + 2 + n);
    pos += 2 + n;
    if (!(head & 0x8000) && n >= p::kHeaderSize)
    {
      uint32_t crc = p::crc32(d.data(), 28);
      crc = p::crc32(d.data() + p::kHeaderSize, n - p::kHeaderSize, crc);
      for (int i = 0; i < 4; ++i) d[28 + i] = uint8_t(crc >> (8 * i));
    }
    arrival += std::chrono::milliseconds(1);
    p::Message msg;
    const auto v = monitor.process(d.data(), d.size(), d.size(), msg);
    if (v == StreamMonitor::Verdict::Malformed || v == StreamMonitor::Verdict::Duplicate) continue;
    const bool late = v == StreamMonitor::Verdict::Late;
    if (const auto* s = std::get_if<p::StateMsg>(&msg.body))
    {
      if (late)
        seg.addLateState(msg.header.stamp_ns, *s);
      else
        seg.addState(msg.header.stamp_ns, *s, steps, arrival);
    }
    else if (const auto* m = std::get_if<p::MocapMsg>(&msg.body))
    {
      if (!late) seg.addMocap(msg.header.stamp_ns, *m);
    }
  }
  hmcl::fuzz::note(std::to_string(monitor.counters().accepted) + " datagrams accepted, " +
                   std::to_string(steps.size()) + " steps");
  for (std::size_t k = 0; k < steps.size(); ++k)
  {
    try
    {
      hmcl::localize::validate_step({steps[k].acts, steps[k].sf}, "live", k);
    }
    catch (const std::exception& e)
    {
      hmcl::fuzz::fail(std::string("the segmenter made an invalid step: ") + e.what());
    }
  }
  return 0;
}
