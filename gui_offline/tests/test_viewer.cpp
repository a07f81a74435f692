// SPDX-License-Identifier: BSD-3-Clause
// haptic-viewer end to end: headless screenshots checked pixel by pixel (the trajectories'
// and the particles' colours, two steps differ), the window under Xvfb grabbed with xwd,
// bad input; --localize against haptic-localize (a misspelt key, --initial-pose).
#include <gtest/gtest.h>
#include <hmcl/eval/trajectory.h>
#include <hmcl/hwdrivers/UdpSocket.h>
#include <hmcl/hwdrivers/protocol.h>
#include <hmcl/localize/StartPolicy.h>
#include <hmcl/localize/rawlog_source.h>
#include <hmcl/viewer/ViewerRun.h>
#include <mrpt/img/CImage.h>
#include <mrpt/img/color_maps.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/filesystem.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "e2e_util.h"

namespace
{
using hmcl::e2e::kBin;
using hmcl::e2e::kSrc;
using hmcl::e2e::run;
using hmcl::e2e::tmpDir;
const std::string kViewer = kBin + "/haptic-viewer";
const std::string kExp3 = " --config " + kSrc + "/config_ini/exp3_hlgc.ini --rawlog " + kSrc +
                          "/rawlogs/exp3_short/run.rawlog";
const std::string kExp1 = " --config " + kSrc + "/config_ini/exp1_hlg.ini --rawlog " + kSrc +
                          "/rawlogs/exp1_short/run.rawlog";
const std::string kExp2 = " --config " + kSrc + "/config_ini/exp2_probing3d.ini --rawlog " + kSrc +
                          "/rawlogs/exp2/run.rawlog";

struct Rgb
{
  int r, g, b;
};
Rgb at(const mrpt::img::CImage& img, int x, int y)
{
  const uint8_t* p = img(x, y);  // CImage stores BGR
  return {p[2], p[1], p[0]};
}
bool near(const Rgb& a, const Rgb& b, int tol)
{
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}
/** A saturated colour of the jet colormap (the particles'), within `tol`. */
bool isJet(const Rgb& c, int tol = 24)
{
  if (std::max({c.r, c.g, c.b}) - std::min({c.r, c.g, c.b}) < 120) return false;
  for (int i = 0; i <= 64; ++i)
  {
    float r, g, b;
    mrpt::img::colormap(mrpt::img::cmJET, float(i) / 64.f, r, g, b);
    if (near(c, {int(255 * r), int(255 * g), int(255 * b)}, tol)) return true;
  }
  return false;
}

/** What the 3D view of a screenshot holds: its left 70 % (the plots are beside it), below
 *  the status line and outside the class bars' inset (the bottom-left 21 % x 22 %). */
struct Counts
{
  std::size_t estimate = 0, truth = 0, jet = 0, white = 0, colours = 0;
};
bool in3D(const mrpt::img::CImage& img, int x, int y)
{
  const int w = int(img.getWidth()), h = int(img.getHeight());
  if (x >= int(0.69 * w) || y < 30) return false;
  return !(x < int(0.21 * w) && y > int(0.78 * h));
}
Counts count(const mrpt::img::CImage& img)
{
  Counts c;
  std::vector<int> seen;
  for (int y = 0; y < int(img.getHeight()); ++y)
    for (int x = 0; x < int(img.getWidth()); ++x)
    {
      if (!in3D(img, x, y)) continue;
      const Rgb p = at(img, x, y);
      seen.push_back((p.r >> 3) << 10 | (p.g >> 3) << 5 | (p.b >> 3));
      if (near(p, {255, 0, 255}, 40)) ++c.estimate;
      if (near(p, {0, 255, 0}, 40) || near(p, {0, 200, 0}, 40)) ++c.truth;
      if (near(p, {255, 255, 255}, 20)) ++c.white;
      if (isJet(p)) ++c.jet;
    }
  std::sort(seen.begin(), seen.end());
  c.colours = std::size_t(std::unique(seen.begin(), seen.end()) - seen.begin());
  return c;
}
/** Share of the 3D view's pixels that differ by more than 30 in a channel. */
double differing(const mrpt::img::CImage& a, const mrpt::img::CImage& b)
{
  std::size_t n = 0, d = 0;
  for (int y = 0; y < int(a.getHeight()); ++y)
    for (int x = 0; x < int(a.getWidth()); ++x)
      if (in3D(a, x, y)) ++n, d += !near(at(a, x, y), at(b, x, y), 30);
  return double(d) / double(std::max<std::size_t>(1, n));
}
mrpt::img::CImage load(const std::string& f)
{
  mrpt::img::CImage img;
  EXPECT_TRUE(img.loadFromFile(f)) << f;
  return img;
}
/** xvfb-run on a 1280x720 screen; the search for a free display starts at a number of this
 *  process's own, so tests started together do not race for the same one. */
std::string xvfbRun()
{
  return "xvfb-run -a -n " + std::to_string(100 + ::getpid() % 5000) +
         " -s '-screen 0 1280x720x24' ";
}
bool haveXvfb()
{
  return run("command -v xvfb-run && command -v xwd && command -v xwdtopnm && command -v pnmtopng")
             .code == 0;
}
}  // namespace

