# SPDX-License-Identifier: BSD-3-Clause
add_executable(hmcl-bench bench_main.cpp bench_pf_step.cpp bench_nearest_point.cpp bench_rng.cpp
  bench_terrain.cpp bench_walk.cpp bench_live.cpp)
target_link_libraries(hmcl-bench PRIVATE hmcl_kernels hmcl_apps hmcl_sim hmcl_pf hmcl_maps hmcl_obs hmcl_terrain ${TORCH_LIBRARIES} mrpt::slam mrpt::config
  opencv_core benchmark::benchmark OpenMP::OpenMP_CXX hmcl_warnings)
target_compile_definitions(hmcl-bench PRIVATE HMCL_SOURCE_DIR="${HMCL_SOURCE_DIR}")
