// SPDX-License-Identifier: BSD-3-Clause
#include "protocol_seeds.h"

#include <cmath>

namespace hmcl::fuzz
{
std::vector<hmcl::hwdrivers::protocol::Message> walkMessages(std::size_t n, uint32_t streamId,
                                                             uint32_t seq0)
{
  namespace p = hmcl::hwdrivers::protocol;
  std::vector<p::Message> out;
  uint32_t seq = seq0;
  for (std::size_t k = 0; k < n; ++k)
  {
    const int64_t t = int64_t(1'000'000'000) + int64_t(k) * 10'000'000;  // 100 Hz
    p::StateMsg s;
    s.pose.x = 0.004 * double(k);
    s.pose.z = 0.5;
    const double yaw = 0.001 * double(k);
    s.pose.qw = std::cos(yaw / 2), s.pose.qz = std::sin(yaw / 2);
    s.has_cov = k % 7 != 3;
    for (std::size_t i = 0, r = 0; r < 6; ++r)
      for (std::size_t c = r; c < 6; ++c, ++i) s.cov[i] = r == c ? 1e-6 * double(k + 1) : 1e-9;
    for (std::size_t f = 0; f < 4; ++f)
    {
      auto& fs = s.feet[f];
      fs.position = {f < 2 ? 0.35f : -0.35f, f % 2 ? -0.22f : 0.22f, -0.5f};
      const bool swing = f == 0 && k >= 5 && k < 12;  // LF in the air, down again at k = 12
      fs.contact = f == 3 && k > 20 ? p::Contact::Unknown
                                    : (swing ? p::Contact::None : p::Contact::Standing);
      fs.normal_force = swing ? 0.f : 75.f;
      fs.ft_valid = f == 0;
      fs.ft = {1.f, -2.f, fs.normal_force, 0.01f, 0.02f, float(k) * 1e-3f};
    }
    out.push_back({{p::MsgType::State, streamId, seq++, t}, s});
    if (k % 10 == 9)
    {
      p::MocapMsg m;
      m.pose = s.pose;
      m.pose.y = 0.01;
      out.push_back({{p::MsgType::Mocap, streamId, seq++, t + 1000}, m});
    }
  }
  return out;
}
}  // namespace hmcl::fuzz
