// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/apps/snapshot.h>
#include <mrpt/img/CImage.h>
#include <mrpt/img/color_maps.h>
#include <mrpt/opengl/CFBORender.h>
#include <mrpt/opengl/COpenGLScene.h>
#include <mrpt/opengl/CPointCloudColoured.h>
#include <mrpt/opengl/CSetOfObjects.h>
#include <mrpt/opengl/CSphere.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace hmcl::apps
{
void render_snapshot(const std::string& png, const mrpt::maps::CMetricMap& map,
                     const hmcl::pf::CHapticPF& pdf, const mrpt::obs::CSensoryFrame& sf,
                     const mrpt::poses::CPose3D* truth, const std::string& title)
{
  mrpt::opengl::COpenGLScene scene;
  auto mapObj = mrpt::opengl::CSetOfObjects::Create();
  map.getVisualizationInto(*mapObj);
  scene.insert(mapObj);

  std::vector<double> l;
  l.reserve(pdf.size());
  double mx = 0, my = 0, mz = 0;
  for (std::size_t i = 0; i < pdf.size(); ++i)
  {
    const auto p = pdf.pose(i);
    l.push_back(pdf.observationLogLikelihood(sf, p));
    mx += p.x(), my += p.y(), mz += p.z();
  }
  const double n = double(std::max<std::size_t>(1, pdf.size()));
  mx /= n, my /= n, mz /= n;
  const auto [lo, hi] = std::minmax_element(l.begin(), l.end());
  const double span = l.empty() ? 1.0 : std::max(1e-9, *hi - *lo);
  auto cloud = mrpt::opengl::CPointCloudColoured::Create();
  cloud->setPointSize(4.0f);
  for (std::size_t i = 0; i < pdf.size(); ++i)
  {
    float r, g, b;
    mrpt::img::colormap(mrpt::img::cmJET, float((l[i] - *lo) / span), r, g, b);
    const auto q = pdf.pose(i);
    cloud->push_back(float(q.x()), float(q.y()), float(q.z()), r, g, b);
  }
  scene.insert(cloud);
  if (truth)
  {
    auto s = mrpt::opengl::CSphere::Create(0.02f);
    s->setColor(0.0, 0.8, 0.0);
    s->setLocation(truth->x(), truth->y(), truth->z());
    scene.insert(s);
  }
  mrpt::opengl::CFBORender render(800, 600);
  auto& cam = render.getCamera(scene);
  cam.setPointingAt(float(mx), float(my), float(mz));
  cam.setZoomDistance(2.2f);
  cam.setAzimuthDegrees(200.0f);
  cam.setElevationDegrees(45.0f);
  mrpt::img::CImage img;
  render.render_RGB(scene, img);
  img.textOut(8, 8, title, mrpt::img::TColor(255, 255, 255));
  if (!img.saveToFile(png)) throw std::runtime_error("cannot write snapshot '" + png + "'");
}
}  // namespace hmcl::apps
