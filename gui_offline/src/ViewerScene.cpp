// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/maps/CContactPointCloudMap.h>
#include <hmcl/maps/CElevationGridMap.h>
#include <hmcl/maps/CTerrainClassGridMap.h>
#include <hmcl/viewer/ViewerScene.h>
#include <mrpt/img/color_maps.h>
#include <mrpt/math/CMatrixDynamic.h>
#include <mrpt/opengl/CEllipsoid2D.h>
#include <mrpt/opengl/CMesh.h>
#include <mrpt/opengl/COpenGLViewport.h>
#include <mrpt/opengl/CPointCloudColoured.h>
#include <mrpt/opengl/CSetOfLines.h>
#include <mrpt/opengl/CSphere.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace hmcl::viewer
{
namespace
{
mrpt::img::TColorf toF(const mrpt::img::TColor& c)
{
  return mrpt::img::TColorf(c);
}

std::string fixed(double v, int digits)
{
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}

/** The map's height shade: grey-blue from dark (low) to light (high). */
mrpt::img::TColor heightShade(double v)
{
  const double c = 0.3 + 0.6 * std::clamp(v, 0.0, 1.0);
  return mrpt::img::TColor(uint8_t(255 * c * 0.85), uint8_t(255 * c * 0.9), uint8_t(255 * c));
}

/** The pose the robot is drawn at: the estimate, else the truth, else the odometry. */
std::optional<mrpt::poses::CPose3D> robotPose(const TStepView& v)
{
  if (v.estimate) return v.estimate;
  if (v.truth) return v.truth;
  return v.odometry;
}

/** A grid map as a mesh (at most kMaxCells a side), textured by `colour(ix, iy)` of the
 *  map's cells. */
template <class F>
mrpt::opengl::CSetOfObjects::Ptr gridMesh(const hmcl::maps::CElevationGridMap& m, F colour)
{
  constexpr std::size_t kMaxCells = 400;
  const std::size_t st =
      std::max<std::size_t>(1, (std::max(m.sizeX(), m.sizeY()) + kMaxCells - 1) / kMaxCells);
  const std::size_t nx = (m.sizeX() + st - 1) / st, ny = (m.sizeY() + st - 1) / st;
  const auto [lo, hi] = m.knownHeightRange();
  mrpt::math::CMatrixDynamic<float> Z(nx, ny), mask(nx, ny);
  // the texture as CMesh maps it: a column per y cell, a row per x cell
  mrpt::img::CImage tex(int(ny), int(nx), mrpt::img::CH_RGB);
  for (std::size_t i = 0; i < nx; ++i)
    for (std::size_t j = 0; j < ny; ++j)
    {
      const float z = m.cell(i * st, j * st);
      const bool known = !hmcl::maps::CElevationGridMap::isUnknown(z);
      Z(i, j) = known ? z : lo;
      mask(i, j) = known ? 1.f : 0.f;
      const mrpt::img::TColor c = known ? colour(i * st, j * st) : colours::kBackground;
      tex.setPixel(int(j), int(i), (uint32_t(c.R) << 16) | (uint32_t(c.G) << 8) | c.B);
    }
  (void)hi;
  auto mesh = mrpt::opengl::CMesh::Create();
  mesh->setGridLimits(m.xMin(), m.xMin() + double(nx - 1) * double(st) * m.resolution(), m.yMin(),
                      m.yMin() + double(ny - 1) * double(st) * m.resolution());
  mesh->assignImageAndZ(tex, Z);
  mesh->setMask(mask);
  auto o = mrpt::opengl::CSetOfObjects::Create();
  o->insert(mesh);
  return o;
}

mrpt::opengl::CSetOfLines::Ptr polyline(const std::vector<TStepView>& steps, std::size_t upTo,
                                        std::optional<mrpt::poses::CPose3D> TStepView::*field,
                                        const mrpt::img::TColor& c)
{
  auto l = mrpt::opengl::CSetOfLines::Create();
  l->setColor_u8(c);
  l->setLineWidth(3.0f);
  const mrpt::poses::CPose3D* prev = nullptr;
  for (std::size_t k = 0; k <= upTo && k < steps.size(); ++k)
  {
    const auto& p = steps[k].*field;
    if (!p) continue;
    if (prev) l->appendLine(prev->x(), prev->y(), prev->z(), p->x(), p->y(), p->z());
    prev = &*p;
  }
  return l;
}
}  // namespace

const std::vector<std::pair<std::string, std::string>>& keyHelp()
{
  static const std::vector<std::pair<std::string, std::string>> k = {
      {"space", "play / pause"},
      {"right, left", "next / previous step"},
      {"page up, page down", "10 steps forward / back"},
      {"home, end", "first / last step"},
      {"up, down (+, -)", "play faster / slower (x2)"},
      {"f", "camera: follow the robot / free"},
      {"c", "map: heights / class colours"},
      {"p", "particles on / off"},
      {"h", "this help on / off"},
      {"q, escape", "quit"},
      {"mouse", "left drag: orbit, right drag: pan, wheel or shift + left drag: zoom"}};
  return k;
}

ViewerScene::ViewerScene(const ViewerRun& run) : m_run(run)
{
  m_scene = mrpt::opengl::COpenGLScene::Create();
  auto main = m_scene->getViewport("main");
  main->setViewportPosition(0, 0, 1 - kPlotsShare, 1);
  main->setCustomBackgroundColor(toF(colours::kBackground));
  m_scene->createViewport("plots")->setViewportPosition(1 - kPlotsShare, 0, kPlotsShare, 1);
  if (m_run.hasClasses)
    m_scene->createViewport("bars")->setViewportPosition(kBars[0], kBars[1], kBars[2], kBars[3]);
  buildMaps();
  m_dyn = mrpt::opengl::CSetOfObjects::Create();
  m_scene->insert(m_dyn);

  double b[4] = {std::numeric_limits<double>::max(), -std::numeric_limits<double>::max(),
                 std::numeric_limits<double>::max(), -std::numeric_limits<double>::max()};
  for (const auto& v : m_run.steps)
    for (const auto* p : {&v.truth, &v.estimate, &v.odometry})
      if (*p)
      {
        b[0] = std::min(b[0], (*p)->x()), b[1] = std::max(b[1], (*p)->x());
        b[2] = std::min(b[2], (*p)->y()), b[3] = std::max(b[3], (*p)->y());
      }
  for (const auto& mp : m_run.maps->maps)
    if (const auto* em = dynamic_cast<const hmcl::maps::CElevationGridMap*>(mp.get());
        em && !em->isEmpty() && b[0] > b[1])
      b[0] = em->xMin(), b[1] = em->xMax(), b[2] = em->yMin(), b[3] = em->yMax();
  if (b[0] > b[1]) b[0] = b[1] = b[2] = b[3] = 0;
  std::copy(b, b + 4, m_box);
}

void ViewerScene::buildMaps()
{
  auto statics = mrpt::opengl::CSetOfObjects::Create();
  bool first = true;
  for (const auto& mp : m_run.maps->maps)
  {
    if (const auto* em = dynamic_cast<const hmcl::maps::CElevationGridMap*>(mp.get()))
    {
      if (em->isEmpty()) continue;
      const auto [lo, hi] = em->knownHeightRange();
      if (first) m_hLo = lo, m_hHi = hi, first = false;
      const double span = std::max(1e-3, double(hi - lo));
      auto h = gridMesh(*em, [&](std::size_t ix, std::size_t iy)
                        { return heightShade((em->cell(ix, iy) - lo) / span); });
      if (!m_heightMesh) m_heightMesh = mrpt::opengl::CSetOfObjects::Create();
      m_heightMesh->insert(h);
      if (const auto* cm = dynamic_cast<const hmcl::maps::CTerrainClassGridMap*>(em);
          cm && cm->hasClasses())
      {
        const auto& cols = cm->colors();
        for (std::size_t c = 0; c < cm->classes().size() && c < cols.size(); ++c)
          m_classColours.push_back(
              {cm->classes()[c], mrpt::img::TColor(cols[c][0], cols[c][1], cols[c][2])});
        auto cl = gridMesh(*cm,
                           [&](std::size_t ix, std::size_t iy)
                           {
                             const uint8_t c = cm->classCell(ix, iy);
                             if (c >= cols.size()) return mrpt::img::TColor(0, 0, 0);
                             return mrpt::img::TColor(cols[c][0], cols[c][1], cols[c][2]);
                           });
        if (!m_classMesh) m_classMesh = mrpt::opengl::CSetOfObjects::Create();
        m_classMesh->insert(cl);
      }
    }
    else
    {
      // the probing point cloud (Experiment 2) and any other map: MRPT's own rendering
      mp->getVisualizationInto(*statics);
    }
  }
  if (m_heightMesh) m_scene->insert(m_heightMesh);
  if (m_classMesh)
  {
    m_classMesh->setVisibility(false);
    m_scene->insert(m_classMesh);
  }
  if (!statics->empty()) m_scene->insert(statics);
}

void ViewerScene::update(const TViewState& s, int w, int h)
{
  if (m_heightMesh) m_heightMesh->setVisibility(!(s.classColours && m_classMesh));
  if (m_classMesh) m_classMesh->setVisibility(s.classColours);
  buildDynamic(s);
  const int pw = std::max(64, int(std::lround(kPlotsShare * w)));
  m_scene->getViewport("plots")->setImageView(plots(s, pw, std::max(64, h)));
  if (m_run.hasClasses && !m_run.steps.empty())
  {
    const auto& v = m_run.steps[std::min(s.step, m_run.steps.size() - 1)];
    m_scene->getViewport("bars")->setImageView(
        classBars(v, std::max(64, int(kBars[2] * w)), std::max(48, int(kBars[3] * h))));
  }
  texts(s, (1 - kPlotsShare) * w);
}

void ViewerScene::buildDynamic(const TViewState& s)
{
  m_dyn->clear();
  m_dyn->setVisibility(false);
  if (m_run.steps.empty()) return;
  const std::size_t k = std::min(s.step, m_run.steps.size() - 1);
  const auto& steps = m_run.steps;
  const auto& v = steps[k];
  const std::pair<std::optional<mrpt::poses::CPose3D> TStepView::*, mrpt::img::TColor> trajs[] = {
      {&TStepView::odometry, colours::kOdometry},
      {&TStepView::truth, colours::kTruth},
      {&TStepView::best, colours::kBest},
      {&TStepView::estimate, colours::kEstimate}};
  // (an empty object has no bounding box: the window's renderer refuses it)
  for (const auto& [f, c] : trajs)
    if (auto l = polyline(steps, k, f, c); !l->empty()) m_dyn->insert(l);

  if (s.particles && !v.cloud.x.empty())
  {
    auto pc = mrpt::opengl::CPointCloudColoured::Create();
    pc->setPointSize(4.0f);
    for (std::size_t i = 0; i < v.cloud.x.size(); ++i)
    {
      float r, g, b;
      mrpt::img::colormap(mrpt::img::cmJET, v.cloud.value[i], r, g, b);
      pc->push_back(v.cloud.x[i], v.cloud.y[i], v.cloud.z[i], r, g, b);
    }
    m_dyn->insert(pc);
  }
  const auto robot = robotPose(v);
  const double zEll = robot ? robot->z() : 0.0;
  for (const auto& m : v.modes)
  {
    if (m.weight < 0.05) continue;
    auto e = mrpt::opengl::CEllipsoid2D::Create();
    e->setCovMatrix(mrpt::math::CMatrixDouble22(m.cov_xy));
    e->setQuantiles(2.0f);
    e->setLocation(m.x, m.y, zEll);
    e->setColor_u8(colours::kEstimate);
    e->setLineWidth(2.0f);
    m_dyn->insert(e);
  }
  if (v.truth)
  {
    auto t = mrpt::opengl::CSphere::Create(0.03f);
    t->setColor_u8(colours::kTruth);
    t->setLocation(v.truth->x(), v.truth->y(), v.truth->z());
    m_dyn->insert(t);
  }
  if (robot && v.hasFeet)
  {
    // the base as an outline between the hips with its heading, the legs, the feet:
    // contact black, swing grey, the touchdown foot white, a probing contact pink
    double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
    for (const auto& f : v.feet)
      x0 = std::min(x0, double(f.position.x)), x1 = std::max(x1, double(f.position.x)),
      y0 = std::min(y0, double(f.position.y)), y1 = std::max(y1, double(f.position.y));
    x0 *= 0.8, x1 *= 0.8, y0 *= 0.6, y1 *= 0.6;
    auto legs = mrpt::opengl::CSetOfLines::Create();
    legs->setColor(0.85, 0.85, 0.9);
    legs->setLineWidth(2.0f);
    auto seg = [&](double ax, double ay, double az, double bx, double by, double bz)
    {
      const auto a = robot->composePoint(mrpt::math::TPoint3D(ax, ay, az));
      const auto b = robot->composePoint(mrpt::math::TPoint3D(bx, by, bz));
      legs->appendLine(a.x, a.y, a.z, b.x, b.y, b.z);
    };
    seg(x0, y0, 0, x1, y0, 0);
    seg(x1, y0, 0, x1, y1, 0);
    seg(x1, y1, 0, x0, y1, 0);
    seg(x0, y1, 0, x0, y0, 0);
    seg(0, 0, 0, x1 + 0.15, 0, 0);  // heading
    for (std::size_t i = 0; i < v.feet.size(); ++i)
    {
      const auto& f = v.feet[i];
      seg(f.position.x * 0.8, f.position.y * 0.6, 0, f.position.x, f.position.y, f.position.z);
      const auto w = robot->composePoint(mrpt::math::TPoint3D(f.position));
      const bool td = int(i) == v.touchdownFoot;
      auto sph = mrpt::opengl::CSphere::Create(f.probe ? 0.045f : (td ? 0.04f : 0.03f));
      if (f.probe)
        sph->setColor(1.0, 0.3, 0.6);
      else if (td)
        sph->setColor(1.0, 1.0, 1.0);
      else if (f.contact)
        sph->setColor(0.0, 0.0, 0.0);
      else
        sph->setColor(0.6, 0.6, 0.6);
      sph->setLocation(w);
      m_dyn->insert(sph);
    }
    m_dyn->insert(legs);
  }
  m_dyn->setVisibility(!m_dyn->empty());
}

TCamera ViewerScene::camera(std::size_t step, bool follow) const
{
  TCamera c;
  const auto robot = m_run.steps.empty()
                         ? std::nullopt
                         : robotPose(m_run.steps[std::min(step, m_run.steps.size() - 1)]);
  if (follow && robot)
  {
    c.x = robot->x(), c.y = robot->y(), c.z = robot->z();
    c.distance = 3.5;
    return c;
  }
  c.x = 0.5 * (m_box[0] + m_box[1]);
  c.y = 0.5 * (m_box[2] + m_box[3]);
  c.z = 0.5 * (m_hLo + m_hHi);
  c.distance = std::max(3.0, 1.3 * std::max(m_box[1] - m_box[0], m_box[3] - m_box[2]));
  return c;
}

void ViewerScene::toCamera(const TCamera& c, mrpt::opengl::CCamera& cam)
{
  cam.setPointingAt(float(c.x), float(c.y), float(c.z));
  cam.setAzimuthDegrees(float(c.azimuth_deg));
  cam.setElevationDegrees(float(c.elevation_deg));
  cam.setZoomDistance(float(c.distance));
}

void ViewerScene::texts(const TViewState& s, double width3d)
{
  auto vp = m_scene->getViewport("main");
  vp->clearTextMessages();
  mrpt::opengl::TFontParams fp;
  fp.vfont_scale = float(std::clamp(width3d / 48, 9.0, 14.0));  // the status line fits
  fp.draw_shadow = true;
  const std::size_t n = m_run.steps.size();
  if (n == 0)
  {
    vp->addTextMessage(s.windowed ? 250 : 8, -22,
                       "waiting for POSE datagrams on " + m_run.options().listen, 0, fp);
    return;
  }
  const std::size_t k = std::min(s.step, n - 1);
  const auto& v = m_run.steps[k];
  std::ostringstream l;
  l << "step " << k << " / " << n - 1 << "   t " << fixed(v.t - m_run.steps.front().t, 2) << " s";
  if (s.windowed)
    l << "   " << (s.playing ? "playing x" + fixed(s.speed, s.speed < 1 ? 2 : 0) : "paused");
  if (s.windowed)
    l << "   h: help";  // the controls' panel shows the camera's mode
  else
    l << "   camera " << (s.follow ? "follows" : "free");
  // in the window: right of its list of control panels (top left)
  vp->addTextMessage(s.windowed ? 250 : 8, -22, l.str(), 0, fp);
  if (!s.help) return;
  mrpt::opengl::TFontParams hp = fp;
  hp.vfont_scale = 11;
  hp.color = mrpt::img::TColorf(1.0f, 1.0f, 0.6f);
  std::size_t id = 1;
  // in the window: below the controls' panel
  double y = s.windowed ? -205 : -50;
  vp->addTextMessage(20, y, "keys", id++, hp);
  for (const auto& [key, what] : keyHelp())
  {
    y -= 15;
    std::string pad(std::max<std::size_t>(1, 20 - key.size()), ' ');
    vp->addTextMessage(20, y, key + pad + what, id++, hp);
  }
}

mrpt::img::CImage ViewerScene::plots(const TViewState& s, int w, int h) const
{
  using mrpt::img::TColor;
  mrpt::img::CImage img(w, h, mrpt::img::CH_RGB);
  img.filledRectangle(0, 0, w - 1, h - 1, TColor(18, 18, 22));
  img.selectTextFont("6x13");
  const std::size_t n = m_run.steps.size();
  if (n == 0) return img;
  const std::size_t k = std::min(s.step, n - 1);
  // the legend
  int y = 8;
  auto legendLine = [&](const TColor& c, const std::string& name)
  {
    img.line(10, y + 6, 34, y + 6, c, 3);
    img.textOut(42, y, name, TColor(230, 230, 230));
    y += 16;
  };
  if (m_run.hasTruth) legendLine(colours::kTruth, "ground truth");
  if (m_run.hasOdometry) legendLine(colours::kOdometry, "odometry");
  if (m_run.hasEstimate) legendLine(colours::kEstimate, "estimate (ellipses: modes, 2 sigma)");
  if (m_run.hasBest) legendLine(colours::kBest, "best particle's trajectory");
  if (m_run.hasParticles)
  {
    for (int i = 0; i < 24; ++i)
    {
      float r, g, b;
      mrpt::img::colormap(mrpt::img::cmJET, float(i) / 23.f, r, g, b);
      img.line(10 + i, y + 2, 10 + i, y + 10,
               TColor(uint8_t(255 * r), uint8_t(255 * g), uint8_t(255 * b)));
    }
    const auto& c = m_run.steps[k].cloud;
    img.textOut(42, y,
                std::string("particles by ") + (c.fromLikelihood ? "step likelihood" : "weight") +
                    " (" + std::to_string(c.total) + ")",
                TColor(230, 230, 230));
    y += 16;
  }
  img.textOut(10, y,
              "map: heights " + fixed(m_hLo, 2) + " (dark) .. " + fixed(m_hHi, 2) + " m (light)",
              TColor(190, 190, 200));
  y += 16;
  if (m_run.hasFeet)
  {
    img.textOut(10, y, "feet: black contact, white touchdown,", TColor(190, 190, 200));
    y += 14;
    img.textOut(10, y, "      grey swing, pink probing", TColor(190, 190, 200));
    y += 14;
  }
  y += 6;

  struct Series
  {
    std::vector<double> v;
    TColor c;
    std::string name;
  };
  auto column = [&](double TStepView::*f)
  {
    std::vector<double> out;
    for (const auto& st : m_run.steps) out.push_back(st.*f);
    return out;
  };
  struct Panel
  {
    std::string title;
    std::vector<Series> series;
  };
  std::vector<Panel> panels;
  if (m_run.hasTruth && m_run.hasEstimate)
    panels.push_back({"error against ground truth [m]",
                      {{m_run.errEstimate, colours::kEstimate, "estimate"},
                       {m_run.errOdometry, colours::kOdometry, "odometry"}}});
  else if (m_run.hasTruth)
    panels.push_back({"odometry error against ground truth [m]",
                      {{m_run.errOdometry, colours::kOdometry, "odometry"}}});
  if (m_run.hasStats)
  {
    panels.push_back({"particles' std [m]",
                      {{column(&TStepView::std_x), TColor(80, 200, 255), "x"},
                       {column(&TStepView::std_y), TColor(255, 170, 60), "y"}}});
    panels.push_back({"effective sample size (normalized)",
                      {{column(&TStepView::ess), TColor(120, 230, 120), "ESS"}}});
    panels.push_back(
        {"particle count", {{column(&TStepView::particles), TColor(230, 230, 120), "N"}}});
  }
  // a live stream has no particle count, a run without ground truth no error
  panels.erase(std::remove_if(panels.begin(), panels.end(),
                              [](const Panel& p)
                              {
                                for (const auto& se : p.series)
                                  for (double x : se.v)
                                    if (std::isfinite(x)) return false;
                                return true;
                              }),
               panels.end());
  const int top = y, bottom = h - 6;
  if (panels.empty())
  {
    img.textOut(10, top + 10, "no filter statistics: give --run DIR or --localize",
                TColor(200, 120, 120));
    return img;
  }
  const int ph = (bottom - top) / int(panels.size());
  for (std::size_t pi = 0; pi < panels.size(); ++pi)
  {
    const auto& p = panels[pi];
    const int y0 = top + int(pi) * ph, x0 = 48, x1 = w - 10;
    const int py0 = y0 + 16, py1 = y0 + ph - 14;
    img.textOut(10, y0, p.title, TColor(230, 230, 230));
    double hi = 0;
    for (const auto& se : p.series)
      for (double x : se.v)
        if (std::isfinite(x)) hi = std::max(hi, x);
    if (hi <= 0) hi = 1;
    img.rectangle(x0, py0, x1, py1, TColor(90, 90, 100));
    img.textOut(4, py0, fixed(hi, hi < 1 ? 3 : (hi < 100 ? 1 : 0)), TColor(170, 170, 180));
    img.textOut(4, py1 - 12, "0", TColor(170, 170, 180));
    auto px = [&](std::size_t i)
    {
      return x0 + int(std::lround(double(x1 - x0) * double(i) /
                                  double(std::max<std::size_t>(1, n - 1))));
    };
    auto py = [&](double val) { return py1 - int(std::lround(double(py1 - py0) * val / hi)); };
    int lx = x0 + 4;
    for (const auto& se : p.series)
    {
      for (std::size_t i = 1; i < se.v.size(); ++i)
        if (std::isfinite(se.v[i - 1]) && std::isfinite(se.v[i]))
          img.line(px(i - 1), py(se.v[i - 1]), px(i), py(se.v[i]), se.c);
      std::string label = se.name;
      if (k < se.v.size() && std::isfinite(se.v[k]))
        label += " " + fixed(se.v[k], se.v[k] < 10 ? 3 : 0);
      img.textOut(lx, py1 + 1, label, se.c);
      lx += 8 * int(label.size()) + 12;
    }
    img.line(px(k), py0, px(k), py1, TColor(255, 60, 60), 1);
  }
  return img;
}

mrpt::img::CImage ViewerScene::classBars(const TStepView& v, int w, int h) const
{
  using mrpt::img::TColor;
  mrpt::img::CImage img(w, h, mrpt::img::CH_RGB);
  img.filledRectangle(0, 0, w - 1, h - 1, TColor(18, 18, 22));
  img.rectangle(0, 0, w - 1, h - 1, TColor(90, 90, 100));
  img.selectTextFont("6x13");
  if (v.classFoot < 0 || v.classProb.empty())
  {
    img.textOut(6, 6, "no class estimate at this step", TColor(200, 200, 200));
    return img;
  }
  const auto best =
      std::size_t(std::max_element(v.classProb.begin(), v.classProb.end()) - v.classProb.begin());
  img.textOut(6, 4,
              std::string(hmcl::obs::footName(std::size_t(v.classFoot))) +
                  " touchdown: " + (best < v.classNames.size() ? v.classNames[best] : "?") + " " +
                  fixed(100 * v.classProb[best], 0) + " %",
              TColor(240, 240, 240));
  const int rows = int(v.classProb.size());
  const int y0 = 20, rh = std::max(6, (h - y0 - 4) / std::max(1, rows));
  const int bx0 = 70, bx1 = w - 8;
  for (int i = 0; i < rows; ++i)
  {
    const std::string name =
        std::size_t(i) < v.classNames.size() ? v.classNames[std::size_t(i)] : "?";
    TColor c(150, 150, 150);
    for (const auto& [cn, cc] : m_classColours)
      if (cn == name) c = cc;
    const int y = y0 + i * rh;
    img.textOut(6, y + std::max(0, rh / 2 - 7), name.substr(0, 10), TColor(220, 220, 220));
    const int len = int(
        std::lround(double(bx1 - bx0) * std::clamp(double(v.classProb[std::size_t(i)]), 0.0, 1.0)));
    img.filledRectangle(bx0, y + 1, bx0 + std::max(1, len), y + rh - 2, c);
  }
  return img;
}

}  // namespace hmcl::viewer
