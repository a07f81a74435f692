// SPDX-License-Identifier: BSD-3-Clause
// Target: one UDP datagram of the live protocol through protocol::decode (libs/hwdrivers
// protocol.cpp), as received and again with its CRC made right (so mutated contents reach
// the value checks); a decoded message must encode and decode to itself, and its
// description line must parse back (parseDescription also gets the raw input as text).
#include <hmcl/hwdrivers/protocol.h>

#include <cstring>
#include <stdexcept>

#include "fuzz_common.h"
#include "protocol_seeds.h"

namespace
{
namespace p = hmcl::hwdrivers::protocol;

void check(const uint8_t* data, std::size_t n)
{
  p::Message m;
  std::string why;
  const auto err = p::decode(data, n, m, &why);
  if (err != p::DecodeError::None)
  {
    if (why.empty()) hmcl::fuzz::fail(std::string("no detail for ") + p::errorName(err));
    return;
  }
  const std::string d = p::describe(m);
  const auto bytes = p::encode(m);
  p::Message back;
  if (p::decode(bytes.data(), bytes.size(), back) != p::DecodeError::None || p::describe(back) != d)
    hmcl::fuzz::fail("encode / decode round trip differs: " + d);
  if (p::describe(p::parseDescription(d)) != d)
    hmcl::fuzz::fail("description does not parse back: " + d);
}
}  // namespace

std::vector<hmcl::fuzz::Seed> hmcl::fuzz::seeds()
{
  std::vector<Seed> s;
  const auto walk = walkMessages(10, 0x5eed, 41);
  const auto add = [&](const std::string& name, const p::Message& m)
  {
    const auto b = p::encode(m);
    s.emplace_back(name, std::string(b.begin(), b.end()));
  };
  add("state", walk.front());
  add("state_no_cov", walk[3]);
  add("mocap", walk.back());
  p::PoseMsg pose;
  pose.step = 7, pose.flags = 3, pose.touchdown_stamp_ns = 123456789;
  pose.pose.x = 1.5, pose.cov[0] = 0.01, pose.std_xy = 0.1f, pose.ess = 0.5f;
  add("pose", {{p::MsgType::Pose, 9, 100, 123456790}, pose});
  s.emplace_back("description", p::describe(walk.back()));
  return s;
}

int hmcl::fuzz::testOneInput(const uint8_t* data, std::size_t size)
{
  check(data, size);
  if (size >= p::kHeaderSize)
  {
    std::vector<uint8_t> fixed(data, data + size);
    uint32_t crc = p::crc32(fixed.data(), 28);
    crc = p::crc32(fixed.data() + p::kHeaderSize, size - p::kHeaderSize, crc);
    for (int i = 0; i < 4; ++i) fixed[28 + i] = uint8_t(crc >> (8 * i));
    check(fixed.data(), fixed.size());
  }
  try
  {
    p::parseDescription(std::string(reinterpret_cast<const char*>(data), size));
  }
  catch (const std::runtime_error& e)
  {
    hmcl::fuzz::expectNamed(e, "");
  }
  return 0;
}
