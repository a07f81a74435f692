// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/apps/run_program.h>
#include <hmcl/common/ini.h>
#include <hmcl/hwdrivers/UdpSocket.h>
#include <hmcl/hwdrivers/protocol.h>
#include <hmcl/viewer/ViewerRun.h>
#include <hmcl/viewer/ViewerScene.h>
#include <hmcl/viewer/viewer_app.h>
#include <mrpt/3rdparty/tclap/CmdLine.h>
#include <mrpt/gui/CDisplayWindowGUI.h>
#include <mrpt/opengl/CFBORender.h>
#include <mrpt/system/filesystem.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>
#include <variant>

namespace hmcl::viewer
{
namespace
{
/** Set by SIGINT / SIGTERM while the window is open: it closes as `q` closes it. */
std::atomic<bool> g_stop{false};
extern "C" void onStopSignal(int)
{
  g_stop = true;
}

struct TAppParams
{
  TRunOptions run;
  std::string screenshot, screenshots;
  int step = -1, every = 1;
  int width = 1280, height = 720;
  bool play = false, classColours = false, follow = true, help = false;
  double azimuth_deg = TCamera().azimuth_deg, elevation_deg = TCamera().elevation_deg;
  double distance = 0;   ///< [m], 0: the camera's own
  double quitAfter = 0;  ///< [s], 0 = until closed
};

std::string keysText()
{
  std::ostringstream o;
  for (const auto& [k, what] : keyHelp())
    o << "  " << std::left << std::setw(20) << k << what << "\n";
  return o.str();
}

/** "WxH" into w, h; throws on anything else. */
void parseSize(const std::string& s, int& w, int& h)
{
  char x = 0;
  std::istringstream in(s);
  std::string rest;
  if (!(in >> w >> x >> h) || x != 'x' || (in >> rest) || w < 64 || h < 64 || w > 8192 || h > 8192)
    throw std::runtime_error("--size '" + s +
                             "': expected WxH, 64..8192 pixels each, e.g. 1280x720");
}

TCamera cameraFor(const ViewerScene& vs, const TAppParams& p, std::size_t k)
{
  TCamera c = vs.camera(k, p.follow);
  c.azimuth_deg = p.azimuth_deg;
  c.elevation_deg = p.elevation_deg;
  if (p.distance > 0) c.distance = p.distance;
  return c;
}

/** Renders step k of the scene into a PNG with a CFBORender of the scene's size. */
void writePng(ViewerScene& vs, mrpt::opengl::CFBORender& fbo, const TAppParams& p, std::size_t k,
              const std::string& file)
{
  TViewState s;
  s.step = k;
  s.classColours = p.classColours;
  s.follow = p.follow;
  s.help = p.help;
  vs.update(s, p.width, p.height);
  ViewerScene::toCamera(cameraFor(vs, p, k), fbo.getCamera(*vs.scene()));
  mrpt::img::CImage img;
  fbo.render_RGB(*vs.scene(), img);
  if (!img.saveToFile(file)) throw std::runtime_error("cannot write '" + file + "'");
}

int headless(const ViewerRun& run, const TAppParams& p)
{
  const std::size_t n = run.steps.size();
  ViewerScene vs(run);
  mrpt::opengl::CFBORender fbo(unsigned(p.width), unsigned(p.height));
  if (!p.screenshot.empty())
  {
    const std::size_t k = p.step < 0 ? n - 1 : std::size_t(p.step);
    writePng(vs, fbo, p, k, p.screenshot);
    std::cout << "Screenshot of step " << k << " (" << p.width << "x" << p.height
              << "): " << p.screenshot << "\n";
  }
  if (!p.screenshots.empty())
  {
    std::error_code ec;
    std::filesystem::create_directories(p.screenshots, ec);
    if (!mrpt::system::directoryExists(p.screenshots))
      throw std::runtime_error("cannot create directory '" + p.screenshots + "'");
    std::size_t written = 0;
    for (std::size_t k = 0; k < n; k += std::size_t(p.every))
    {
      char name[32];
      std::snprintf(name, sizeof(name), "/step_%05zu.png", k);
      writePng(vs, fbo, p, k, p.screenshots + name);
      ++written;
    }
    std::cout << written << " screenshots (every " << p.every << " steps) in " << p.screenshots
              << "/step_NNNNN.png\n";
  }
  return 0;
}

/** The window: the scene as CDisplayWindowGUI's background, nanogui controls, keys. */
class ViewerWindow
{
 public:
  ViewerWindow(ViewerRun& run, const TAppParams& p)
      : m_run(run),
        m_p(p),
        m_vs(run),
        m_win("haptic-viewer: " + run.title, unsigned(p.width), unsigned(p.height))
  {
    m_s.playing = p.play;
    m_s.classColours = p.classColours;
    m_s.follow = p.follow;
    m_s.help = p.help;
    m_s.windowed = true;
    m_win.background_scene = m_vs.scene();
    const TCamera c = cameraFor(m_vs, p, 0);
    m_win.camera().setCameraPointing(float(c.x), float(c.y), float(c.z));
    m_win.camera().setAzimuthDegrees(float(c.azimuth_deg));
    m_win.camera().setElevationDegrees(float(c.elevation_deg));
    m_win.camera().setZoomDistance(float(c.distance));
    buildControls();
    m_win.addKeyboardCallback([this](int key, int, int action, int mods)
                              { return onKey(key, action, mods); });
    m_win.addLoopCallback([this]() { onLoop(); });
    m_win.performLayout();
  }

