// SPDX-License-Identifier: BSD-3-Clause
#include "map_seeds.h"

#include <hmcl/common/ini.h>
#include <hmcl/maps/load_maps.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/maps/CSimplePointsMap.h>
#include <mrpt/serialization/CArchive.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace hmcl::fuzz
{
namespace
{
template <class M>
std::shared_ptr<M> committedMap(const std::string& ini)
{
  const hmcl::common::IniFile cfg(std::string(HMCL_SOURCE_DIR) + "/" + ini);
  auto m = hmcl::maps::load_maps(cfg)->mapByClass<M>();
  if (!m) fail("no map of the expected class in " + ini);
  return m;
}

std::string readAll(const std::filesystem::path& p)
{
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
}  // namespace

hmcl::maps::CElevationGridMap smallElevationMap()
{
  const auto big =
      committedMap<hmcl::maps::CElevationGridMap>("maps/exp1/survey/map_elevation.ini");
  const std::size_t x0 = 200, y0 = 190, nx = 24, ny = 20;  // across the course's ramp
  hmcl::maps::CElevationGridMap m(big->xMin() + double(x0) * big->resolution(),
                                  big->yMin() + double(y0) * big->resolution(), big->resolution(),
                                  nx, ny);
  for (std::size_t iy = 0; iy < ny; ++iy)
    for (std::size_t ix = 0; ix < nx; ++ix) m.cell(ix, iy) = big->cell(x0 + ix, y0 + iy);
  for (std::size_t ix = 3; ix < 6; ++ix)
    m.cell(ix, 2) = hmcl::maps::CElevationGridMap::unknownHeight();
  return m;
}

hmcl::maps::CTerrainClassGridMap smallClassMap()
{
  hmcl::common::IniFile cfg(std::string(HMCL_SOURCE_DIR) + "/config_ini/exp3_hlgc.ini");
  const auto big = hmcl::maps::load_maps(cfg)->mapByClass<hmcl::maps::CTerrainClassGridMap>();
  if (!big) fail("no class map in config_ini/exp3_hlgc.ini");
  const std::size_t x0 = 40, y0 = 40, nx = 24, ny = 20;  // across tile borders
  hmcl::maps::CTerrainClassGridMap m(big->xMin() + double(x0) * big->resolution(),
                                     big->yMin() + double(y0) * big->resolution(),
                                     big->resolution(), nx, ny, big->classes(), 0);
  std::vector<uint8_t> cls(nx * ny);
  for (std::size_t iy = 0; iy < ny; ++iy)
    for (std::size_t ix = 0; ix < nx; ++ix)
    {
      m.cell(ix, iy) = big->cell(x0 + ix, y0 + iy);
      cls[iy * nx + ix] = big->classCell(x0 + ix, y0 + iy);
    }
  m.setClassLayer(cls);
  return m;
}

std::vector<Seed> cloudFiles()
{
  std::istringstream room(sourceFile("maps/exp2/map_room.txt"));
  std::vector<std::array<float, 3>> pts;
  std::string text = "# x y z [m]\n";
  std::string line;
  for (std::size_t n = 0; n < 3000 && std::getline(room, line); ++n)
  {
    if (n % 20) continue;  // every 20th point: a sparse cover of the walls
    std::istringstream l(line);
    std::array<float, 3> p;
    if (!(l >> p[0] >> p[1] >> p[2])) fail("unexpected line in map_room.txt: " + line);
    pts.push_back(p);
    text += line + "\n";
  }
  std::string csv = text;
  for (auto& c : csv)
    if (c == ' ') c = ',';
  const auto header = [&](const char* format)
  {
    return std::string("ply\nformat ") + format +
           " 1.0\ncomment haptic-mcl fuzz seed\nelement vertex " + std::to_string(pts.size()) +
           "\nproperty float x\nproperty float y\nproperty float z\nelement face 1\n"
           "property list uchar int vertex_indices\nend_header\n";
  };
  std::string ascii = header("ascii");
  for (const auto& p : pts)
    ascii += std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]) + "\n";
  ascii += "3 0 1 2\n";
  const auto binary = [&](bool big)
  {
    std::string b = header(big ? "binary_big_endian" : "binary_little_endian");
    const auto put = [&](const void* v, std::size_t n)
    {
      char tmp[8];
      std::memcpy(tmp, v, n);
      if (big) std::reverse(tmp, tmp + n);
      b.append(tmp, n);
    };
    for (const auto& p : pts)
      for (float v : p) put(&v, 4);
    b.push_back(char(3));
    for (int32_t i : {0, 1, 2}) put(&i, 4);
    return b;
  };
  mrpt::maps::CSimplePointsMap m;
  for (const auto& p : pts) m.insertPointFast(p[0], p[1], p[2]);
  mrpt::io::CMemoryStream ms;
  mrpt::serialization::archiveFrom(ms) << m;
  const std::string bin(static_cast<const char*>(ms.getRawBufferData()), ms.getTotalBytesCount());
  return {{"room.txt", text},
          {"room.xyz", csv},
          {"room_ascii.ply", ascii},
          {"room_le.ply", binary(false)},
          {"room_be.ply", binary(true)},
          {"room.bin", bin}};
}

Bundle scratchBundle(const std::string& ini)
{
  Bundle b;
  b.first = readAll(scratchDir() + "/" + ini);
  for (const auto& e : std::filesystem::recursive_directory_iterator(scratchDir()))
    if (e.is_regular_file() && e.path().filename() != ini)
      b.files.emplace_back(std::filesystem::relative(e.path(), scratchDir()).string(),
                           readAll(e.path()));
  clearScratch();
  return b;
}
}  // namespace hmcl::fuzz