TEST(HapticViewer, HelpListsTheKeys)
{
  const auto r = run(kViewer + " --help");
  EXPECT_EQ(r.code, 0) << r.out;
  for (const char* k : {"--screenshot", "--localize", "--run", "space", "play / pause", "quit"})
    EXPECT_NE(r.out.find(k), std::string::npos) << k << "\n" << r.out;
}

TEST(HapticViewer, ScreenshotsShowTrajectoriesAndParticlesAndMove)
{
  const auto d = tmpDir("viewer_seq");
  const auto r =
      run(kViewer + kExp3 + " --localize -q --screenshots " + d + " --every 50 --size 640x360");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("8 screenshots"), std::string::npos) << r.out;
  const auto s0 = load(d + "/step_00000.png"), s50 = load(d + "/step_00050.png");
  ASSERT_EQ(s0.getWidth(), 640u);
  ASSERT_EQ(s0.getHeight(), 360u);
  const Counts c0 = count(s0), c50 = count(s50);
  // step 0: the particles' spread of 20 cm around the start; step 50: 50 steps of
  // trajectories behind the robot
  EXPECT_GT(c0.jet, 100u);
  EXPECT_GT(c50.jet, 30u);
  EXPECT_GT(c50.estimate, 40u);
  EXPECT_GT(c50.truth, 40u);
  EXPECT_GT(c50.colours, 200u);
  EXPECT_GT(differing(s0, s50), 0.05);
}

TEST(HapticViewer, ClassColoursToggle)
{
  // the class map's colours (the saturated ones of config_ini/exp3_hlgc.ini) replace the
  // heights' grey-blue
  const auto d = tmpDir("viewer_classes");
  const std::vector<Rgb> classes = {{0xd6, 0x27, 0x28},
                                    {0x2c, 0xa0, 0x2c},
                                    {0xff, 0xe0, 0x00},
                                    {0x1f, 0x3a, 0x93},
                                    {0xe3, 0x77, 0xc2}};
  auto classPixels = [&](const std::string& extra)
  {
    const auto r =
        run(kViewer + kExp3 + " --free-camera --screenshot " + d + "/c.png --size 640x360" + extra);
    EXPECT_EQ(r.code, 0) << r.out;
    const auto img = load(d + "/c.png");
    std::size_t n = 0;
    for (int y = 0; y < int(img.getHeight()); ++y)
      for (int x = 0; x < int(img.getWidth()); ++x)
        if (in3D(img, x, y))
          for (const auto& c : classes) n += near(at(img, x, y), c, 60);
    return n;
  };
  const std::size_t heights = classPixels(""), cls = classPixels(" --classes");
  // (in heights, the green trajectories' blended edges come near the class green)
  EXPECT_GT(cls, 20000u);
  EXPECT_GT(cls, 5 * heights);
}

