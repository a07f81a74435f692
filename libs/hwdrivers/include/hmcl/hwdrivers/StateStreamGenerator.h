// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/hwdrivers/protocol.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <mrpt/math/CMatrixFixed.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/random/RandomGenerators.h>

#include <array>
#include <cstdint>
#include <vector>

namespace hmcl::hwdrivers
{
/** One four-point-support instant of a simulated run, as the simulator's rawlog holds it. */
struct TEmulatedStep
{
  double t = 0;                     ///< [s]
  mrpt::poses::CPose3D truth;       ///< ground-truth base pose
  mrpt::poses::CPose3D odometry;    ///< the odometry's absolute pose
  mrpt::math::CMatrixDouble66 cov;  ///< covariance of the increment from the step before (MRPT)
  hmcl::obs::CObservationFootContacts feet;
};

struct TStreamOptions
{
  double rate_hz = 400;         ///< STATE rate
  double mocap_hz = 100;        ///< MOCAP rate (0: none)
  double stand_before_s = 0.3;  ///< standing still before the first step
  double stand_after_s = 0.5;   ///< ... and after the last
  /** Each touchdown is followed by this share of the step's interval standing still, at
   *  most `max_hold_s` (the robot shifts its weight; the localizer reads the foothold). */
  double hold_share = 0.45, max_hold_s = 0.15;
  double swing_height =
      0.08;  ///< apex of the swinging foot above the line lift-off to touchdown [m]
  double force_ramp_s = 0.02;  ///< normal force ramp at touchdown and lift-off [s]
  bool contact_state = true;   ///< send contact states; false: 'unknown' (force only)
  bool covariance = true;      ///< send the odometry's covariance
  double ft_noise = 0.2;       ///< F/T noise outside the recorded signals [N, N m]
  uint32_t seed = 1;
};

/** The continuous state stream of a robot that walked `steps` (the simulator's robot, as a
 *  live robot would send it, doc/live.md): STATE at rate_hz (base motion between steps,
 *  the swinging foot's arc, contact states, normal forces, each foot's F/T from its
 *  touchdown signal during stance), MOCAP at mocap_hz from the ground truth, and the
 *  odometry's covariance propagated as a right perturbation, S_k = Ad(D^-1) S_{k-1}
 *  Ad(D^-1)^T + Q_k, so the increments and their covariances come back exact at the steps.
 *  Messages come out in time order, MOCAP before the STATE of the same instant; headers
 *  carry the type and stamp only (the sender numbers them). */
class StateStreamGenerator
{
 public:
  StateStreamGenerator(std::vector<TEmulatedStep> steps, const TStreamOptions& o);

  /** The next message; false at the end. `step` is the index of the step whose interval
   *  the message lies in (0 before the first touchdown). */
  bool next(protocol::Message& m, std::size_t& step);
  /** Robot time of the last message returned [s]. */
  double time() const { return m_t; }
  double startTime() const { return m_t0; }
  double endTime() const { return m_tEnd; }
  std::size_t numSteps() const { return m_steps.size(); }

 private:
  void stateAt(double t, std::size_t k, protocol::StateMsg& s);
  mrpt::poses::CPose3D truthAt(double t, std::size_t k) const;
  /** How far the base has gone from step k-1 to step k at time t (0 holding still, 1 there). */
  double progress(double t, std::size_t k) const;

  std::vector<TEmulatedStep> m_steps;
  TStreamOptions m_o;
  double timeOf(uint64_t n) const { return m_t0 + double(n) / m_o.rate_hz; }
  std::vector<uint64_t> m_nq;  ///< step touchdowns: sample indices on the STATE grid
  std::vector<double> m_tq;    ///< ... and their times, timeOf(m_nq[k])
  std::vector<mrpt::math::CMatrixDouble66> m_sigma;  ///< reported odometry covariance at steps
  std::vector<mrpt::math::CMatrixDouble66> m_Q;      ///< tangent covariance of step k's increment
  /** Per step with a touchdown signal: the settled load after it (mean of its last samples). */
  std::vector<hmcl::obs::TFTSample> m_settled;
  std::vector<double> m_holdEnd;                    ///< end of the standing hold after each step
  std::vector<std::array<int, 4>> m_lastTouchdown;  ///< per step: each foot's last landing step
  bool m_hasFt = false;
  double m_t0 = 0, m_tEnd = 0, m_t = 0;
  uint64_t m_n = 0, m_nMocap = 0, m_nEnd = 0;
  double m_nextMocap = 0;
  bool m_mocapPending = false;
  std::size_t m_k = 0;
  mrpt::random::CRandomGenerator m_rng;
};
}  // namespace hmcl::hwdrivers
