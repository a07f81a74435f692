// SPDX-License-Identifier: BSD-3-Clause
// Nearest-point distance queries on a 50k-point surveyed room (the 3D map M3): MRPT's k-d
// tree vs an OctoMap + dynamicEDT3D distance field, same cloud, same queries, one run.
//   build/bin/hmcl-bench --benchmark_filter=nn_query
#include <benchmark/benchmark.h>
#include <hmcl/maps/CContactPointCloudMap.h>
#include <mrpt/random/RandomGenerators.h>

#include <vector>

namespace
{
/** 50k points on the walls, floor and ceiling of a 5 x 4 x 2.5 m room. */
mrpt::maps::CSimplePointsMap room()
{
  mrpt::random::CRandomGenerator g(1);
  mrpt::maps::CSimplePointsMap m;
  const double W = 5, D = 4, H = 2.5;
  const double areas[6] = {W * D, W * D, W * H, W * H, D * H, D * H};
  double total = 0;
  for (double a : areas) total += a;
  for (int face = 0; face < 6; ++face)
  {
    const int n = int(50000 * areas[face] / total);
    for (int i = 0; i < n; ++i)
    {
      const double u = g.drawUniform(0.0, 1.0), v = g.drawUniform(0.0, 1.0);
      double x = 0, y = 0, z = 0;
      switch (face)
      {
        case 0:
          x = u * W, y = v * D, z = 0;
          break;
        case 1:
          x = u * W, y = v * D, z = H;
          break;
        case 2:
          x = u * W, y = 0, z = v * H;
          break;
        case 3:
          x = u * W, y = D, z = v * H;
          break;
        case 4:
          x = 0, y = u * D, z = v * H;
          break;
        default:
          x = W, y = u * D, z = v * H;
          break;
      }
      m.insertPoint(float(x + 0.003 * g.drawGaussian1D_normalized()),
                    float(y + 0.003 * g.drawGaussian1D_normalized()),
                    float(z + 0.003 * g.drawGaussian1D_normalized()));
    }
  }
  return m;
}

std::vector<std::array<double, 3>> queries()
{
  mrpt::random::CRandomGenerator g(2);
  std::vector<std::array<double, 3>> q(10000);
  for (auto& p : q)
    p = {g.drawUniform(0.05, 4.95), g.drawUniform(0.05, 3.95), g.drawUniform(0.05, 2.45)};
  return q;
}

void nn(benchmark::State& st, hmcl::maps::NearestPointStructure s)
{
  hmcl::maps::CContactPointCloudMap m;
  m.setPoints(room(), s, 0.02, 0.3);  // 2 cm voxels: a 1 cm field of this room is ~10^8 voxels
  const auto q = queries();
  std::size_t i = 0;
  for (auto _ : st)
  {
    const auto& p = q[i++ % q.size()];
    benchmark::DoNotOptimize(m.nearestDistance(p[0], p[1], p[2]));
  }
  st.SetLabel(std::to_string(m.points().size()) + " points");
}
void nn_query_kdtree(benchmark::State& st)
{
  nn(st, hmcl::maps::NearestPointStructure::KdTree);
}
void nn_query_distance_field(benchmark::State& st)
{
  nn(st, hmcl::maps::NearestPointStructure::DistanceField);
}
void nn_build(benchmark::State& st, hmcl::maps::NearestPointStructure s)
{
  const auto pts = room();
  for (auto _ : st)
  {
    hmcl::maps::CContactPointCloudMap m;
    m.setPoints(pts, s, 0.02, 0.3);
  }
}
void nn_build_kdtree(benchmark::State& st)
{
  nn_build(st, hmcl::maps::NearestPointStructure::KdTree);
}
void nn_build_distance_field(benchmark::State& st)
{
  nn_build(st, hmcl::maps::NearestPointStructure::DistanceField);
}
}  // namespace

BENCHMARK(nn_query_kdtree)->Name("nn_query/kdtree");
BENCHMARK(nn_query_distance_field)->Name("nn_query/distance_field");
BENCHMARK(nn_build_kdtree)->Name("nn_build/kdtree")->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(nn_build_distance_field)
    ->Name("nn_build/distance_field")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
