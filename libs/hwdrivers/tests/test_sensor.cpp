// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <hmcl/hwdrivers/CQuadrupedStateSensor.h>
#include <hmcl/hwdrivers/FaultInjector.h>
#include <hmcl/hwdrivers/odometry_cov.h>
#include <mrpt/config/CConfigFileMemory.h>

#include <chrono>
#include <thread>

namespace H = hmcl::hwdrivers;
namespace P = hmcl::hwdrivers::protocol;

namespace
{
P::Message state(uint32_t stream, uint32_t seq, double t)
{
  P::Message m;
  m.header.type = P::MsgType::State;
  m.header.stream_id = stream;
  m.header.seq = seq;
  m.header.stamp_ns = int64_t(t * 1e9);
  P::StateMsg s;
  s.pose = H::toPose7(mrpt::poses::CPose3D(0.1 * t, 0, 0.45, 0, 0, 0));
  for (auto& f : s.feet) f.contact = P::Contact::Standing, f.normal_force = 70;
  m.body = s;
  return m;
}

void sendPaced(H::UdpSocket& sock, const H::Endpoint& to, const std::vector<uint8_t>& d)
{
  sock.sendTo(to, d.data(), d.size());
  std::this_thread::sleep_for(std::chrono::microseconds(40));
}
}  // namespace

TEST(Sensor, CountsEveryInjectedFaultExactly)
{
  H::CQuadrupedStateSensor sensor;
  sensor.configure(H::Endpoint::parse("127.0.0.1:0", "test"), H::TSegmenterOptions{});
  sensor.initialize();
  const H::Endpoint to{"127.0.0.1", sensor.localPort()};
  auto sock = H::UdpSocket::sender();
  H::TFaultOptions fo;
  fo.loss = 0.05;
  fo.reorder = 0.02;
  fo.duplicate = 0.01;
  fo.garbage = 0.01;
  fo.truncate = 0.01;
  fo.seed = 4;
  H::FaultInjector faults(fo, [&](const std::vector<uint8_t>& d) { sendPaced(sock, to, d); });
  uint32_t seq = 0, stream = 77;
  for (int n = 0; n < 4000; ++n)
  {
    if (n == 2000)
    {
      faults.flush();
      stream = 78, seq = 0;  // the sender restarts
    }
    faults.push(P::encode(state(stream, seq++, n / 400.0)));
  }
  faults.flush();
  // one last datagram untouched, so a trailing loss is a gap the receiver can see
  const auto last = P::encode(state(stream, seq++, 4000 / 400.0));
  sendPaced(sock, to, last);
  std::size_t steps = 0;
  for (int i = 0; i < 50 && sensor.streamCounters().datagrams < faults.counters().sent + 1; ++i)
    steps += sensor.poll(20).size();
  const auto& c = sensor.streamCounters();
  const auto& f = faults.counters();
  EXPECT_GT(f.dropped, 100u);
  EXPECT_GT(f.garbage, 10u);
  EXPECT_GT(f.truncated, 10u);
  EXPECT_GT(f.duplicated, 10u);
  EXPECT_GT(f.reordered, 20u);
  EXPECT_EQ(c.datagrams, f.sent + 1);
  EXPECT_EQ(c.malformed[std::size_t(P::DecodeError::BadMagic)], f.garbage);
  EXPECT_EQ(c.malformed[std::size_t(P::DecodeError::Truncated)], f.truncated);
  EXPECT_EQ(c.malformedTotal(), f.garbage + f.truncated);
  EXPECT_EQ(c.duplicated, f.duplicated);
  EXPECT_EQ(c.reordered, f.reordered);
  EXPECT_EQ(c.lost(), f.dropped + f.truncated);
  EXPECT_EQ(c.restarts, 1u);
  EXPECT_EQ(c.queue_overflows, 0u);
  EXPECT_EQ(c.accepted, f.messages + 1 - f.dropped - f.truncated);
  EXPECT_GE(steps, 1u);  // the first step (all feet standing)
  sensor.stop();
}