  void run()
  {
    m_start = Clock::now();
    m_lastAdvance = m_start;
    refresh();
    m_win.drawAll();
    m_win.setVisible(true);
    std::cout << "haptic-viewer: window open (" << m_p.width << "x" << m_p.height << ")"
              << std::endl;
    struct sigaction sa
    {
    }, oldInt{}, oldTerm{};
    sa.sa_handler = onStopSignal;
    sigaction(SIGINT, &sa, &oldInt);
    sigaction(SIGTERM, &sa, &oldTerm);
    nanogui::mainloop(20, 40);
    sigaction(SIGINT, &oldInt, nullptr);
    sigaction(SIGTERM, &oldTerm, nullptr);
  }

 private:
  using Clock = std::chrono::steady_clock;
  ViewerRun& m_run;
  TAppParams m_p;
  ViewerScene m_vs;
  mrpt::gui::CDisplayWindowGUI m_win;
  TViewState m_s;
  bool m_dirty = true;
  Clock::time_point m_start, m_lastAdvance;
  nanogui::Slider* m_slider = nullptr;
  nanogui::Label* m_stepLabel = nullptr;
  nanogui::Button* m_playButton = nullptr;
  nanogui::CheckBox *m_followBox = nullptr, *m_classBox = nullptr, *m_partBox = nullptr,
                    *m_helpBox = nullptr;
  int m_lastW = 0, m_lastH = 0;

  std::size_t last() const { return m_run.steps.empty() ? 0 : m_run.steps.size() - 1; }

  /** Live: every POSE datagram waiting on the socket into the run; the view stays on the
   *  newest step when it was there. */
  void receive()
  {
    if (!m_live.isOpen()) return;
    uint8_t buf[512];
    const bool atEnd = m_run.steps.empty() || m_s.step == last();
    bool any = false;
    for (int i = 0; i < 256; ++i)
    {
      const long n = m_live.receive(buf, sizeof(buf), 0);
      if (n < 0) break;
      namespace pr = hmcl::hwdrivers::protocol;
      pr::Message m;
      if (n > long(sizeof(buf)) || pr::decode(buf, std::size_t(n), m) != pr::DecodeError::None ||
          m.header.type != pr::MsgType::Pose)
      {
        ++m_refused;
        continue;
      }
      const auto& pm = std::get<pr::PoseMsg>(m.body);
      const auto& q = pm.pose;
      const mrpt::poses::CPose3D pose(mrpt::math::CQuaternionDouble(q.qw, q.qx, q.qy, q.qz), q.x,
                                      q.y, q.z);
      m_run.addLive(double(pm.touchdown_stamp_ns) * 1e-9, pose, pm.cov[0], pm.cov[6], pm.ess,
                    (pm.flags & 2u) != 0);
      ++m_received;
      any = true;
    }
    if (!any) return;
    m_slider->setRange({0.f, float(std::max<std::size_t>(1, last()))});
    if (atEnd) m_s.step = last();
    m_dirty = true;
  }

