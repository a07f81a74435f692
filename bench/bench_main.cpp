// SPDX-License-Identifier: BSD-3-Clause
#include <benchmark/benchmark.h>
#include <hmcl/kernels/kernels.h>

int main(int argc, char** argv)
{
  // the instruction set the filter kernels were built for, in the run's header
  benchmark::AddCustomContext("hmcl_kernels", hmcl::kernels::isa());
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
