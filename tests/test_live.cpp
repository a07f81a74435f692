// SPDX-License-Identifier: BSD-3-Clause
// End-to-end tests of the live path: robot-emulator streaming into haptic-localize --listen
// and into MRPT's rawlog-grabber, with faults, and a live run ended by SIGINT.
#include <gtest/gtest.h>

#include "e2e_util.h"

namespace
{
using namespace hmcl::e2e;
const std::string kShort = kSrc + "/rawlogs/exp3_short/run.rawlog";
const std::string kHlgc = kSrc + "/config_ini/exp3_hlgc.ini";
/** The emulator's rate factor: `plain` in a plain build, slower under the sanitizers. */
std::string rate(int plain)
{
  return std::to_string(std::max(1, plain / kLiveSlowdown));
}

/** Lines of a TUM file that are poses. */
std::size_t poses(const std::string& tum)
{
  std::istringstream in(readFile(tum));
  std::size_t n = 0;
  for (std::string l; std::getline(in, l);) n += !l.empty() && l[0] != '#';
  return n;
}
}  // namespace

TEST(Live, EmulatorWithFaultsIntoLocalizerCountsEveryFaultAndReplaysIdentically)
{
  const std::string d = tmpDir("live_faults");
  const std::string port = "47521";
  // the robot's side of POSE: the Python reference decoder, listening
  std::ofstream(d + "/pose_listener.py")
      << "import socket, sys\nsys.path.insert(0, '" << kSrc << "/doc')\n"
      << "import hmcl_protocol as P\n"
      << "s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)\n"
      << "s.bind(('127.0.0.1', 47529))\ns.settimeout(4)\nout = open(sys.argv[1], 'w')\n"
      << "try:\n  while True:\n    m = P.decode(s.recv(2048))\n"
      << "    out.write('%d %d %d\\n' % (m['type'] == 'POSE', m['step'], m['td_stamp']))\n"
      << "except socket.timeout:\n  pass\n";
  const auto r =
      run("(python3 " + d + "/pose_listener.py " + d + "/poses.txt & py=$!; " + kBin +
          "/haptic-localize --config " + kHlgc + " -n 1000 --listen 127.0.0.1:" + port +
          " --reply-to 127.0.0.1:47529 --out-dir " + d + "/OUT --idle-exit 2 -q > " + d +
          "/loc.log 2>&1 & pid=$!; sleep 2; " + kBin + "/robot-emulator --rawlog " + kShort +
          " --rate-factor " + rate(20) + " --to 127.0.0.1:" + port + " --out-dir " + d +
          "/EMU -q --seed 3 --loss 0.05 --reorder 0.02 --duplicate 0.01 --garbage 0.01 "
          "--truncate 0.01 --restart-at 30; wait $pid; wait $py)");
  ASSERT_EQ(r.code, 0) << r.out << readFile(d + "/loc.log");
  const std::string live = readFile(d + "/OUT/live_stats.json");
  const std::string emu = readFile(d + "/EMU/emulator_stats.json");
  ASSERT_FALSE(live.empty()) << readFile(d + "/loc.log");
  EXPECT_GT(jsonNumber(emu, "garbage"), 0);
  EXPECT_EQ(jsonNumber(live, "bad_magic"), jsonNumber(emu, "garbage"));
  EXPECT_EQ(jsonNumber(live, "truncated"), jsonNumber(emu, "truncated"));
  EXPECT_EQ(jsonNumber(live, "duplicated"), jsonNumber(emu, "duplicated"));
  EXPECT_EQ(jsonNumber(live, "reordered"), jsonNumber(emu, "reordered"));
  EXPECT_EQ(jsonNumber(live, "restarts"), jsonNumber(emu, "restarts"));
  const double gaps = jsonNumber(emu, "dropped") + jsonNumber(emu, "truncated");
  EXPECT_LE(jsonNumber(live, "lost"), gaps);
  EXPECT_GE(jsonNumber(live, "lost"), gaps - 2);  // a drop at the very end leaves no gap
  // every step of the run arrived and was answered
  const double steps = jsonNumber(emu, "steps");
  EXPECT_NEAR(jsonNumber(live, "steps"), steps, 0.01 * steps);
  EXPECT_EQ(double(poses(d + "/OUT/estimate.tum")), jsonNumber(live, "steps"));
  EXPECT_EQ(csvShapeError(d + "/OUT/latency.csv"), "");
  EXPECT_EQ(csvShapeError(d + "/OUT/stats.csv"), "");
  // replaying what was received is the same run
  const auto rep = run(kBin + "/haptic-localize --config " + kHlgc + " -n 1000 --rawlog " + d +
                       "/OUT/received.rawlog --out-dir " + d + "/REPLAY -q");
  ASSERT_EQ(rep.code, 0) << rep.out;
  EXPECT_EQ(readFile(d + "/OUT/estimate.tum"), readFile(d + "/REPLAY/estimate.tum"));
  EXPECT_GT(poses(d + "/EMU/ground_truth.tum"), 1000u);
  // one POSE per step, in order, each naming its step's touchdown stamp
  std::istringstream pin(readFile(d + "/poses.txt"));
  std::size_t n = 0;
  for (int isPose, step; pin >> isPose >> step;)
  {
    long long stamp;
    pin >> stamp;
    EXPECT_EQ(isPose, 1);
    EXPECT_EQ(step, int(n));
    EXPECT_GT(stamp, 1600000000LL * 1000000000LL - 1000000000LL);
    ++n;
  }
  EXPECT_EQ(double(n), jsonNumber(live, "steps"));
}