TEST(HapticViewer, RunDirectoryWithoutParticlesAndThePointCloud)
{
  // a localizer's outputs: the estimate drawn, no particle cloud (none in the files)
  const auto d = tmpDir("viewer_run");
  ASSERT_EQ(run(kBin + "/haptic-localize" + kExp1 + " -q --out-dir " + d + "/loc").code, 0);
  auto r =
      run(kViewer + kExp1 + " --run " + d + "/loc --screenshot " + d + "/e1.png --size 640x360");
  ASSERT_EQ(r.code, 0) << r.out;
  const Counts c = count(load(d + "/e1.png"));
  EXPECT_GT(c.estimate, 40u);
  EXPECT_GT(c.truth, 20u);
  EXPECT_LT(c.jet, 10u);

  // Experiment 2: the room's point cloud (white points) beside the particles
  r = run(kViewer + kExp2 + " --localize -q --screenshot " + d +
          "/e2.png --step 39 --size 640x360");
  ASSERT_EQ(r.code, 0) << r.out;
  const Counts c2 = count(load(d + "/e2.png"));
  EXPECT_GT(c2.white, 200u);
  EXPECT_GT(c2.jet, 5u);
}

TEST(HapticViewer, WindowUnderXvfbIsNotBlank)
{
  if (!haveXvfb()) GTEST_SKIP() << "xvfb-run, xwd or netpbm missing (scripts/deps.sh)";
  const auto d = tmpDir("viewer_xvfb");
  // the grab, 3 s after the window opens (localizing takes a few seconds before), while it
  // plays
  const std::string cmd = xvfbRun() + "sh -c '" + kViewer + kExp3 +
                          " --localize --play --quit-after 10 -q > " + d +
                          "/log & p=$!; for i in $(seq 120); do "
                          "grep -q \"window open\" " +
                          d +
                          "/log && break; sleep 0.5; done; sleep 3; "
                          "xwd -root -silent | xwdtopnm 2>/dev/null | pnmtopng > " +
                          d + "/grab.png; wait $p'";
  const auto r = run(cmd);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(hmcl::e2e::readFile(d + "/log").find("window open"), std::string::npos) << r.out;
  const auto img = load(d + "/grab.png");
  ASSERT_EQ(img.getWidth(), 1280u) << r.out;
  const Counts c = count(img);
  EXPECT_GT(c.colours, 200u);
  EXPECT_GT(c.jet, 30u);
  EXPECT_GT(c.estimate, 20u);
}

/** Mean column of the plots' current-step marker (red, right 30 % of the image), or -1. */
double markerColumn(const mrpt::img::CImage& img)
{
  double sum = 0;
  std::size_t n = 0;
  const int w = int(img.getWidth()), h = int(img.getHeight());
  for (int y = h / 5; y < h - 20; ++y)
    for (int x = int(0.71 * w); x < w; ++x)
      if (near(at(img, x, y), {255, 60, 60}, 35)) sum += x, ++n;
  return n ? sum / double(n) : -1;
}

