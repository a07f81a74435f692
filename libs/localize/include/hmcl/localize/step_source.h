// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/hwdrivers/CQuadrupedStateSensor.h>
#include <hmcl/localize/rawlog_source.h>
#include <hmcl/pf/CHapticLocalizer.h>
#include <mrpt/poses/CPose3DPDFGaussian.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <deque>
#include <fstream>
#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace hmcl::localize
{
/** Where the localizer's steps come from: a rawlog file or the live robot. The step loop
 *  (LocalizeRun) is the same for both. */
class IStepSource
{
 public:
  virtual ~IStepSource() = default;
  /** The next step (blocking until one is there); false at the end. */
  virtual bool next(RawlogStep& s) = 0;
  /** Steps in all, when known (0: open-ended). */
  virtual std::size_t total() const { return 0; }
  /** Called once the filter has run step `k` (a live source replies and records it). */
  virtual void stepDone(const RawlogStep& /*s*/, std::size_t /*k*/,
                        const hmcl::pf::TStepResult& /*r*/)
  {
  }
  /** Extra text for the progress line. */
  virtual std::string status() const { return {}; }
  /** Work to do while waiting for a step: called with each touchdown signal that has ended
   *  and waits for its step (foot, onset stamp of its observations, samples); a live source
   *  calls it between datagrams, a rawlog source never. */
  using SignalWork =
      std::function<void(int, mrpt::Clock::time_point, const std::vector<hmcl::obs::TFTSample>&)>;
  void setSignalWork(SignalWork w) { m_signalWork = std::move(w); }
  /** Called about once a second while next() waits (a live source: for the progress line). */
  void setWaiting(std::function<void()> w) { m_waiting = std::move(w); }

 protected:
  SignalWork m_signalWork;
  std::function<void()> m_waiting;
};

/** Every step of a rawlog, read and validated before the first is handed out (a corrupt
 *  file fails before any output). */
class RawlogStepSource : public IStepSource
{
 public:
  explicit RawlogStepSource(const std::string& file, std::ostream& log);
  bool next(RawlogStep& s) override;
  std::size_t total() const override { return m_steps.size(); }

 private:
  std::vector<RawlogStep> m_steps;
  std::size_t m_next = 0;
};

struct TLiveOptions
{
  hmcl::hwdrivers::Endpoint listen;
  std::optional<hmcl::hwdrivers::Endpoint> reply_to;  ///< where POSE goes
  double idle_exit_s = 0;  ///< end after this long without a datagram (0: never)
  double stall_s = 0.5;    ///< a gap this long shows as a stall in the progress line
  hmcl::hwdrivers::TSegmenterOptions segmentation;  ///< [LiveInput]
  std::size_t queue_size = 16384;
  std::string out_dir;
};

/** Steps from the robot's stream (CQuadrupedStateSensor). For every step the filter has
 *  run it sends POSE at once and appends the step, as it went into the filter, to
 *  OUT/received.rawlog (flushed): replaying that file reproduces the run. OUT/latency.csv
 *  holds each step's latency, OUT/live_stats.json the counters. Ends on
 *  SIGINT/SIGTERM (after the current step) or after idle_exit_s without data. */
class LiveStepSource : public IStepSource
{
 public:
  LiveStepSource(const TLiveOptions& o, std::ostream& log);
  ~LiveStepSource() override;
  bool next(RawlogStep& s) override;
  void stepDone(const RawlogStep& s, std::size_t k, const hmcl::pf::TStepResult& r) override;
  std::string status() const override;
  /** Stops reception, closes received.rawlog, writes OUT/live_stats.json and prints the
   *  counters. */
  void finish(std::ostream& log);
  /** Steps answered, and the latency [ms] from the datagram that completed each step to
   *  its POSE datagram. */
  const std::vector<double>& latenciesMs() const { return m_latMs; }

  /** Set by SIGINT / SIGTERM while a live source exists. */
  static std::atomic<bool>& stopRequested();

 private:
  TLiveOptions m_o;
  std::unique_ptr<hmcl::hwdrivers::CQuadrupedStateSensor> m_sensor;
  std::deque<hmcl::hwdrivers::TLiveStep> m_queue;
  std::chrono::steady_clock::time_point m_completed{};
  int64_t m_stamp = 0;        ///< robot time of the step being run [ns]
  std::vector<char> m_bytes;  ///< its serialized actions and frame
  std::optional<mrpt::poses::CPose3DPDFGaussian> m_carry;  ///< motion of skipped steps
  struct sigaction m_oldInt
  {
  }, m_oldTerm{};
  bool m_handlers = false;
  hmcl::hwdrivers::UdpSocket m_reply;
  uint32_t m_replyStream = 0, m_replySeq = 0;
  std::ofstream m_received, m_latencyCsv;
  std::string m_receivedFile;
  std::vector<double> m_latMs;
  std::size_t m_invalid = 0, m_answered = 0;
  std::string m_end;
  bool m_finished = false;
  std::chrono::steady_clock::time_point m_start;
};

/** The p-quantile (0 < p <= 1) of `v`: the smallest value with at least p of them at or
 *  below it (0 for none). */
double percentile(std::vector<double> v, double p);

}  // namespace hmcl::localize
