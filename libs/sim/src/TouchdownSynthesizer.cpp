// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/common/ini.h>
#include <hmcl/sim/TouchdownSynthesizer.h>
#include <mrpt/system/filesystem.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>
#include <stdexcept>

namespace hmcl::sim
{
double TMaterial::staticSinkage(double load) const
{
  if (stiffness <= 0 || load <= 0) return 0;
  if (hardening <= 0) return load / stiffness;
  return (std::sqrt(1 + 4 * hardening * load / stiffness) - 1) / (2 * hardening);
}

TouchdownSynthesizer::TouchdownSynthesizer(const mrpt::config::CConfigFileBase& c, double rateHz)
    : m_rate(rateHz)
{
  using hmcl::common::readDoubleInRange;
  hmcl::common::checkKnownKeys(c, "Materials", {"names", "variation"});
  hmcl::common::requireKey(c, "Materials", "names");
  m_variation = readDoubleInRange(c, "Materials", "variation", m_variation, 0, 0.9);
  std::istringstream names(c.read_string("Materials", "names", ""));
  for (std::string n; names >> n;)
  {
    if (!c.sectionExists(n))
      throw std::runtime_error("file " + hmcl::common::configFileName(c) + ": no section [" + n +
                               "] for material '" + n + "'");
    // every key of a material section: its field and its valid range
    struct Key
    {
      const char* name;
      double TMaterial::*field;
      double lo, hi;
    };
    static const Key kKeys[] = {{"stiffness", &TMaterial::stiffness, 100, 1e8},
                                {"damping", &TMaterial::damping, 0, 1e6},
                                {"hardening", &TMaterial::hardening, 0, 1e4},
                                {"plastic", &TMaterial::plastic, 0, 1},
                                {"friction", &TMaterial::friction, 0, 3},
                                {"texture_amp", &TMaterial::texture_amp, 0, 1e3},
                                {"texture_hz", &TMaterial::texture_hz, 0, 1e4},
                                {"grain_amp", &TMaterial::grain_amp, 0, 1e3},
                                {"grain_rate", &TMaterial::grain_rate, 0, 1e4},
                                {"ring_amp", &TMaterial::ring_amp, 0, 1e3},
                                {"ring_hz", &TMaterial::ring_hz, 0, 1e4},
                                {"slip_prob", &TMaterial::slip_prob, 0, 1},
                                {"slip_max", &TMaterial::slip_max, 0, 0.5}};
    std::set<std::string> known;
    for (const auto& k : kKeys) known.insert(k.name);
    hmcl::common::checkKnownKeys(c, n, known);
    TMaterial m;
    m.name = n;
    for (const auto& k : kKeys)
      m.*k.field = readDoubleInRange(c, n, k.name, m.*k.field, k.lo, k.hi);
    m_materials.push_back(m);
  }
  if (m_materials.size() < 2)
    throw std::runtime_error("file " + hmcl::common::configFileName(c) +
                             ", section [Materials]: 'names' needs at least two materials");
}

TTouchdownConditions TouchdownSynthesizer::drawConditions(mrpt::random::CRandomGenerator& g) const
{
  TTouchdownConditions c;
  c.load = g.drawUniform(60.0, 110.0);
  c.speed = g.drawUniform(0.1, 0.35);
  c.slide = 0.05 * g.drawGaussian1D_normalized();
  c.slope_rad = g.drawUniform(-12.0, 12.0) * M_PI / 180;
  c.duration = g.drawUniform(0.25, 1.5);
  c.cop_x = 0.01 * g.drawGaussian1D_normalized();
  c.cop_y = 0.01 * g.drawGaussian1D_normalized();
  return c;
}

std::vector<hmcl::obs::TFTSample> TouchdownSynthesizer::synthesize(
    std::size_t mi, const TTouchdownConditions& c, mrpt::random::CRandomGenerator& g) const
{
  const TMaterial& base = m_materials.at(mi);
  auto vary = [&](double v) { return v * (1.0 + m_variation * g.drawUniform(-1.0, 1.0)); };
  const double k = vary(base.stiffness), cd = vary(base.damping), hard = vary(base.hardening);
  const double plastic = std::min(0.95, vary(base.plastic)), mu = vary(base.friction);
  const double tA = vary(base.texture_amp), tF = vary(base.texture_hz);
  const double gA = vary(base.grain_amp), gR = vary(base.grain_rate);
  const double rA = vary(base.ring_amp), rF = vary(base.ring_hz);
  const double m = 2.5;  // effective foot + shank mass [kg]
  const std::size_t L = std::max<std::size_t>(8, std::size_t(c.duration * m_rate));
  const int sub = 20;
  const double dt = 1.0 / (m_rate * sub), tLoad = 0.3 * c.duration;
  double d = 0, dv = c.speed, dPlastic = 0, slide = c.slide, xt = 0, grain = 0, ringPh = 0;
  const double phase = g.drawUniform(0.0, 2 * M_PI);
  // sensor bias per step and noise
  const double bF[3] = {1.0 * g.drawGaussian1D_normalized(), 1.0 * g.drawGaussian1D_normalized(),
                        1.5 * g.drawGaussian1D_normalized()};
  const double bT[3] = {0.05 * g.drawGaussian1D_normalized(), 0.05 * g.drawGaussian1D_normalized(),
                        0.02 * g.drawGaussian1D_normalized()};
  std::vector<hmcl::obs::TFTSample> out(L);
  double t = 0, fz = 0, ft = 0;
  for (std::size_t i = 0; i < L; ++i)
  {
    for (int s = 0; s < sub; ++s, t += dt)
    {
      // leg pushes with the load, smoothly transferred; the contact resists elastically
      // (hardening with depth), viscously, and keeps a plastic share of the penetration.
      const double u = std::min(1.0, t / tLoad);
      const double push = c.load * u * u * (3 - 2 * u);
      const double e = std::max(0.0, d - dPlastic);
      fz = d > 0 ? std::max(0.0, k * e * (1 + hard * e) + cd * dv) : 0.0;
      if (dv > 0 && plastic > 0) dPlastic += plastic * dv * dt;
      dv += (push - fz) / m * dt;
      d += dv * dt;
      // tangential: a sliding foot is braked by friction, then sticks (spring-like)
      const double fmax = mu * fz;
      if (std::abs(slide) > 1e-4)
      {
        const double fr = -std::copysign(std::min(fmax, m * std::abs(slide) / dt), slide);
        slide += fr / m * dt;
        ft = fr;
        xt += slide * dt;
      }
      else
        ft = std::clamp(-0.5 * k * xt, -fmax, fmax);
      grain *= std::exp(-dt * 60.0);  // granular impulses decay in ~15 ms
      if (gR > 0 && g.drawUniform(0.0, 1.0) < gR * dt) grain += gA * g.drawGaussian1D_normalized();
      ringPh += 2 * M_PI * rF * dt;
    }
    const double load = fz / std::max(1.0, c.load);
    const double tex = tA * load * std::sin(2 * M_PI * tF * t + phase);
    const double ring = rA * c.speed / 0.2 * std::exp(-t / 0.03) * std::sin(ringPh);
    const double fzm = fz + ring + grain;
    // the slope tilts the contact force in the sensor frame
    const double cs = std::cos(c.slope_rad), sn = std::sin(c.slope_rad);
    const double Fx = ft + tex, Fy = fzm * sn + 0.5 * tex, Fz = fzm * cs;
    auto& o = out[i];
    o[0] = float(Fx + bF[0] + 0.3 * g.drawGaussian1D_normalized());
    o[1] = float(Fy + bF[1] + 0.3 * g.drawGaussian1D_normalized());
    o[2] = float(Fz + bF[2] + 0.3 * g.drawGaussian1D_normalized());
    // centre of pressure offsets, rolling into soft ground as it sinks
    const double cx = c.cop_x + 0.3 * dPlastic, cy = c.cop_y;
    o[3] = float(cy * Fz + bT[0] + 0.01 * g.drawGaussian1D_normalized());
    o[4] = float(-cx * Fz + bT[1] + 0.01 * g.drawGaussian1D_normalized());
    o[5] = float(0.01 * ft + bT[2] + 0.005 * g.drawGaussian1D_normalized());
  }
  return out;
}

void write_touchdown_dataset(const TouchdownSynthesizer& s, std::size_t n, uint32_t seed,
                             const std::string& outDir)
{
  std::error_code ec;
  std::filesystem::create_directories(outDir + "/samples", ec);
  if (!mrpt::system::directoryExists(outDir + "/samples"))
    throw std::runtime_error("cannot create '" + outDir + "/samples'");
  std::ofstream idx(outDir + "/index.csv");
  if (!idx) throw std::runtime_error("cannot write '" + outDir + "/index.csv'");
  idx << "file,label,rate_hz,group\n";
  mrpt::random::CRandomGenerator g(seed * 2654435761u + 21u);
  const std::size_t M = s.materials().size();
  for (std::size_t i = 0; i < n; ++i)
  {
    const std::size_t m = i % M;  // balanced classes
    const auto sig = s.synthesize(m, s.drawConditions(g), g);
    std::ostringstream name;
    name << "samples/" << std::setw(6) << std::setfill('0') << i << ".csv";
    std::ofstream f(outDir + "/" + name.str());
    f << "fx,fy,fz,tx,ty,tz\n" << std::setprecision(5);
    for (const auto& r : sig)
      f << r[0] << "," << r[1] << "," << r[2] << "," << r[3] << "," << r[4] << "," << r[5] << "\n";
    if (!f) throw std::runtime_error("cannot write '" + outDir + "/" + name.str() + "'");
    idx << name.str() << "," << s.materials()[m].name << "," << s.rateHz() << ",session"
        << (i / (100 * M)) << "\n";
  }
}

}  // namespace hmcl::sim