TEST(Live, SigintMidRunClosesEveryFileValidAndComplete)
{
  const std::string d = tmpDir("live_sigint");
  const std::string port = "47522";
  const auto r = run("(" + kBin + "/haptic-localize --config " + kHlgc +
                     " -n 1000 --listen 127.0.0.1:" + port + " --out-dir " + d + "/OUT -q > " + d +
                     "/loc.log 2>&1 & pid=$!; " + kBin + "/robot-emulator --rawlog " + kShort +
                     " --rate-factor " + rate(10) + " --to 127.0.0.1:" + port +
                     " -q > /dev/null 2>&1 & emu=$!; sleep 6; kill -INT $pid; wait $pid; "
                     "echo rc=$?; kill $emu 2>/dev/null; wait $emu 2>/dev/null; true)");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("rc=0"), std::string::npos) << r.out << readFile(d + "/loc.log");
  const std::string live = readFile(d + "/OUT/live_stats.json");
  EXPECT_NE(live.find("\"end\": \"signal\""), std::string::npos) << live;
  const double steps = jsonNumber(live, "steps");
  EXPECT_GT(steps, 20);
  EXPECT_LT(steps, 360);  // stopped mid-run
  // every step whose pose was sent is in received.rawlog, which MRPT's tool reads whole
  const auto info = run(kMrptTool + "rawlog-edit -p " + kLib + "/libhmcl_obs.so --info -i " + d +
                        "/OUT/received.rawlog");
  EXPECT_EQ(info.code, 0) << info.out;
  std::smatch m;
  ASSERT_TRUE(
      std::regex_search(info.out, m, std::regex("Overall number of objects\\s*:\\s*([0-9]+)")))
      << info.out;
  EXPECT_EQ(std::stod(m[1]), 2 * steps) << info.out;  // an action collection and a frame a step
  EXPECT_EQ(info.out.find("rror"), std::string::npos) << info.out;
  EXPECT_EQ(double(poses(d + "/OUT/estimate.tum")), steps);
  // and it replays to the same estimate
  const auto rep = run(kBin + "/haptic-localize --config " + kHlgc + " -n 1000 --rawlog " + d +
                       "/OUT/received.rawlog --out-dir " + d + "/REPLAY -q");
  ASSERT_EQ(rep.code, 0) << rep.out;
  EXPECT_EQ(readFile(d + "/OUT/estimate.tum"), readFile(d + "/REPLAY/estimate.tum"));
}

TEST(Live, RawlogGrabberRecordsWithOurDriverAndHapticLocalizeLocalizesIt)
{
  const std::string d = tmpDir("live_grabber");
  // the shipped grabber ini, listening on this test's port
  std::string ini = readFile(kSrc + "/config_ini/grabber.ini");
  ini = std::regex_replace(ini, std::regex("127\\.0\\.0\\.1:47400"), "127.0.0.1:47523");
  std::ofstream(d + "/grabber.ini") << ini;
  // rawlog-grabber stops when its stdin closes (a key press): `sleep` holds it open
  const auto r =
      run("cd " + d + " && ((sleep " + std::to_string(10 * kLiveSlowdown) + ") | " + kMrptTool +
          "rawlog-grabber grabber.ini -p " + kLib + "/libhmcl_obs.so," + kLib +
          "/libhmcl_hwdrivers.so > grab.log 2>&1 & gp=$!; "
          "sleep 2; " +
          kBin + "/robot-emulator --rawlog " + kShort + " --rate-factor " + rate(20) +
          " --to 127.0.0.1:47523 -q > emu.log 2>&1; wait $gp); "
          "ls robot_*.rawlog");
  ASSERT_EQ(r.code, 0) << r.out << readFile(d + "/grab.log");
  const std::string file = d + "/" + r.out.substr(0, r.out.find('\n'));
  const auto loc = run(kBin + "/haptic-localize --config " + kHlgc + " -n 1000 --rawlog " + file +
                       " --out-dir " + d + "/OUT -q");
  ASSERT_EQ(loc.code, 0) << loc.out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(loc.out, m, std::regex("Done: ([0-9]+) steps"))) << loc.out;
  EXPECT_GE(std::stoi(m[1]), 360);  // of 372: the grabber does not write its last frames
  EXPECT_NE(loc.out.find("written by rawlog-grabber"), std::string::npos) << loc.out;
  std::smatch a;
  ASSERT_TRUE(std::regex_search(loc.out, a, std::regex("\\sestimate\\s+ATE ([0-9.]+)")));
  EXPECT_LT(std::stod(a[1]), 0.15) << loc.out;
}
