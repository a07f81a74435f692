// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/apps/apps.h>
#include <hmcl/apps/emulator.h>
#include <hmcl/apps/run_program.h>
#include <hmcl/common/ini.h>
#include <hmcl/common/progress.h>
#include <hmcl/eval/trajectory.h>
#include <hmcl/hwdrivers/FaultInjector.h>
#include <hmcl/hwdrivers/StateStreamGenerator.h>
#include <hmcl/hwdrivers/UdpSocket.h>
#include <hmcl/hwdrivers/odometry_cov.h>
#include <hmcl/localize/rawlog_source.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <mrpt/3rdparty/tclap/CmdLine.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/system/filesystem.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <thread>

namespace hmcl::apps
{
namespace
{
std::pair<std::size_t, double> parseStall(const std::string& s)
{
  const auto c = s.find(',');
  const auto step = hmcl::common::parseInteger(s.substr(0, c), 0, 1ll << 40);
  const auto secs =
      c == std::string::npos ? std::nullopt : hmcl::common::parseNumber(s.substr(c + 1));
  if (!step || !secs || !(*secs >= 0 && *secs <= 3600))
    throw std::runtime_error("--stall-at: '" + s +
                             "' is not STEP,SECONDS (a step number, 0-3600 s)");
  return {std::size_t(*step), *secs};
}
}  // namespace

std::vector<hmcl::hwdrivers::TEmulatedStep> emulated_steps(const std::string& rawlog)
{
  std::vector<hmcl::hwdrivers::TEmulatedStep> out;
  const auto steps = hmcl::localize::read_rawlog(rawlog);
  for (std::size_t k = 0; k < steps.size(); ++k)
  {
    const auto& s = steps[k];
    hmcl::localize::validate_step(s, rawlog, k);
    hmcl::hwdrivers::TEmulatedStep e;
    auto fc = s.sf->getObservationByClass<hmcl::obs::CObservationFootContacts>();
    const auto gt = hmcl::localize::find_pose(*s.sf, "ground_truth");
    const auto od = hmcl::localize::find_pose(*s.sf, "odometry");
    if (!fc || !gt || !od)
      throw std::runtime_error("rawlog '" + rawlog + "', step " + std::to_string(k) +
                               ": the emulator needs foot contacts and the ground_truth and "
                               "odometry poses (a simulated run)");
    e.t = mrpt::Clock::toDouble(fc->timestamp);
    e.truth = gt->pose.mean;
    e.odometry = od->pose.mean;
    e.feet = *fc;
    e.cov.setZero();
    if (s.acts)
      if (auto a = s.acts->getActionByClass<mrpt::obs::CActionRobotMovement3D>())
        e.cov = a->poseChange.cov;
    out.push_back(std::move(e));
  }
  return out;
}

TEmulatorReport emulate_stream(hmcl::hwdrivers::StateStreamGenerator& gen,
                               const hmcl::hwdrivers::Endpoint& to, const TEmulatorPlan& plan,
                               hmcl::common::ProgressLine* progress)
{
  TEmulatorReport rep;
  auto sock = hmcl::hwdrivers::UdpSocket::sender();
  hmcl::hwdrivers::FaultInjector faults(
      plan.faults, [&](const std::vector<uint8_t>& d)
      { rep.send_errors += !sock.sendTo(to, d.data(), d.size()); });
  uint32_t stream = 0x5eed0000u ^ plan.stream_seed;
  uint32_t seq = 0;
  bool stalled = false;
  const auto wall0 = std::chrono::steady_clock::now();
  double pausedSecs = 0;
  hmcl::hwdrivers::protocol::Message m;
  std::size_t step = 0;
  while (gen.next(m, step))
  {
    if (plan.restart_at >= 0 && step >= std::size_t(plan.restart_at) && rep.restarts == 0)
    {
      faults.flush();
      ++rep.restarts;
      stream = stream * 2654435761u + 1u;  // a new stream id
      seq = 0;
    }
    if (plan.stall_s > 0 && !stalled && step >= plan.stall_step)
    {
      stalled = true;
      ++rep.stalls;
      faults.flush();
      std::this_thread::sleep_for(std::chrono::duration<double>(plan.stall_s));
      pausedSecs += plan.stall_s;
    }
    const double due = (gen.time() - gen.startTime()) / plan.rate_factor + pausedSecs;
    std::this_thread::sleep_until(wall0 + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                              std::chrono::duration<double>(due)));
    m.header.stream_id = stream;
    m.header.seq = seq++;
    faults.push(hmcl::hwdrivers::protocol::encode(m));
    ++rep.messages;
    if (const auto* mo = std::get_if<hmcl::hwdrivers::protocol::MocapMsg>(&m.body))
      rep.ground_truth.push_back({gen.time(), hmcl::hwdrivers::toPose(mo->pose)});
    else if (const auto* st = std::get_if<hmcl::hwdrivers::protocol::StateMsg>(&m.body))
      if (rep.odometry.size() < rep.ground_truth.size())
        rep.odometry.push_back({gen.time(), hmcl::hwdrivers::toPose(st->pose)});
    if (progress) progress->update(step);
  }
  faults.flush();
  rep.faults = faults.counters();
  return rep;
}