 public:
  /** Live: listens on `ep` for POSE datagrams. */
  void listen(const hmcl::hwdrivers::Endpoint& ep)
  {
    m_live = hmcl::hwdrivers::UdpSocket::bind(ep);
  }
  std::size_t received() const { return m_received; }
  std::size_t refused() const { return m_refused; }

 private:
  hmcl::hwdrivers::UdpSocket m_live;
  std::size_t m_received = 0, m_refused = 0;

  void goTo(long k)
  {
    m_s.step = std::size_t(std::clamp<long>(k, 0, long(last())));
    m_dirty = true;
  }
  void togglePlay()
  {
    m_s.playing = !m_s.playing;
    if (m_s.playing && m_s.step == last()) m_s.step = 0;
    m_lastAdvance = Clock::now();
    m_dirty = true;
  }
  void speed(double f)
  {
    m_s.speed = std::clamp(m_s.speed * f, 1.0 / 16, 64.0);
    m_dirty = true;
  }

  void buildControls()
  {
    using namespace nanogui;
    auto* w = m_win.createManagedSubWindow("Time");
    w->setPosition({8, 40});
    w->setLayout(new GroupLayout(6, 4, 8, 10));
    auto* row = new Widget(w);
    row->setLayout(new BoxLayout(Orientation::Horizontal, Alignment::Middle, 0, 3));
    auto button = [&](const char* caption, std::function<void()> f)
    {
      auto* b = new Button(row, caption);
      b->setCallback(std::move(f));
      return b;
    };
    button("|<", [this]() { goTo(0); });
    button("<", [this]() { goTo(long(m_s.step) - 1); });
    m_playButton = button("play", [this]() { togglePlay(); });
    m_playButton->setFixedWidth(56);
    button(">", [this]() { goTo(long(m_s.step) + 1); });
    button(">|", [this]() { goTo(long(last())); });
    button("slower", [this]() { speed(0.5); });
    button("faster", [this]() { speed(2); });
    m_slider = new Slider(w);
    m_slider->setRange({0.f, float(std::max<std::size_t>(1, last()))});
    m_slider->setFixedWidth(300);
    m_slider->setCallback([this](float v) { goTo(std::lround(v)); });
    m_stepLabel = new Label(w, "step 00000 / 00000, speed x64.000");
    auto* opts = new Widget(w);
    opts->setLayout(new BoxLayout(Orientation::Horizontal, Alignment::Middle, 0, 6));
    m_followBox = new CheckBox(opts, "follow", [this](bool b) { m_s.follow = b, m_dirty = true; });
    m_classBox =
        new CheckBox(opts, "classes", [this](bool b) { m_s.classColours = b, m_dirty = true; });
    m_partBox =
        new CheckBox(opts, "particles", [this](bool b) { m_s.particles = b, m_dirty = true; });
    m_helpBox = new CheckBox(opts, "help", [this](bool b) { m_s.help = b, m_dirty = true; });
  }

  bool onKey(int key, int action, int /*mods*/)
  {
    if (action != GLFW_PRESS && action != GLFW_REPEAT) return false;
    switch (key)
    {
      case GLFW_KEY_SPACE:
        togglePlay();
        return true;
      case GLFW_KEY_RIGHT:
        goTo(long(m_s.step) + 1);
        return true;
      case GLFW_KEY_LEFT:
        goTo(long(m_s.step) - 1);
        return true;
      case GLFW_KEY_PAGE_UP:
        goTo(long(m_s.step) + 10);
        return true;
      case GLFW_KEY_PAGE_DOWN:
        goTo(long(m_s.step) - 10);
        return true;
      case GLFW_KEY_HOME:
        goTo(0);
        return true;
      case GLFW_KEY_END:
        goTo(long(last()));
        return true;
      case GLFW_KEY_UP:
      case GLFW_KEY_EQUAL:
      case GLFW_KEY_KP_ADD:
        speed(2);
        return true;
      case GLFW_KEY_DOWN:
      case GLFW_KEY_MINUS:
      case GLFW_KEY_KP_SUBTRACT:
        speed(0.5);
        return true;
      case GLFW_KEY_F:
        m_s.follow = !m_s.follow, m_dirty = true;
        return true;
      case GLFW_KEY_C:
        m_s.classColours = !m_s.classColours, m_dirty = true;
        return true;
      case GLFW_KEY_P:
        m_s.particles = !m_s.particles, m_dirty = true;
        return true;
      case GLFW_KEY_H:
      case GLFW_KEY_F1:
        m_s.help = !m_s.help, m_dirty = true;
        return true;
      case GLFW_KEY_Q:
      case GLFW_KEY_ESCAPE:
        nanogui::leave();
        return true;
      default:
        return false;
    }
  }

