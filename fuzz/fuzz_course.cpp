// SPDX-License-Identifier: BSD-3-Clause
// Target: a terrain course file (libs/sim TerrainCourse::parse, the simulator's terrain as
// data), then the queries the simulator makes of it (heights, roughness, materials) and,
// for a grid of modest size, its survey and class layer.
#include <hmcl/sim/TerrainCourse.h>

#include <cmath>

#include "fuzz_common.h"

std::vector<hmcl::fuzz::Seed> hmcl::fuzz::seeds()
{
  return {{"exp1_course.txt", sourceFile("maps/exp1/course.txt")},
          {"exp3_course.txt", sourceFile("maps/exp3/course.txt")},
          {"channel_course.txt", sourceFile("maps/channel/course.txt")}};
}

int hmcl::fuzz::testOneInput(const uint8_t* data, std::size_t size)
{
  const std::string origin = "course.txt";
  hmcl::sim::TerrainCourse c;
  try
  {
    c = hmcl::sim::TerrainCourse::parse(std::string(reinterpret_cast<const char*>(data), size),
                                        origin);
  }
  catch (const std::exception& e)
  {
    hmcl::fuzz::expectNamed(e, origin);
    return 0;
  }
  for (double fx : {-0.1, 0.0, 0.25, 0.5, 0.93, 1.0})
    for (double fy : {0.0, 0.4, 1.0, 1.2})
    {
      const double x = c.x_min + fx * (c.x_max - c.x_min), y = c.y_min + fy * (c.y_max - c.y_min);
      c.height(x, y);
      c.materialAt(x, y);
      c.roughness(x, y, 0.05);
    }
  // the survey's grid is as large as the course asks: only small ones here
  const double cells =
      ((c.x_max - c.x_min) / c.resolution + 1) * ((c.y_max - c.y_min) / c.resolution + 1);
  if (!(cells <= 40000)) return 0;
  try
  {
    const auto m = c.survey(0.001, 1);
    if (!c.classes().empty()) c.classMap(m, c.classSurvey());
  }
  catch (const std::exception& e)
  {
    hmcl::fuzz::expectNamed(e, "");
    hmcl::fuzz::note(std::string("survey refused: ") + e.what());
  }
  return 0;
}