int robot_emulator_main(int argc, char** argv)
{
  return run_program(
      "robot-emulator",
      [&]() -> int
      {
        TCLAP::CmdLine cmd(
            "robot-emulator: the simulated robot as a live robot. Simulates a run (the same "
            "--config --trial --seed as haptic-simulate) and streams the robot's state "
            "(doc/protocol.md: STATE at the control rate, MOCAP from the ground truth) over "
            "UDP in real time or faster, with optional network faults",
            ' ', "0.1");
        TCLAP::ValueArg<std::string> cfg(
            "c", "config", "simulation ini (e.g. config_ini/exp3_sim.ini)", false, "", "FILE", cmd);
        TCLAP::ValueArg<std::string> rawlog("", "rawlog",
                                            "stream this simulated rawlog instead of simulating",
                                            false, "", "FILE", cmd);
        TCLAP::ValueArg<int> trial("t", "trial", "trial number: section [Trial<N>]", false, 1, "N",
                                   cmd);
        TCLAP::ValueArg<unsigned> seed("s", "seed", "random seed (default 1)", false, 1, "S", cmd);
        TCLAP::ValueArg<double> dist("d", "distance", "override the trial's distance [m]", false, 0,
                                     "M", cmd);
        TCLAP::MultiArg<std::string> set("", "set", "override an ini value (Section.key=value)",
                                         false, "Section.key=value", cmd);
        TCLAP::ValueArg<std::string> preset("", "preset",
                                            "simulation preset: ideal or realistic (the "
                                            "ini as it is; as haptic-simulate --preset)",
                                            false, "", "NAME", cmd);
        TCLAP::ValueArg<std::string> to("", "to", "where to send: the localizer's --listen", true,
                                        "", "HOST:PORT", cmd);
        TCLAP::ValueArg<double> rateFactor(
            "k", "rate-factor", "stream K times faster than real time", false, 1.0, "K", cmd);
        TCLAP::ValueArg<double> rateHz("", "rate-hz", "STATE rate [Hz] (default 400)", false, 400,
                                       "HZ", cmd);
        TCLAP::ValueArg<double> mocapHz("", "mocap-hz", "MOCAP rate [Hz] (default 100, 0: none)",
                                        false, 100, "HZ", cmd);
        TCLAP::SwitchArg noContact("", "no-contact-state",
                                   "send contact 'unknown' (the localizer detects contact from "
                                   "the normal force)",
                                   cmd);
        TCLAP::SwitchArg noCov("", "no-covariance",
                               "do not send the odometry's covariance (the localizer's model)",
                               cmd);
        TCLAP::ValueArg<double> loss("", "loss", "drop a datagram with probability P", false, 0,
                                     "P", cmd);
        TCLAP::ValueArg<double> reorder("", "reorder", "send a datagram after the next one", false,
                                        0, "P", cmd);
        TCLAP::ValueArg<double> duplicate("", "duplicate", "send a datagram twice", false, 0, "P",
                                          cmd);
        TCLAP::ValueArg<double> garbage("", "garbage", "send a datagram of random bytes", false, 0,
                                        "P", cmd);
        TCLAP::ValueArg<double> truncate("", "truncate", "cut a datagram short", false, 0, "P",
                                         cmd);
        TCLAP::ValueArg<int> restartAt("", "restart-at",
                                       "restart the sender at step S (new stream id, sequence 0)",
                                       false, -1, "S", cmd);
        TCLAP::ValueArg<std::string> stallAt("", "stall-at",
                                             "stop sending at step S for D seconds, then go on",
                                             false, "", "S,D", cmd);
        TCLAP::ValueArg<std::string> out("o", "out-dir",
                                         "write DIR/ground_truth.tum, odometry.tum and "
                                         "emulator_stats.json (the simulation goes to DIR/sim)",
                                         false, "", "DIR", cmd);
        TCLAP::SwitchArg quiet("q", "quiet", "no progress line", cmd);
        if (!cmd.parse(argc, argv)) return 2;

        for (auto* a : {&loss, &reorder, &duplicate, &garbage, &truncate})
          if (a->getValue() < 0 || a->getValue() > 1)
            throw std::runtime_error("--" + a->getName() + ": a probability in [0, 1]");
        if (!(rateFactor.getValue() > 0)) throw std::runtime_error("--rate-factor must be > 0");
        if (!(rateHz.getValue() > 0) || rateHz.getValue() > 1e5)
          throw std::runtime_error("--rate-hz must be in (0, 100000]");
        if (!(mocapHz.getValue() >= 0) || mocapHz.getValue() > 1e4)
          throw std::runtime_error("--mocap-hz must be in [0, 10000] (0: no MOCAP)");
        if (rawlog.getValue().empty() == cfg.getValue().empty())
          throw std::runtime_error("give --config FILE (simulate a run) or --rawlog FILE");
        const auto dest = hmcl::hwdrivers::Endpoint::parse(to.getValue(), "--to");
        std::pair<std::size_t, double> stall{0, -1};
        if (!stallAt.getValue().empty()) stall = parseStall(stallAt.getValue());

        std::string outDir = out.getValue();
        std::string simDir;
        std::error_code ec;
        if (!outDir.empty())
        {
          std::filesystem::create_directories(outDir, ec);
          if (!mrpt::system::directoryExists(outDir))
            throw std::runtime_error("cannot create output directory '" + outDir + "'");
        }
        std::string rawlogFile = rawlog.getValue();
        if (rawlogFile.empty())
        {
          simDir = outDir.empty() ? (std::filesystem::temp_directory_path() /
                                     ("robot-emulator-" + std::to_string(::getpid())))
                                        .string()
                                  : outDir + "/sim";
          const auto ini = simulation_ini(cfg.getValue(), preset.getValue(), set.getValue());
          std::ostringstream simLog;
          simulate_run(*ini, trial.getValue(), seed.getValue(), dist.getValue(), simDir,
                       quiet.getValue() ? simLog : std::cout);
          rawlogFile = simDir + "/run.rawlog";
        }
        hmcl::hwdrivers::TStreamOptions so;
        so.rate_hz = rateHz.getValue();
        so.mocap_hz = mocapHz.getValue();
        so.contact_state = !noContact.getValue();
        so.covariance = !noCov.getValue();
        so.seed = seed.getValue();
        hmcl::hwdrivers::StateStreamGenerator gen(emulated_steps(rawlogFile), so);
        if (outDir.empty() && !simDir.empty()) std::filesystem::remove_all(simDir, ec);

        TEmulatorPlan plan;
        plan.rate_factor = rateFactor.getValue();
        plan.faults.loss = loss.getValue();
        plan.faults.reorder = reorder.getValue();
        plan.faults.duplicate = duplicate.getValue();
        plan.faults.garbage = garbage.getValue();
        plan.faults.truncate = truncate.getValue();
        plan.faults.seed = seed.getValue() * 7919u + 17u;
        plan.restart_at = restartAt.getValue();
        plan.stall_step = stall.first;
        plan.stall_s = stall.second;
        plan.stream_seed = seed.getValue();
        std::cout << "robot-emulator: " << gen.numSteps() << " steps over " << std::setprecision(1)
                  << std::fixed << gen.endTime() - gen.startTime() << " s of robot time, STATE at "
                  << so.rate_hz << " Hz, MOCAP at " << so.mocap_hz << " Hz, to " << dest.str()
                  << " at " << plan.rate_factor << "x real time\n"
                  << std::flush;
        hmcl::common::ProgressLine prog("emulate", gen.numSteps(),
                                        quiet.getValue() ? std::clog : std::cerr,
                                        quiet.getValue() ? 1e9 : 1.0);
        const auto rep = emulate_stream(gen, dest, plan, &prog);
        prog.finish();
        const auto& c = rep.faults;
        const std::size_t messages = rep.messages, restarts = rep.restarts, stalls = rep.stalls,
                          sendErrors = rep.send_errors;
        const auto& gtSent = rep.ground_truth;
        const auto& odoSent = rep.odometry;
        std::cout << "Sent " << c.sent << " datagrams (" << messages << " messages): dropped "
                  << c.dropped << ", reordered " << c.reordered << ", duplicated " << c.duplicated
                  << ", garbage " << c.garbage << ", truncated " << c.truncated << ", restarts "
                  << restarts << ", stalls " << stalls << ", send errors " << sendErrors << "\n";
        if (!outDir.empty())
        {
          hmcl::eval::save_tum(outDir + "/ground_truth.tum", gtSent);
          hmcl::eval::save_tum(outDir + "/odometry.tum", odoSent);
          std::ofstream j(outDir + "/emulator_stats.json");
          j << "{\n  \"steps\": " << gen.numSteps() << ",\n  \"messages\": " << messages
            << ",\n  \"restarts\": " << restarts << ",\n  \"stalls\": " << stalls
            << ",\n  \"send_errors\": " << sendErrors << ",\n  \"faults\": ";
          c.writeJson(j);
          j << "\n}\n";
          std::cout << "Wrote " << outDir
                    << "/{ground_truth.tum, odometry.tum, emulator_stats.json}\n";
        }
        return 0;
      });
}
}  // namespace hmcl::apps
