// SPDX-License-Identifier: BSD-3-Clause
#pragma once
#include <benchmark/benchmark.h>
#include <hmcl/maps/load_maps.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/obs/CObservationTerrainClass.h>
#include <mrpt/config/CConfigFile.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement3D.h>
#include <mrpt/obs/CSensoryFrame.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace hmcl::bench
{
/** The benchmarks' filter scene: a map, actions forward and back, one sensory frame. */
struct Scene
{
  mrpt::maps::CMultiMetricMap::Ptr map;
  mrpt::obs::CActionCollection acts[2];  ///< forward, back
  mrpt::obs::CSensoryFrame sf;
  mrpt::poses::CPose3D x0;
  double course[4];  ///< [Evaluation] region_course: x_min, x_max, y_min, y_max

  /** HL-G: on the Experiment 1 ramp; HL-GC: on the Experiment 3 course at a tile corner. */
  explicit Scene(bool withClass)
  {
    mrpt::config::CConfigFile ini(
        std::string(HMCL_SOURCE_DIR) +
        (withClass ? "/config_ini/exp3_hlgc.ini" : "/config_ini/exp1_hlg.ini"));
    map = hmcl::maps::load_maps(ini);
    const auto r = ini.read_string("Evaluation", "region_course", "", true);
    if (std::sscanf(r.c_str(), "%lf,%lf,%lf,%lf", &course[0], &course[1], &course[2], &course[3]) !=
        4)
      throw std::runtime_error("bench: [Evaluation] region_course is not x0,x1,y0,y1: " + r);
    x0 = withClass ? mrpt::poses::CPose3D(1.0, 1.0, 0.45, 0, 0, 0)
                   : mrpt::poses::CPose3D(0.5, 0.0, 0.56, 0, -12 * M_PI / 180, 0);
    mrpt::obs::CActionRobotMovement3D mv;
    mv.poseChange.mean = mrpt::poses::CPose3D(0.065, 0, 0, 0, 0, 0);
    mv.poseChange.cov.setZero();
    mv.poseChange.cov(0, 0) = mv.poseChange.cov(1, 1) = std::pow(0.0063, 2);
    mv.poseChange.cov(2, 2) = std::pow(0.002, 2);
    mv.poseChange.cov(3, 3) = std::pow(0.15 * M_PI / 180, 2);
    mv.poseChange.cov(4, 4) = mv.poseChange.cov(5, 5) = std::pow(0.05 * M_PI / 180, 2);
    acts[0].insert(mv);
    mv.poseChange.mean = mrpt::poses::CPose3D(-0.065, 0, 0, 0, 0, 0);
    acts[1].insert(mv);
    auto fc = hmcl::obs::CObservationFootContacts::Create();
    const double sx[4] = {1, 1, -1, -1}, sy[4] = {1, -1, 1, -1};
    for (int f = 0; f < 4; ++f)
    {
      // feet below a base 0.45 m above the ground
      const double lx = 0.34 * sx[f], ly = 0.25 * sy[f];
      fc->feet[f].position = {float(lx), float(ly), -0.45f};
      fc->feet[f].contact = true;
    }
    fc->touchdownFoot = 0;
    sf.insert(fc);
    if (withClass)
    {
      auto tc = hmcl::obs::CObservationTerrainClass::Create();
      tc->classNames = {"gum",  "carpet",           "pvc",     "foam",
                        "sand", "artificial_grass", "ceramic", "gravel"};
      tc->probabilities[0] = {0.02f, 0.02f, 0.02f, 0.80f, 0.05f, 0.03f, 0.03f, 0.03f};
      tc->footPositions[0] = fc->feet[0].position;
      sf.insert(tc);
    }
  }
};

inline const Scene& scene(bool withClass)
{
  static const Scene g(false), gc(true);
  return withClass ? gc : g;
}
/** Fails the benchmark if the filter's mean has left the course (the ini's region_course:
 *  off the map every foot would weigh the same constant). With one fixed observation the
 *  cloud may drift across the course to tiles that fit it as well. */
inline void checkOnCourse(benchmark::State& st, const Scene& s, const mrpt::poses::CPose3D& mean)
{
  const double* c = s.course;
  if (!(mean.x() >= c[0] && mean.x() <= c[1] && mean.y() >= c[2] && mean.y() <= c[3]))
    st.SkipWithError("the particles left the course: the benchmark measured the wrong case");
}
}  // namespace hmcl::bench