TEST(HapticViewer, KeysMoveTheStepAndToggleTheView)
{
  if (!haveXvfb() || run("command -v xdotool").code != 0)
    GTEST_SKIP() << "xvfb-run, xwd, netpbm or xdotool missing (scripts/deps.sh)";
  const auto d = tmpDir("viewer_keys");
  // End, 3 x Left: step 368 of 0..371; c: class colours; q: quit (long before --quit-after)
  const std::string cmd =
      xvfbRun() + "sh -c '" + kViewer + kExp3 + " --localize --quit-after 60 -q > " + d +
      "/log & p=$!; for i in $(seq 120); do grep -q \"window open\" " + d +
      "/log && break; sleep 0.5; done; sleep 1; w=$(xdotool search --name haptic-viewer | head "
      "-1); xdotool windowfocus --sync $w; xdotool mousemove 600 400; xdotool key End; sleep 0.3; "
      "xdotool key Left Left Left c; sleep 1.5; xwd -root -silent | xwdtopnm 2>/dev/null | "
      "pnmtopng > " +
      d + "/grab.png; xdotool key q; wait $p'";
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = run(cmd);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_LT(secs, 50) << "q did not close the window";
  const auto grab = load(d + "/grab.png");
  ASSERT_EQ(grab.getWidth(), 1280u) << r.out;
  // the plots' marker where a headless render of step 368 (same size) has it, not 371's
  ASSERT_EQ(run(kViewer + kExp3 + " --localize -q --step 368 --screenshot " + d + "/368.png").code,
            0);
  ASSERT_EQ(run(kViewer + kExp3 + " --localize -q --screenshot " + d + "/371.png").code, 0);
  const double m = markerColumn(grab), m368 = markerColumn(load(d + "/368.png")),
               m371 = markerColumn(load(d + "/371.png"));
  EXPECT_GT(m, 0);
  EXPECT_NEAR(m, m368, 0.75);
  EXPECT_GT(std::abs(m371 - m368), 2);
  // c: the class map's colours
  std::size_t cls = 0;
  const std::vector<Rgb> classes = {{0xd6, 0x27, 0x28},
                                    {0x2c, 0xa0, 0x2c},
                                    {0xff, 0xe0, 0x00},
                                    {0x1f, 0x3a, 0x93},
                                    {0xe3, 0x77, 0xc2}};
  for (int y = 0; y < int(grab.getHeight()); ++y)
    for (int x = 0; x < int(grab.getWidth()); ++x)
      if (in3D(grab, x, y))
        for (const auto& c : classes) cls += near(at(grab, x, y), c, 60);
  EXPECT_GT(cls, 20000u);
}

TEST(HapticViewer, BadInputIsAnErrorNamingTheFile)
{
  const auto d = tmpDir("viewer_bad");
  {
    std::ofstream(d + "/bad.rawlog") << "not a rawlog";
  }
  auto r = run(kViewer + " --config " + kSrc + "/config_ini/exp1_hlg.ini --rawlog " + d +
               "/bad.rawlog --screenshot " + d + "/x.png");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find(d + "/bad.rawlog"), std::string::npos) << r.out;

  r = run(kViewer + kExp1 + " --run " + d + "/nowhere --screenshot " + d + "/x.png");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find(d + "/nowhere"), std::string::npos) << r.out;

  // a run of another rawlog
  mrpt::system::createDirectory(d + "/other");
  {
    std::ofstream(d + "/other/estimate.tum") << "1 0 0 0 0 0 0 1\n";
  }
  r = run(kViewer + kExp1 + " --run " + d + "/other --screenshot " + d + "/x.png");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("estimate.tum"), std::string::npos) << r.out;

  // a map file that is not there
  {
    std::ofstream ini(d + "/nomap.ini");
    ini << "[MAPS]\nelevationGridMap_count=1\n[MAPS_elevationGridMap_00_creationOpts]\n"
           "file=missing_map.png\nresolution=0.02\nx_min=0\ny_min=0\n";
  }
  r = run(kViewer + " --config " + d + "/nomap.ini --rawlog " + kSrc +
          "/rawlogs/exp1_short/run.rawlog --screenshot " + d + "/x.png");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("missing_map.png"), std::string::npos) << r.out;

  EXPECT_EQ(run(kViewer + kExp1 + " --step 5000 --screenshot " + d + "/x.png").code, 1);
  EXPECT_FALSE(mrpt::system::fileExists(d + "/x.png"));

  // in a window: the message shown until --quit-after, the same exit code
  if (haveXvfb())
  {
    r = run(xvfbRun() + kViewer + " --config " + kSrc + "/config_ini/exp1_hlg.ini --rawlog " + d +
            "/bad.rawlog --quit-after 2");
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_NE(r.out.find(d + "/bad.rawlog"), std::string::npos) << r.out;
  }
}

