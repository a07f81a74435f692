// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/sim/TerrainCourse.h>
#include <mrpt/random/RandomGenerators.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace hmcl::sim
{
namespace
{
/** Even-odd rule. */
bool insidePolygon(const std::vector<double>& px, const std::vector<double>& py, double x, double y)
{
  bool in = false;
  for (std::size_t i = 0, j = px.size() - 1; i < px.size(); j = i++)
  {
    if (((py[i] > y) != (py[j] > y)) &&
        (x < (px[j] - px[i]) * (y - py[i]) / (py[j] - py[i]) + px[i]))
      in = !in;
  }
  return in;
}
}  // namespace

bool TerrainCourse::Primitive::inside(double x, double y) const
{
  if (x < x0 || x > x1 || y < y0 || y > y1) return false;
  return kind != Kind::Polygon || insidePolygon(px, py, x, y);
}

double TerrainCourse::Primitive::value(double x) const
{
  if (kind == Kind::Ramp) return z0 + (x - x0) / (x1 - x0) * (z1 - z0);
  return z0;
}

double TerrainCourse::height(double x, double y) const
{
  double h = 0;
  for (const auto& p : m_prims)
  {
    if (!p.inside(x, y)) continue;
    h = p.add ? h + p.value(x) : p.value(x);
  }
  return h;
}

double TerrainCourse::roughness(double x, double y, double r) const
{
  double lo = 1e9, hi = -1e9;
  for (int i = -2; i <= 2; ++i)
    for (int j = -2; j <= 2; ++j)
    {
      if (i * i + j * j > 4) continue;
      const double h = height(x + r * i / 2.0, y + r * j / 2.0);
      lo = std::min(lo, h);
      hi = std::max(hi, h);
    }
  return hi - lo;
}

const TerrainCourse::Region* TerrainCourse::region(const std::string& name) const
{
  for (const auto& r : regions)
    if (r.name == name) return &r;
  return nullptr;
}

TerrainCourse TerrainCourse::load(const std::string& file)
{
  std::ifstream f(file);
  if (!f) throw std::runtime_error("cannot open course file '" + file + "'");
  std::stringstream ss;
  ss << f.rdbuf();
  return parse(ss.str(), file);
}

TerrainCourse TerrainCourse::parse(const std::string& text, const std::string& origin)
{
  TerrainCourse c;
  std::istringstream in(text);
  std::string line;
  std::size_t n = 0;
  bool haveBounds = false;
  while (std::getline(in, line))
  {
    ++n;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream s(line);
    std::string kw;
    if (!(s >> kw)) continue;
    const std::string where = origin + ":" + std::to_string(n) + ": ";
    auto nums = [&](std::size_t count)
    {
      std::vector<double> v;
      double x;
      while (s >> x) v.push_back(x);
      if (!s.eof()) throw std::runtime_error(where + "'" + kw + "': expected numbers");
      if (count && v.size() != count)
        throw std::runtime_error(where + "'" + kw + "' takes " + std::to_string(count) +
                                 " numbers, got " + std::to_string(v.size()));
      return v;
    };
    auto checkBox = [&](double a, double b, double cc, double d)
    {
      if (!(a < b) || !(cc < d)) throw std::runtime_error(where + "empty box (need min < max)");
    };
    if (kw == "bounds")
    {
      const auto v = nums(4);
      checkBox(v[0], v[1], v[2], v[3]);
      c.x_min = v[0], c.x_max = v[1], c.y_min = v[2], c.y_max = v[3];
      haveBounds = true;
    }
    else if (kw == "resolution")
    {
      const auto v = nums(1);
      if (!(v[0] > 0)) throw std::runtime_error(where + "resolution must be > 0");
      c.resolution = v[0];
    }
    else if (kw == "region")
    {
      Region r;
      if (!(s >> r.name)) throw std::runtime_error(where + "region needs a name");
      const auto v = nums(4);
      checkBox(v[0], v[1], v[2], v[3]);
      r.x_min = v[0], r.x_max = v[1], r.y_min = v[2], r.y_max = v[3];
      c.regions.push_back(r);
    }
    else if (kw == "walk")
    {
      const auto v = nums(0);
      if (v.size() < 4 || v.size() % 2)
        throw std::runtime_error(where + "'walk' takes at least 2 x y pairs");
      c.walk.clear();
      for (std::size_t i = 0; i < v.size(); i += 2) c.walk.push_back({v[i], v[i + 1]});
    }
    else if (kw == "ramp")
    {
      const auto v = nums(6);
      checkBox(v[0], v[1], v[2], v[3]);
      c.m_prims.push_back({Kind::Ramp, false, v[0], v[1], v[2], v[3], v[4], v[5], {}, {}});
    }
    else if (kw == "box" || kw == "addbox")
    {
      const auto v = nums(5);
      checkBox(v[0], v[1], v[2], v[3]);
      c.m_prims.push_back({Kind::Box, kw == "addbox", v[0], v[1], v[2], v[3], v[4], v[4], {}, {}});
    }
    else if (kw == "polygon" || kw == "addpolygon")
    {
      const auto v = nums(0);
      if (v.size() < 7 || v.size() % 2 == 0)
        throw std::runtime_error(where + "'" + kw + "' takes a height and at least 3 x y pairs");
      Primitive p{Kind::Polygon, kw == "addpolygon", 1e9, -1e9, 1e9, -1e9, v[0], v[0], {}, {}};
      for (std::size_t i = 1; i < v.size(); i += 2)
      {
        p.px.push_back(v[i]);
        p.py.push_back(v[i + 1]);
        p.x0 = std::min(p.x0, v[i]), p.x1 = std::max(p.x1, v[i]);
        p.y0 = std::min(p.y0, v[i + 1]), p.y1 = std::max(p.y1, v[i + 1]);
      }
      c.m_prims.push_back(p);
    }
    else if (kw == "classes")
    {
      if (!c.m_classes.empty()) throw std::runtime_error(where + "'classes' given twice");
      for (std::string name; s >> name;)
      {
        if (std::find(c.m_classes.begin(), c.m_classes.end(), name) != c.m_classes.end())
          throw std::runtime_error(where + "class '" + name + "' listed twice");
        c.m_classes.push_back(name);
      }
      if (c.m_classes.size() < 2 || c.m_classes.size() > 250)
        throw std::runtime_error(where + "'classes' needs 2 to 250 names");
    }
    else if (kw == "colors")
    {
      if (c.m_classes.empty()) throw std::runtime_error(where + "'colors' must follow 'classes'");
      for (std::string h; s >> h;)
      {
        if (h.size() != 6 || h.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos)
          throw std::runtime_error(where + "colour '" + h + "' is not a hex RGB like ff8000");
        c.m_colors.push_back(h);
      }
      if (c.m_colors.size() != c.m_classes.size())
        throw std::runtime_error(where + "'colors' needs one colour per class (" +
                                 std::to_string(c.m_classes.size()) + ")");
    }
    else if (kw == "material")
    {
      std::string name;
      if (!(s >> name)) throw std::runtime_error(where + "'material' needs a class name");
      const auto it = std::find(c.m_classes.begin(), c.m_classes.end(), name);
      if (it == c.m_classes.end())
        throw std::runtime_error(where + "material '" + name +
                                 "' is not in the 'classes' line (which must come first)");
      MaterialBox b{int(it - c.m_classes.begin()), -1e18, 1e18, -1e18, 1e18, {}, {}};
      std::string rest;
      std::getline(s, rest);
      std::istringstream r(rest);
      std::string first;
      const bool polygon = (r >> first) && first == "polygon";
      if (!polygon) r = std::istringstream(rest);
      std::vector<double> v;
      for (double x; r >> x;) v.push_back(x);
      if (!r.eof())
        throw std::runtime_error(where + "'material': expected numbers or 'polygon' and numbers");
      if (polygon)
      {
        if (v.size() < 6 || v.size() % 2)
          throw std::runtime_error(where + "'material NAME polygon' takes at least 3 x y pairs");
        b.x0 = b.y0 = 1e18, b.x1 = b.y1 = -1e18;
        for (std::size_t i = 0; i < v.size(); i += 2)
        {
          b.px.push_back(v[i]), b.py.push_back(v[i + 1]);
          b.x0 = std::min(b.x0, v[i]), b.x1 = std::max(b.x1, v[i]);
          b.y0 = std::min(b.y0, v[i + 1]), b.y1 = std::max(b.y1, v[i + 1]);
        }
      }
      else if (v.size() == 4)
      {
        checkBox(v[0], v[1], v[2], v[3]);
        b.x0 = v[0], b.x1 = v[1], b.y0 = v[2], b.y1 = v[3];
      }
      else if (!v.empty())
        throw std::runtime_error(where +
                                 "'material NAME' takes no numbers, xmin xmax ymin ymax, or "
                                 "polygon x1 y1 x2 y2 x3 y3 ...");
      c.m_materials.push_back(b);
    }
    else
      throw std::runtime_error(where + "unknown primitive '" + kw + "'");
  }
  if (!haveBounds) throw std::runtime_error(origin + ": missing 'bounds' line");
  if (!c.m_classes.empty() && c.m_materials.empty())
    throw std::runtime_error(origin + ": 'classes' given but no 'material' line");
  return c;
}

int TerrainCourse::materialAt(double x, double y) const
{
  int cls = -1;
  for (const auto& b : m_materials)
    if (b.px.empty() ? (x >= b.x0 && x < b.x1 && y >= b.y0 && y < b.y1)
                     : insidePolygon(b.px, b.py, x, y))
      cls = b.cls;
  return cls;
}

SurveyRegistration::SurveyRegistration(const TSurveyErrors& e, mrpt::random::CRandomGenerator& rng,
                                       double cx, double cy)
    : m_cx(cx), m_cy(cy)
{
  if (e.registration_xy <= 0 && e.registration_yaw_deg <= 0) return;
  m_identity = false;
  m_ox = e.registration_xy * rng.drawGaussian1D_normalized();
  m_oy = e.registration_xy * rng.drawGaussian1D_normalized();
  const double yaw = e.registration_yaw_deg * M_PI / 180 * rng.drawGaussian1D_normalized();
  m_c = std::cos(yaw), m_s = std::sin(yaw);
}

void SurveyRegistration::toWorld(double& x, double& y) const
{
  if (m_identity) return;
  const double dx = x - m_cx, dy = y - m_cy;
  x = m_cx + m_c * dx - m_s * dy + m_ox;
  y = m_cy + m_s * dx + m_c * dy + m_oy;
}

void SurveyRegistration::toMap(double& x, double& y) const
{
  if (m_identity) return;
  const double dx = x - m_cx - m_ox, dy = y - m_cy - m_oy;
  x = m_cx + (m_c * dx + m_s * dy);
  y = m_cy + (-m_s * dx + m_c * dy);
}

namespace
{
/** The survey errors' own random stream (the per-cell noise keeps the survey seed's). */
uint32_t errorSeed(uint32_t seed)
{
  return seed * 2654435761u + 0xE7707u;
}
}  // namespace

std::vector<uint8_t> TerrainCourse::classSurvey(const TSurveyErrors& e, uint32_t seed) const
{
  const auto nx = std::size_t(std::floor((x_max - x_min) / resolution)) + 1;
  const auto ny = std::size_t(std::floor((y_max - y_min) / resolution)) + 1;
  mrpt::random::CRandomGenerator rng(errorSeed(seed));
  const SurveyRegistration reg(e, rng, 0.5 * (x_min + x_max), 0.5 * (y_min + y_max));
  // the labels' own offset (boundaries drawn a little off), after the survey's
  double sx = 0, sy = 0;
  if (e.class_shift > 0)
  {
    sx = e.class_shift * rng.drawGaussian1D_normalized();
    sy = e.class_shift * rng.drawGaussian1D_normalized();
  }
  std::vector<uint8_t> out(nx * ny, 255);
  for (std::size_t iy = 0; iy < ny; ++iy)
    for (std::size_t ix = 0; ix < nx; ++ix)
    {
      double x = x_min + double(ix) * resolution, y = y_min + double(iy) * resolution;
      reg.toWorld(x, y);
      const int c = materialAt(x + sx, y + sy);
      if (c >= 0) out[iy * nx + ix] = uint8_t(c);
    }
  if (e.class_mislabel_share > 0 && m_classes.size() > 1)
    for (auto& c : out)
      if (c != 255 && rng.drawUniform(0.0, 1.0) < e.class_mislabel_share)
        c = uint8_t((c + 1 + rng.drawUniform32bit() % (m_classes.size() - 1)) % m_classes.size());
  return out;
}

hmcl::maps::CElevationGridMap TerrainCourse::survey(double noise_std, uint32_t seed,
                                                    const TSurveyErrors& e) const
{
  const auto nx = std::size_t(std::floor((x_max - x_min) / resolution)) + 1;
  const auto ny = std::size_t(std::floor((y_max - y_min) / resolution)) + 1;
  hmcl::maps::CElevationGridMap m(x_min, y_min, resolution, nx, ny);
  mrpt::random::CRandomGenerator rng(seed);
  mrpt::random::CRandomGenerator erng(errorSeed(seed));
  const SurveyRegistration reg(e, erng, 0.5 * (x_min + x_max), 0.5 * (y_min + y_max));
  for (std::size_t iy = 0; iy < ny; ++iy)
    for (std::size_t ix = 0; ix < nx; ++ix)
    {
      double x = x_min + double(ix) * resolution, y = y_min + double(iy) * resolution;
      reg.toWorld(x, y);
      m.cell(ix, iy) =
          static_cast<float>(height(x, y) + noise_std * rng.drawGaussian1D_normalized());
    }
  if (e.edge_smoothing > 0)
  {
    // a scanner's footprint straddles a step edge: cells next to one are the 3x3 mean
    const auto raw = m;
    for (std::size_t iy = 1; iy + 1 < ny; ++iy)
      for (std::size_t ix = 1; ix + 1 < nx; ++ix)
      {
        double sum = 0, jump = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
          {
            const double v = raw.cell(ix + std::size_t(dx), iy + std::size_t(dy));
            sum += v;
            jump = std::max(jump, std::abs(v - raw.cell(ix, iy)));
          }
        if (jump > e.edge_step) m.cell(ix, iy) = float(sum / 9);
      }
  }
  if (e.outlier_share > 0)
    for (std::size_t iy = 0; iy < ny; ++iy)
      for (std::size_t ix = 0; ix < nx; ++ix)
        if (erng.drawUniform(0.0, 1.0) < e.outlier_share)
          m.cell(ix, iy) += float(e.outlier_std * erng.drawGaussian1D_normalized());
  return m;
}

hmcl::maps::CTerrainClassGridMap TerrainCourse::classMap(
    const hmcl::maps::CElevationGridMap& heights, const std::vector<uint8_t>& cls) const
{
  hmcl::maps::CTerrainClassGridMap cm(heights.xMin(), heights.yMin(), heights.resolution(),
                                      heights.sizeX(), heights.sizeY(), m_classes);
  cm.setElevation(heights);
  if (!m_colors.empty())
  {
    std::vector<std::array<uint8_t, 3>> cols;
    for (const auto& h : m_colors)
      cols.push_back(hmcl::maps::CTerrainClassGridMap::parseColor(h, "course colors"));
    cm.setColors(cols);
  }
  cm.setClassLayer(cls);
  return cm;
}

mrpt::maps::CSimplePointsMap TerrainCourse::scan(const TScanOptions& o, uint32_t seed,
                                                 const TSurveyErrors& e) const
{
  if (o.stations < 1 || o.stations > 8)
    throw std::invalid_argument("scan: 1 to 8 stations (the corners, then the sides' middles)");
  if (!(o.angular_step_deg > 0) || !(o.max_range > 0))
    throw std::invalid_argument("scan: angular step and range must be > 0");
  // the terrain on a 5 mm raster, marched by the beams (exact heights per sample would
  // cost the primitives' loop per step)
  const double rr = 0.005;
  const auto rx = std::size_t(std::ceil((x_max - x_min) / rr)) + 1;
  const auto ry = std::size_t(std::ceil((y_max - y_min) / rr)) + 1;
  std::vector<float> H(rx * ry);
  float hmax = -1e9f;
  for (std::size_t j = 0; j < ry; ++j)
    for (std::size_t i = 0; i < rx; ++i)
    {
      H[j * rx + i] = float(height(x_min + double(i) * rr, y_min + double(j) * rr));
      hmax = std::max(hmax, H[j * rx + i]);
    }
  const auto terrain = [&](double x, double y, double& h)
  {
    const double u = (x - x_min) / rr, v = (y - y_min) / rr;
    if (!(u >= 0 && v >= 0 && u < double(rx - 1) && v < double(ry - 1))) return false;
    const auto i = std::size_t(u), j = std::size_t(v);
    const double a = u - double(i), b = v - double(j);
    const float* r0 = &H[j * rx + i];
    h = (1 - b) * ((1 - a) * r0[0] + a * r0[1]) + b * ((1 - a) * r0[rx] + a * r0[rx + 1]);
    return true;
  };
  mrpt::random::CRandomGenerator rng(seed * 2654435761u + 17u);
  mrpt::random::CRandomGenerator erng(errorSeed(seed));
  const SurveyRegistration reg(e, erng, 0.5 * (x_min + x_max), 0.5 * (y_min + y_max));
  const double xl = x_min + o.inset, xh = x_max - o.inset, yl = y_min + o.inset,
               yh = y_max - o.inset, xm = 0.5 * (xl + xh), ym = 0.5 * (yl + yh);
  // the corners, then the middles of the sides along x, then of those along y
  const double cx[8] = {xl, xh, xh, xl, xm, xm, xl, xh};
  const double cy[8] = {yl, yl, yh, yh, yl, yh, ym, ym};
  const double step = o.angular_step_deg * M_PI / 180;
  mrpt::maps::CSimplePointsMap cloud;
  for (int st = 0; st < o.stations; ++st)
  {
    const double sx = cx[st], sy = cy[st], sz = height(sx, sy) + o.head_height;
    for (double az = 0; az < 2 * M_PI - 1e-12; az += step)
    {
      const double ca = std::cos(az), sa = std::sin(az);
      // elevations from steeply down to nearly level, where the beams reach max_range
      for (double el = -80 * M_PI / 180; el < -0.5 * M_PI / 180; el += step)
      {
        const double ce = std::cos(el), se = std::sin(el);
        // march from where the beam descends below the highest terrain, in 5 mm steps
        double t = std::max(0.0, (sz - double(hmax)) / -se), hit = -1, h;
        for (; t < o.max_range; t += rr)
        {
          if (!terrain(sx + t * ce * ca, sy + t * ce * sa, h)) break;
          if (sz + t * se <= h)
          {
            double lo = t - rr, hi = t;  // refine the crossing
            for (int k = 0; k < 8; ++k)
            {
              const double m = 0.5 * (lo + hi);
              double hm = h;
              terrain(sx + m * ce * ca, sy + m * ce * sa, hm);
              (sz + m * se <= hm ? hi : lo) = m;
            }
            hit = hi;
            break;
          }
        }
        if (hit < 0) continue;
        double range = hit + o.range_noise * rng.drawGaussian1D_normalized();
        if (rng.drawUniform(0.0, 1.0) < o.outlier_share)
          range += rng.drawUniform(-o.outlier_range, o.outlier_range);
        double px = sx + range * ce * ca, py = sy + range * ce * sa;
        const double pz = sz + range * se;
        reg.toMap(px, py);
        cloud.insertPointFast(float(px), float(py), float(pz));
      }
    }
  }
  return cloud;
}

}  // namespace hmcl::sim
