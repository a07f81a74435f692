// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/hwdrivers/protocol.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/obs/increment_cov.h>
#include <mrpt/config/CConfigFileBase.h>
#include <mrpt/math/CMatrixFixed.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose3D.h>

#include <array>
#include <chrono>
#include <deque>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace hmcl::hwdrivers
{
/** How the robot's state stream is cut into steps (one per touchdown). Times are on the
 *  robot's clock (the STATE stamps), so the result does not depend on network timing. */
struct TSegmenterOptions
{
  double debounce_s = 0.010;      ///< a contact change counts once it has held this long [s]
  double settle_s = 0.030;        ///< the foothold is read this long after contact onset [s]
  double max_signal_s = 1.5;      ///< touchdown F/T signal: onset to lift-off, at most this [s]
  double min_signal_s = 0.025;    ///< shorter signals (a foot that bounced) are dropped [s]
  double force_on = 30;           ///< [N] contact from force (contact state unknown): on above
  double force_off = 15;          ///< [N] ... and off below (hysteresis)
  double mocap_max_age_s = 0.05;  ///< a MOCAP pose this close to a step is its ground truth
  /** Covariance of an increment when the robot reports none: keys cov_std_xy,
   *  cov_std_xy_per_m, cov_std_z, cov_std_z_per_m, cov_std_yaw_deg, cov_std_rollpitch_deg. */
  hmcl::obs::TIncrementCovModel cov_model;
  double cov_floor = 1e-12;  ///< smallest eigenvalue of an increment's covariance [m^2, rad^2]
  /** A jump of the robot's clock this far ahead breaks the timeline: the step after it has
   *  no increment (the model's covariance) and pending signals are dropped [s]. */
  double max_gap_s = 10;

  /** Keys this struct reads (for a strict check of a whole sensor section). */
  static const std::vector<std::string>& keys();
  /** Reads the keys above from `section`; throws naming file, section and key. */
  void loadFromConfigFile(const mrpt::config::CConfigFileBase& c, const std::string& section);
  void dumpToTextStream(std::ostream& o) const;
};

/** One step, as the rawlog schema has it (doc/rawlog.md). */
struct TLiveStep
{
  mrpt::obs::CActionCollection::Ptr acts;
  mrpt::obs::CSensoryFrame::Ptr sf;
  int64_t stamp_ns = 0;  ///< robot time of the step (the foothold reading)
  int touchdown_foot = -1;
  /** Arrival (local steady clock) of the datagram that completed the step. */
  std::chrono::steady_clock::time_point completed_at{};
};

struct TSegmenterCounters
{
  std::size_t states = 0, mocaps = 0, steps = 0;
  std::size_t touchdowns = 0;      ///< confirmed contact onsets
  std::size_t flickers = 0;        ///< contact changes shorter than debounce_s, ignored
  std::size_t unsettled = 0;       ///< touchdowns lifted before settle_s: no step
  std::size_t signals = 0;         ///< touchdown signals attached to steps
  std::size_t signals_capped = 0;  ///< ... of which ended at max_signal_s, not at lift-off
  std::size_t signals_short = 0;   ///< dropped: shorter than min_signal_s
  std::size_t late_samples = 0;    ///< F/T samples of reordered STATEs put back in place
  std::size_t filled_samples = 0;  ///< F/T samples of lost STATEs interpolated
  std::size_t stale_states = 0;    ///< STATEs not newer than the last one, not reordered
  std::size_t cov_model = 0;       ///< steps whose covariance came from the model
  std::size_t cov_repaired = 0;    ///< increment covariances made positive semi-definite
  std::size_t steps_with_ground_truth = 0;
  std::size_t timeline_resets = 0;  ///< the robot's clock jumped ahead or went back
  /** Completed signals lost to a timeline reset, or whose foothold is out of a float's range
   *  in the step's base frame (odometry far out). */
  std::size_t signals_dropped = 0;
  /** Increments whose mean or covariance came out non-finite or with a negative variance
   *  (odometry poses or covariances far out of range): given the model's covariance, and no
   *  motion if the mean itself is not finite. */
  std::size_t invalid_increments = 0;
};

/** Turns the robot's STATE stream into steps: per foot, contact onset with debouncing
 *  (from the contact state, or from the normal force with hysteresis when the robot sends
 *  'unknown'), the foothold read after a settle time, the touchdown F/T signal recorded
 *  from onset to lift-off (capped). One step per settled touchdown, plus a first step when
 *  the stream starts: the odometry increment since the previous step with its covariance,
 *  every foot's contact, the odometry pose and, when a MOCAP pose is near, the ground truth.
 *  A signal that completes later (lift-off) rides on the next step, its contact carried
 *  into that step's base frame by the odometry. Not thread-safe: one caller. */
class TouchdownSegmenter
{
 public:
  explicit TouchdownSegmenter(const TSegmenterOptions& o, std::string sensorLabel = "feet");

  /** A STATE in stream order; appends the steps it completes to `out`. */
  void addState(int64_t stamp_ns, const protocol::StateMsg& s, std::vector<TLiveStep>& out,
                std::chrono::steady_clock::time_point arrival = std::chrono::steady_clock::now());
  /** A STATE that arrived after a newer one: its F/T samples go into the signals still
   *  being recorded, in time order; the rest of it is superseded. */
  void addLateState(int64_t stamp_ns, const protocol::StateMsg& s);
  /** A ground-truth pose (in stream order: it replaces the one before). */
  void addMocap(int64_t stamp_ns, const protocol::MocapMsg& m);

  const TSegmenterCounters& counters() const { return m_count; }
  /** A touchdown signal that ended (lift-off or the cap) and waits for a step to ride on. */
  struct TCompletedSignal
  {
    int foot;
    int64_t onset;  ///< [ns], robot clock
    std::vector<hmcl::obs::TFTSample> samples;
    mrpt::math::TPoint3D footholdOdo;  ///< foothold in the odometry frame, at settle time
  };
  /** Completed signals waiting for a step to ride on, oldest first. */
  const std::deque<TCompletedSignal>& pending() const { return m_completed; }
  std::size_t pendingSignals() const { return m_completed.size(); }
  /** The time stamp a step's observations carry for a robot time [ns]. */
  static mrpt::Clock::time_point clockOf(int64_t stamp_ns);

 private:
  enum class Phase
  {
    Air,
    Onset,       ///< raw contact, not yet held for debounce_s
    Stance,      ///< confirmed contact
    LiftPending  ///< raw no-contact during stance, not yet held for debounce_s
  };
  struct Sample
  {
    int64_t t;
    hmcl::obs::TFTSample ft;
  };
  struct Foot
  {
    Phase phase = Phase::Air;
    bool raw = false;    ///< contact from the last sample (hysteresis state)
    bool probe = false;  ///< the contact is a probe
    bool settled = false;
    bool recording = false;
    int64_t changeSince = 0, onset = 0;
    std::vector<Sample> signal;
    mrpt::math::TPoint3D footholdOdo;  ///< foothold in the odometry frame, at settle time
  };

  /** Contact from a sample: its contact state, or its force with hysteresis from `before`. */
  bool rawContact(const protocol::FootSample& fs, bool before) const;
  void updateFoot(std::size_t f, int64_t t, const protocol::StateMsg& s,
                  const mrpt::poses::CPose3D& odo, std::vector<int>& settledNow);
  /** Ends a foot's signal at `end`; true if it was queued for a step. */
  bool finishSignal(Foot& foot, std::size_t f, int64_t end);
  void resetTimeline();
  void resample(const std::vector<Sample>& sig, int64_t end,
                std::vector<hmcl::obs::TFTSample>& out);
  TLiveStep makeStep(int64_t t, const protocol::StateMsg& s, const mrpt::poses::CPose3D& odo,
                     int landing, std::chrono::steady_clock::time_point arrival);
  float rateHz() const;

  TSegmenterOptions m_o;
  std::string m_label;
  std::array<Foot, 4> m_feet;
  std::deque<TCompletedSignal> m_completed;
  TSegmenterCounters m_count;
  bool m_started = false, m_firstEmitted = false, m_zeroNext = false;
  static constexpr int kStaleToReset = 40;  ///< STATEs in a row older than the last one
  int m_staleRun = 0;
  int64_t m_firstStamp = 0, m_lastStamp = 0;
  mrpt::poses::CPose3D m_prevOdo;
  std::optional<mrpt::math::CMatrixDouble66> m_prevCov;
  std::deque<int64_t> m_dts;  ///< recent STATE intervals, for the signal's sample rate
  bool m_haveMocap = false;
  int64_t m_mocapStamp = 0;
  mrpt::poses::CPose3D m_mocap;
};

}  // namespace hmcl::hwdrivers