  void onLoop()
  {
    if (g_stop)
    {
      nanogui::leave();
      return;
    }
    receive();
    const auto now = Clock::now();
    if (m_p.quitAfter > 0 && std::chrono::duration<double>(now - m_start).count() >= m_p.quitAfter)
    {
      nanogui::leave();
      return;
    }
    if (m_s.playing && !m_run.steps.empty())
    {
      const double period = 1.0 / (TViewState::kBaseRate * m_s.speed);
      const double dt = std::chrono::duration<double>(now - m_lastAdvance).count();
      if (dt >= period)
      {
        const auto adv = std::size_t(dt / period);
        m_lastAdvance += std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(double(adv) * period));
        if (m_s.step + adv >= last())
          m_s.step = last(), m_s.playing = false;
        else
          m_s.step += adv;
        m_dirty = true;
      }
    }
    if (m_win.width() != m_lastW || m_win.height() != m_lastH) m_dirty = true;
    if (m_dirty) refresh();
  }

  void refresh()
  {
    m_dirty = false;
    m_lastW = m_win.width(), m_lastH = m_win.height();
    {
      std::lock_guard<std::mutex> lck(m_win.background_scene_mtx);
      m_vs.update(m_s, m_lastW, m_lastH);
    }
    if (m_s.follow)
    {
      const TCamera c = m_vs.camera(m_s.step, true);
      m_win.camera().setCameraPointing(float(c.x), float(c.y), float(c.z));
    }
    m_slider->setValue(float(m_s.step));
    std::ostringstream l;
    l << "step " << m_s.step << " / " << last() << ", speed x" << m_s.speed;
    m_stepLabel->setCaption(l.str());
    m_playButton->setCaption(m_s.playing ? "pause" : "play");
    m_followBox->setChecked(m_s.follow);
    m_classBox->setChecked(m_s.classColours);
    m_partBox->setChecked(m_s.particles);
    m_helpBox->setChecked(m_s.help);
  }
};

/** nanogui::init(), or an error saying what to do without a display. */
void initWindowing()
{
  try
  {
    nanogui::init();
  }
  catch (const std::exception& e)
  {
    throw std::runtime_error(std::string("cannot open a window (") + e.what() +
                             "): no display? Without one, render with --screenshot or "
                             "--screenshots, or run under xvfb-run");
  }
}

/** The error in a window (when one can open) until it is closed or quit_after passes. */
void errorWindow(const std::string& msg, const TAppParams& p)
{
  try
  {
    nanogui::init();
    {
      mrpt::gui::CDisplayWindowGUI win("haptic-viewer: error", 900, 300);
      bool done = false;
      auto* d = new nanogui::MessageDialog(&win, nanogui::MessageDialog::Type::Warning,
                                           "haptic-viewer: error", msg, "Quit");
      d->setCallback([&done](int) { done = true; });
      win.performLayout();
      d->center();
      win.drawAll();
      win.setVisible(true);
      // a loop of its own: the dialog alone gives nanogui's main loop no idle wake-ups
      const auto t0 = std::chrono::steady_clock::now();
      while (!done && !glfwWindowShouldClose(win.glfwWindow()) &&
             !(p.quitAfter > 0 &&
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >=
                   p.quitAfter))
      {
        glfwWaitEventsTimeout(0.05);
        win.drawAll();
      }
    }
    nanogui::shutdown();
  }
  catch (const std::exception&)
  {
    // no display: stderr has the message
  }
}
}  // namespace