TEST(HapticViewer, LiveStreamOfPoses)
{
  if (!haveXvfb()) GTEST_SKIP() << "xvfb-run, xwd or netpbm missing (scripts/deps.sh)";
  const auto d = tmpDir("viewer_live");
  const std::string ep = "127.0.0.1:" + std::to_string(41000 + ::getpid() % 9000);
  // the grab once the test has sent its poses (it creates d/sent)
  const std::string cmd =
      xvfbRun() + "sh -c '" + kViewer + " --config " + kSrc +
      "/config_ini/exp3_hlgc.ini --listen " + ep + " --quit-after 20 -q > " + d +
      "/log & p=$!; for i in $(seq 120); do [ -f " + d +
      "/sent ] && break; sleep 0.25; done; sleep 1.5; xwd -root -silent | xwdtopnm 2>/dev/null | "
      "pnmtopng > " +
      d + "/grab.png; kill $p; wait $p'";
  hmcl::e2e::RunResult r;
  std::thread viewer([&]() { r = run(cmd); });
  for (int i = 0;
       i < 240 && hmcl::e2e::readFile(d + "/log").find("window open") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  // 40 steps along the course, 1 cm apart in y per step, as haptic-localize --reply-to sends them
  namespace pr = hmcl::hwdrivers::protocol;
  auto sock = hmcl::hwdrivers::UdpSocket::sender();
  const auto to = hmcl::hwdrivers::Endpoint::parse(ep, "test");
  for (uint32_t k = 0; k < 40; ++k)
  {
    pr::Message m;
    m.header.type = pr::MsgType::Pose;
    m.header.seq = k;
    m.header.stamp_ns = int64_t(k) * 300000000;
    pr::PoseMsg p;
    p.step = k;
    p.touchdown_stamp_ns = m.header.stamp_ns;
    p.pose.x = 0.5 + 0.06 * k;
    p.pose.y = 1.5 + 0.01 * k;
    p.pose.z = 0.45;
    p.cov[0] = p.cov[6] = 0.05 * 0.05;
    p.std_xy = 0.05f;
    p.ess = 0.5f;
    m.body = p;
    const auto bytes = pr::encode(m);
    sock.sendTo(to, bytes.data(), bytes.size());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  {
    std::ofstream(d + "/sent") << "1";
  }
  viewer.join();
  EXPECT_NE(hmcl::e2e::readFile(d + "/log").find("window open"), std::string::npos) << r.out;
  const auto img = load(d + "/grab.png");
  ASSERT_EQ(img.getWidth(), 1280u) << r.out;
  // SIGTERM closes the window as q does: the count of datagrams, exit code 0
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(hmcl::e2e::readFile(d + "/log").find("40 POSE datagrams on " + ep + " (0 refused)"),
            std::string::npos)
      << hmcl::e2e::readFile(d + "/log");
  const Counts c = count(img);
  EXPECT_GT(c.estimate, 100u);  // the trajectory and the ellipse
  EXPECT_LT(c.jet, 10u);        // no particles in a POSE stream
}

TEST(ViewerRun, LocalizeReplaysHapticLocalizesRun)
{
  // --localize runs the filter as haptic-localize does: the same estimate and statistics at
  // every step as the program's files, which --run reads back
  const auto d = tmpDir("viewer_replay");
  ASSERT_EQ(run(kBin + "/haptic-localize" + kExp1 + " -q --out-dir " + d).code, 0);
  hmcl::viewer::TRunOptions o;
  o.config = kSrc + "/config_ini/exp1_hlg.ini";
  o.rawlog = kSrc + "/rawlogs/exp1_short/run.rawlog";
  o.quiet = true;
  std::ostringstream log;
  hmcl::viewer::ViewerRun inProcess, fromFiles;
  o.localize = true;
  inProcess.load(o, log);
  o.localize = false;
  o.run_dir = d;
  fromFiles.load(o, log);
  ASSERT_EQ(inProcess.steps.size(), 209u);
  ASSERT_EQ(fromFiles.steps.size(), 209u);
  EXPECT_TRUE(inProcess.hasParticles && !fromFiles.hasParticles);
  for (std::size_t k = 0; k < inProcess.steps.size(); ++k)
  {
    const auto& a = inProcess.steps[k];
    const auto& b = fromFiles.steps[k];
    ASSERT_TRUE(a.estimate && b.estimate && a.best && b.best);
    EXPECT_LT(a.estimate->distanceTo(*b.estimate), 2e-6) << k;  // TUM: 6 decimals
    EXPECT_LT(a.best->distanceTo(*b.best), 2e-6) << k;
    EXPECT_NEAR(a.ess, b.ess, 1e-6) << k;  // stats.csv: 6 decimals
    EXPECT_NEAR(a.std_x, b.std_x, 1e-6) << k;
    EXPECT_EQ(a.modes.size(), b.modes.size()) << k;
    EXPECT_EQ(a.cloud.x.size(), a.cloud.total < 4000 ? a.cloud.total : 4000u) << k;
  }
  EXPECT_NEAR(inProcess.errEstimate.back(), fromFiles.errEstimate.back(), 1e-5);
}

namespace
{
/** The text after "<program>: error: " on its line of `out` ("" if none). */
std::string errorOf(const std::string& out, const std::string& program)
{
  const std::string tag = program + ": error: ";
  const auto a = out.find(tag);
  if (a == std::string::npos) return {};
  const auto b = out.find('\n', a);
  return out.substr(a + tag.size(), b == std::string::npos ? b : b - a - tag.size());
}
/** `ini` written to DIR/NAME with `from` replaced by `to` and its relative paths made
 *  absolute (they are relative to config_ini/). */
std::string editedIni(const std::string& ini, const std::string& from, const std::string& to,
                      const std::string& file)
{
  std::string text = hmcl::e2e::readFile(kSrc + "/config_ini/" + ini);
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  for (std::size_t p; (p = text.find("= ../")) != std::string::npos;)
    text.replace(p, 5, "= " + kSrc + "/");
  std::ofstream(file) << text;
  return file;
}
}  // namespace

TEST(HapticViewer, LocalizeRefusesAMisspeltKeyAsHapticLocalizeDoes)
{
  const auto d = tmpDir("viewer_keys_ini");
  const std::string rawlog = " --rawlog " + kSrc + "/rawlogs/exp3_short/run.rawlog";
  const std::vector<std::array<std::string, 3>> cases = {
      {"\nmodel = ", "\nmodle = ", "TerrainClassifier"},
      {"\npowFactor ", "\npowFacter ", "PF_options"},
      {"\nalpha_slow ", "\nalpha_slwo ", "Recovery"}};
  for (const auto& [from, to, section] : cases)
  {
    const auto ini = editedIni("exp3_hlgc.ini", from, to, d + "/" + section + ".ini");
    const auto v =
        run(kViewer + " --config " + ini + rawlog + " --localize -q --screenshot " + d + "/x.png");
    const auto l =
        run(kBin + "/haptic-localize --config " + ini + rawlog + " -q --out-dir " + d + "/out");
    EXPECT_EQ(v.code, 1) << v.out;
    EXPECT_EQ(l.code, 1) << l.out;
    const std::string msg = errorOf(l.out, "haptic-localize");
    const std::string key = to.substr(1, to.find_first_of(" =", 1) - 1);
    EXPECT_NE(msg.find("file " + ini + ", section [" + section + "]: unknown key '" + key + "'"),
              std::string::npos)
        << l.out;
    EXPECT_NE(msg.find("did you mean"), std::string::npos) << l.out;
    EXPECT_EQ(errorOf(v.out, "haptic-viewer"), msg) << v.out;
  }
  EXPECT_FALSE(mrpt::system::fileExists(d + "/x.png"));
}

TEST(ViewerRun, InitialPoseWithoutGroundTruthGivesHapticLocalizesEstimate)
{
  // a run without ground truth, started at a given pose: the viewer's filter and
  // haptic-localize's give the same estimate at every step (same seed)
  const auto d = tmpDir("viewer_initpose");
  const std::string rawlog = d + "/no_truth.rawlog";
  auto steps = hmcl::localize::read_rawlog(kSrc + "/rawlogs/exp1_short/run.rawlog");
  const auto gt = hmcl::localize::find_pose(*steps.front().sf, "ground_truth");
  ASSERT_TRUE(gt);
  {
    mrpt::io::CFileGZOutputStream out(rawlog);
    auto arch = mrpt::serialization::archiveFrom(out);
    for (auto& s : steps)
    {
      s.sf->eraseByLabel("ground_truth");
      arch << *s.acts << *s.sf;
    }
  }
  const auto& p = gt->pose.mean;
  char pose[256];
  std::snprintf(pose, sizeof pose, "%.17g %.17g %.17g %.17g %.17g %.17g", p.x() + 0.05, p.y(),
                p.z(), p.yaw() * 180 / M_PI, p.pitch() * 180 / M_PI, p.roll() * 180 / M_PI);
  const std::string args =
      " --config " + kSrc + "/config_ini/exp1_hlg.ini --rawlog " + rawlog + " --seed 3 -q";
  // from_ground_truth = true and no ground truth: the same refusal from both programs
  const auto noPose = run(kViewer + args + " --localize --screenshot " + d + "/x.png");
  const auto noPoseLoc = run(kBin + "/haptic-localize" + args + " --out-dir " + d + "/none");
  EXPECT_EQ(noPose.code, 1) << noPose.out;
  EXPECT_NE(errorOf(noPoseLoc.out, "haptic-localize").find("--initial-pose"), std::string::npos)
      << noPoseLoc.out;
  EXPECT_EQ(errorOf(noPose.out, "haptic-viewer"), errorOf(noPoseLoc.out, "haptic-localize"));

  const auto loc =
      run(kBin + "/haptic-localize" + args + " --initial-pose \"" + pose + "\" --out-dir " + d);
  ASSERT_EQ(loc.code, 0) << loc.out;
  const auto shot = run(kViewer + args + " --localize --initial-pose \"" + pose +
                        "\" --screenshot " + d + "/v.png --size 640x360");
  EXPECT_EQ(shot.code, 0) << shot.out;
  EXPECT_TRUE(mrpt::system::fileExists(d + "/v.png"));

  hmcl::viewer::TRunOptions o;
  o.config = kSrc + "/config_ini/exp1_hlg.ini";
  o.rawlog = rawlog;
  o.localize = true;
  o.seed = 3;
  o.initial_pose = pose;
  o.quiet = true;
  std::ostringstream log;
  hmcl::viewer::ViewerRun v;
  v.load(o, log);
  const auto est = hmcl::eval::load_tum(d + "/estimate.tum");
  ASSERT_EQ(v.steps.size(), steps.size());
  ASSERT_EQ(est.size(), steps.size());
  EXPECT_FALSE(v.hasTruth);
  for (std::size_t k = 0; k < est.size(); ++k)
  {
    ASSERT_TRUE(v.steps[k].estimate) << k;
    EXPECT_LT(v.steps[k].estimate->distanceTo(est[k].pose), 2e-6) << k;  // TUM: 6 decimals
  }
  // the odometry starts at the given pose
  EXPECT_LT(v.steps.front().odometry->distanceTo(hmcl::localize::parseInitialPose(pose)), 0.1);
  // --initial-pose belongs to --localize
  o.localize = false;
  EXPECT_THROW(hmcl::viewer::ViewerRun().load(o, log), std::runtime_error);
}
