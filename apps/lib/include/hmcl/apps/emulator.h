// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <hmcl/eval/trajectory.h>
#include <hmcl/hwdrivers/FaultInjector.h>
#include <hmcl/hwdrivers/StateStreamGenerator.h>
#include <hmcl/hwdrivers/UdpSocket.h>

#include <string>
#include <vector>

namespace hmcl::common
{
class ProgressLine;
}

namespace hmcl::apps
{
/** A simulated run's steps (foot contacts, ground-truth and odometry poses, increment
 *  covariances) as robot-emulator streams them; throws naming the rawlog and step when one
 *  lacks what a simulated run has. */
std::vector<hmcl::hwdrivers::TEmulatedStep> emulated_steps(const std::string& rawlog);

/** How robot-emulator sends a stream: pace, faults, a sender restart, a stall. */
struct TEmulatorPlan
{
  double rate_factor = 1;  ///< K times faster than real time
  hmcl::hwdrivers::TFaultOptions faults;
  int restart_at = -1;  ///< step at which the sender restarts (new stream id, sequence 0)
  std::size_t stall_step = 0;
  double stall_s = 0;  ///< > 0: stop sending at stall_step for this long [s of wall time]
  uint32_t stream_seed = 1;
};

/** What was sent: the injected faults, and the MOCAP and odometry poses. */
struct TEmulatorReport
{
  hmcl::hwdrivers::TFaultCounters faults;
  std::size_t messages = 0, restarts = 0, stalls = 0, send_errors = 0;
  hmcl::eval::Trajectory ground_truth, odometry;
};

/** Sends every message of `gen` to `to` on its schedule (robot time / rate_factor). */
TEmulatorReport emulate_stream(hmcl::hwdrivers::StateStreamGenerator& gen,
                               const hmcl::hwdrivers::Endpoint& to, const TEmulatorPlan& plan,
                               hmcl::common::ProgressLine* progress = nullptr);

}  // namespace hmcl::apps