int viewer_main(int argc, char** argv)
{
  TAppParams p;
  bool windowed = false;
  std::string loadError;
  const int code = hmcl::apps::run_program(
      "haptic-viewer",
      [&]() -> int
      {
        TCLAP::CmdLine cmd(
            "haptic-viewer: replays a haptic localization run (a rawlog, the prior maps of an "
            "ini, the localizer's outputs or the filter run in process) in a 3D window with "
            "plots, or renders it headless to PNG. Keys in the window:\n" +
                keysText(),
            ' ', "0.1");
        TCLAP::ValueArg<std::string> cfg("c", "config",
                                         "ini file with [MAPS] (and the filter's "
                                         "sections for --localize)",
                                         true, "", "INI", cmd);
        TCLAP::ValueArg<std::string> rawlog("r", "rawlog", "the run's rawlog (or --listen)", false,
                                            "", "FILE", cmd);
        TCLAP::ValueArg<std::string> listen(
            "", "listen",
            "show a live localizer's POSE stream received on HOST:PORT (haptic-localize --listen "
            "... --reply-to HOST:PORT; doc/protocol.md) over the maps of --config, in the window",
            false, "", "HOST:PORT", cmd);
        TCLAP::ValueArg<std::string> runDir(
            "", "run",
            "a haptic-localize output directory: estimate.tum, best_trajectory.tum, "
            "stats.csv, hypotheses.csv where present",
            false, "", "OUT", cmd);
        TCLAP::SwitchArg localize("", "localize",
                                  "run the filter of --config in process, keeping the particles "
                                  "of every step",
                                  cmd);
        TCLAP::ValueArg<std::string> mapsIni("m", "maps-ini", "read [MAPS] from this ini instead",
                                             false, "", "FILE", cmd);
        TCLAP::ValueArg<unsigned> seed("s", "seed",
                                       "--localize: random seed (default 1, as "
                                       "haptic-localize)",
                                       false, 1, "N", cmd);
        TCLAP::ValueArg<std::string> initialPose(
            "", "initial-pose",
            "--localize: the initial pose \"x y z yaw pitch roll\" [m, deg] (as haptic-localize "
            "--initial-pose: instead of [Initialization]'s pose and offsets)",
            false, "", "\"X Y Z YAW PITCH ROLL\"", cmd);
        TCLAP::ValueArg<int> maxParticles("", "max-particles",
                                          "--localize: particles drawn per step (an evenly "
                                          "strided subset; default 4000)",
                                          false, 4000, "N", cmd);
        TCLAP::SwitchArg play("", "play", "start playing", cmd);
        TCLAP::ValueArg<double> quitAfter("", "quit-after", "close the window after S seconds",
                                          false, 0, "S", cmd);
        TCLAP::ValueArg<std::string> shot("", "screenshot",
                                          "render step --step headless (no display) to this PNG "
                                          "and exit",
                                          false, "", "OUT.png", cmd);
        TCLAP::ValueArg<int> step("", "step",
                                  "the step of --screenshot (default: the last; -1 = "
                                  "the last)",
                                  false, -1, "N", cmd);
        TCLAP::ValueArg<std::string> shots("", "screenshots",
                                           "render every --every-th step headless to "
                                           "DIR/step_NNNNN.png and exit",
                                           false, "", "DIR", cmd);
        TCLAP::ValueArg<int> every("", "every", "with --screenshots: every K steps (default 1)",
                                   false, 1, "K", cmd);
        TCLAP::ValueArg<std::string> size("", "size", "window or image size (default 1280x720)",
                                          false, "1280x720", "WxH", cmd);
        TCLAP::SwitchArg classes("", "classes",
                                 "start with the class map in its classes' "
                                 "colours (key c)",
                                 cmd);
        TCLAP::SwitchArg freeCam("", "free-camera",
                                 "start with the camera over the whole run, not following the "
                                 "robot (key f)",
                                 cmd);
        TCLAP::ValueArg<std::string> angles(
            "", "camera",
            "the camera's azimuth and elevation [deg] and optionally its distance "
            "[m] (default -115,50; distance 3.5 following, else the run's extent)",
            false, "", "AZ,EL[,DIST]", cmd);
        TCLAP::SwitchArg helpOverlay("", "keys", "start with the keys' help overlay shown (key h)",
                                     cmd);
        TCLAP::SwitchArg quiet("q", "quiet", "no progress line", cmd);
        if (!cmd.parse(argc, argv))
        {
          // MRPT's TCLAP returns false after printing the help too
          for (int i = 1; i < argc; ++i)
            if (std::string(argv[i]) == "--help" || std::string(argv[i]) == "-h" ||
                std::string(argv[i]) == "--version")
              return 0;
          return 2;
        }
        p.run.config = cfg.getValue();
        p.run.rawlog = rawlog.getValue();
        p.run.listen = listen.getValue();
        if (p.run.rawlog.empty() == p.run.listen.empty())
          throw std::runtime_error("give either --rawlog FILE or --listen HOST:PORT");
        p.run.run_dir = runDir.getValue();
        p.run.localize = localize.getValue();
        p.run.maps_ini = mapsIni.getValue();
        p.run.seed = seed.getValue();
        p.run.initial_pose = initialPose.getValue();
        p.run.quiet = quiet.getValue();
        if (maxParticles.getValue() < 1) throw std::runtime_error("--max-particles must be >= 1");
        p.run.max_particles = std::size_t(maxParticles.getValue());
        p.play = play.getValue();
        p.quitAfter = quitAfter.getValue();
        if (!(p.quitAfter >= 0)) throw std::runtime_error("--quit-after must be >= 0 seconds");
        p.screenshot = shot.getValue();
        p.screenshots = shots.getValue();
        p.step = step.getValue();
        p.every = every.getValue();
        if (p.every < 1) throw std::runtime_error("--every must be >= 1");
        p.classColours = classes.getValue();
        p.follow = !freeCam.getValue();
        p.help = helpOverlay.getValue();
        if (!angles.getValue().empty())
        {
          const auto v = hmcl::common::parseNumberList(angles.getValue());
          if (!v || v->size() < 2 || v->size() > 3 || (v->size() == 3 && !((*v)[2] > 0)))
            throw std::runtime_error("--camera '" + angles.getValue() +
                                     "': expected AZ,EL[,DIST] [deg, deg, m > 0]");
          p.azimuth_deg = (*v)[0];
          p.elevation_deg = (*v)[1];
          if (v->size() == 3) p.distance = (*v)[2];
        }
        parseSize(size.getValue(), p.width, p.height);
        windowed = p.screenshot.empty() && p.screenshots.empty();

        const bool live = !p.run.listen.empty();
        if (live && (!windowed || p.run.localize || !p.run.run_dir.empty()))
          throw std::runtime_error(
              "--listen shows a live stream in the window: not with --screenshot(s), --localize "
              "or --run");
        std::optional<hmcl::hwdrivers::Endpoint> ep;
        if (live) ep = hmcl::hwdrivers::Endpoint::parse(p.run.listen, "--listen");
        ViewerRun run;
        try
        {
          if (live)
            run.loadLive(p.run, std::cout);
          else
            run.load(p.run, std::cout);
        }
        catch (const std::exception& e)
        {
          loadError = e.what();
          throw;
        }
        if (!live && (p.step < -1 || p.step >= int(run.steps.size())))
          throw std::runtime_error("--step " + std::to_string(p.step) + ": the rawlog '" +
                                   p.run.rawlog + "' has steps 0.." +
                                   std::to_string(run.steps.size() - 1) + " (-1: the last)");
        if (!windowed) return headless(run, p);

        if (live)
        {
          initWindowing();
          {
            ViewerWindow w(run, p);
            w.listen(*ep);
            w.run();
            std::cout << "haptic-viewer: " << w.received() << " POSE datagrams on " << ep->str()
                      << " (" << w.refused() << " refused)\n";
          }
          nanogui::shutdown();
          return 0;
        }
        initWindowing();
        {
          ViewerWindow w(run, p);
          w.run();
        }
        nanogui::shutdown();
        return 0;
      });
  if (code != 0 && windowed && !loadError.empty()) errorWindow(loadError, p);
  return code;
}

}  // namespace hmcl::viewer
