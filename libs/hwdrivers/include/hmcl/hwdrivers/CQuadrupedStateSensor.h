// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/hwdrivers/StreamMonitor.h>
#include <hmcl/hwdrivers/TouchdownSegmenter.h>
#include <hmcl/hwdrivers/UdpSocket.h>
#include <mrpt/hwdrivers/CGenericSensor.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <iosfwd>
#include <memory>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

namespace hmcl::hwdrivers
{
/** The robot's state stream (doc/protocol.md) as an MRPT sensor: a thread of its own
 *  receives UDP datagrams into a bounded queue (a slow consumer never stalls reception; an
 *  overflow is counted); the consumer decodes them, counts malformed, duplicated,
 *  reordered and lost datagrams and sender restarts, and cuts the STATE stream into steps
 *  (TouchdownSegmenter), one per touchdown, in the rawlog schema (doc/rawlog.md).
 *
 *  In MRPT's rawlog-grabber (`-p libhmcl_obs.so,libhmcl_hwdrivers.so`) doProcess() emits
 *  each step's CActionRobotMovement3D followed by its observations; in our programs
 *  poll() returns the steps themselves.
 *
 *  Ini section (besides MRPT's driver, process_rate, sensorLabel, max_queue_len,
 *  grab_decimation):
 *    listen = HOST:PORT        where the robot sends to (required)
 *    queue_size = 16384        datagrams held between the receiver thread and the consumer
 *                              (16 .. 2^20, 440 bytes each)
 *    and every key of TSegmenterOptions. */
class CQuadrupedStateSensor : public mrpt::hwdrivers::CGenericSensor
{
  DEFINE_GENERIC_SENSOR(CQuadrupedStateSensor)

 public:
  CQuadrupedStateSensor();
  ~CQuadrupedStateSensor() override;

  /** Reads the segmentation keys (TSegmenterOptions) and `queue_size` of a section, checking
   *  that it holds no other key than those and `otherKeys`; throws naming file, section, key. */
  static void loadInputOptions(const mrpt::config::CConfigFileBase& c, const std::string& section,
                               const std::set<std::string>& otherKeys, TSegmenterOptions& seg,
                               std::size_t& queueSize);
  /** Sets up without an ini file (our programs). */
  void configure(const Endpoint& listen, const TSegmenterOptions& seg,
                 std::size_t queueSize = 16384, const std::string& label = "feet");
  /** Binds the socket and starts the receiver thread. */
  void initialize() override;
  void doProcess() override;

  /** Waits up to `timeoutMs` for datagrams when none is queued, then processes every
   *  queued datagram; returns the steps they completed. */
  std::vector<TLiveStep> poll(int timeoutMs);
  /** Stops the receiver thread (also done by the destructor). */
  void stop();

  uint16_t localPort() const { return m_port; }
  const TStreamCounters& streamCounters() const { return m_monitor.counters(); }
  const TSegmenterCounters& segmenterCounters() const { return m_seg->counters(); }
  /** Touchdown signals that have ended and wait for their step (see TouchdownSegmenter). */
  const std::deque<TouchdownSegmenter::TCompletedSignal>& pending() const
  {
    return m_seg->pending();
  }
  /** Whether a datagram has arrived, and the seconds since the last one did. */
  bool receivedAny() const { return m_lastArrivalNs.load() != 0; }
  double secondsSinceLastDatagram() const;
  /** Counters as a JSON object (live_stats.json's "stream" and "segmentation"). */
  void writeJson(std::ostream& o, const std::string& indent) const;
  const TSegmenterOptions& segmenterOptions() const { return m_segOpts; }

 protected:
  void loadConfig_sensorSpecific(const mrpt::config::CConfigFileBase& c,
                                 const std::string& section) override;

 private:
  struct Raw
  {
    std::array<uint8_t, protocol::kMaxDatagram + 4> buf;  ///< longer datagrams: oversized
    uint32_t n = 0;
    std::chrono::steady_clock::time_point arrival;
  };
  void receiverLoop();
  void handle(const Raw& r, std::vector<TLiveStep>& out);

  Endpoint m_listen;
  TSegmenterOptions m_segOpts;
  std::size_t m_queueSize = 16384;
  std::string m_label = "feet";
  uint16_t m_port = 0;

  UdpSocket m_sock;
  std::thread m_thread;
  std::atomic<bool> m_stop{false};
  std::mutex m_mtx;
  std::condition_variable m_cv;
  std::vector<Raw> m_ring;
  std::size_t m_head = 0, m_count = 0;
  std::atomic<std::size_t> m_overflows{0};
  std::atomic<int64_t> m_lastArrivalNs{0};  ///< steady clock [ns]; 0: none yet
  double m_longestGap = 0;
  std::chrono::steady_clock::time_point m_prevArrival{};

  StreamMonitor m_monitor;
  std::unique_ptr<TouchdownSegmenter> m_seg;
  std::vector<Raw> m_batch;
};
}  // namespace hmcl::hwdrivers