TEST(Sensor, AFullQueueDropsAndCountsButNeverBlocksReception)
{
  H::CQuadrupedStateSensor sensor;
  sensor.configure(H::Endpoint::parse("127.0.0.1:0", "test"), H::TSegmenterOptions{}, 16);
  sensor.initialize();
  const H::Endpoint to{"127.0.0.1", sensor.localPort()};
  auto sock = H::UdpSocket::sender();
  for (uint32_t n = 0; n < 200; ++n) sendPaced(sock, to, P::encode(state(1, n, n / 400.0)));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  sensor.poll(0);
  const auto& c = sensor.streamCounters();
  EXPECT_EQ(c.datagrams, 16u);
  EXPECT_EQ(c.queue_overflows, 184u);
  EXPECT_EQ(c.lost(), 0u);  // the newest 184 never reached the monitor: not gaps
}

TEST(Sensor, ReadsItsIniSectionStrictly)
{
  mrpt::config::CConfigFileMemory ini;
  ini.write("robot", "driver", "CQuadrupedStateSensor");
  ini.write("robot", "process_rate", "200");
  ini.write("robot", "listen", "127.0.0.1:0");
  ini.write("robot", "settle_s", "0.05");
  H::CQuadrupedStateSensor s;
  EXPECT_NO_THROW(s.loadConfig(ini, "robot"));
  EXPECT_DOUBLE_EQ(s.segmenterOptions().settle_s, 0.05);
  ini.write("robot", "setle_s", "0.05");
  EXPECT_THROW(s.loadConfig(ini, "robot"), std::exception);
  mrpt::config::CConfigFileMemory bad;
  bad.write("robot", "process_rate", "200");
  bad.write("robot", "listen", "127.0.0.1:99999");
  EXPECT_THROW(s.loadConfig(bad, "robot"), std::exception);
  // MRPT's factory knows the driver by its class name once the library is loaded
  auto made = mrpt::hwdrivers::CGenericSensor::createSensorPtr("CQuadrupedStateSensor");
  EXPECT_TRUE(made != nullptr);
}

TEST(StreamMonitor, SequencesStartAnywhereAndWrapAround)
{
  H::StreamMonitor mon;
  P::Message m;
  // a stream joined late, near the top of the sequence space, running across 2^32
  uint32_t seq = 0xFFFFFF00u;
  for (int n = 0; n < 600; ++n, ++seq)
  {
    if (n == 100 || n == 400) continue;  // two lost, one of them after the wrap
    const auto d = P::encode(state(9, seq, n / 400.0));
    EXPECT_EQ(mon.process(d.data(), d.size(), d.size(), m), H::StreamMonitor::Verdict::InOrder);
  }
  EXPECT_EQ(mon.counters().lost(), 2u);
  // the one lost before the wrap arrives late: no longer lost; again: a duplicate
  const auto late = P::encode(state(9, 0xFFFFFF00u + 100, 100 / 400.0));
  EXPECT_EQ(mon.process(late.data(), late.size(), late.size(), m), H::StreamMonitor::Verdict::Late);
  EXPECT_EQ(mon.process(late.data(), late.size(), late.size(), m),
            H::StreamMonitor::Verdict::Duplicate);
  EXPECT_EQ(mon.counters().lost(), 1u);
  EXPECT_EQ(mon.counters().reordered, 1u);
  EXPECT_EQ(mon.counters().duplicated, 1u);
  EXPECT_EQ(mon.counters().restarts, 0u);
  // a restart, then a straggler of the old stream: late, not a new restart
  const auto r = P::encode(state(10, 0, 2.0));
  EXPECT_EQ(mon.process(r.data(), r.size(), r.size(), m), H::StreamMonitor::Verdict::InOrder);
  EXPECT_TRUE(mon.newStream());
  const auto old = P::encode(state(9, 0xFFFFFF00u + 400, 1.0));
  EXPECT_EQ(mon.process(old.data(), old.size(), old.size(), m), H::StreamMonitor::Verdict::Late);
  EXPECT_EQ(mon.counters().restarts, 1u);
  EXPECT_EQ(mon.counters().lost(), 0u);
}
