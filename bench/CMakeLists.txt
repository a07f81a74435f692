# SPDX-License-Identifier: BSD-3-Clause
add_library(hmcl_bench_site STATIC site.cpp)
target_link_libraries(hmcl_bench_site PUBLIC hmcl_maps PRIVATE hmcl_warnings)
add_executable(hmcl-site hmcl_site.cpp)
target_link_libraries(hmcl-site PRIVATE hmcl_bench_site hmcl_maps hmcl_common mrpt::config hmcl_warnings)
target_include_directories(hmcl-site SYSTEM PRIVATE ${HMCL_TCLAP_INCLUDE})
add_executable(hmcl-bench bench_main.cpp bench_pf_step.cpp bench_nearest_point.cpp bench_rng.cpp
  bench_terrain.cpp bench_walk.cpp bench_live.cpp bench_map.cpp)
target_link_libraries(hmcl-bench PRIVATE hmcl_bench_site hmcl_common hmcl_kernels hmcl_apps hmcl_localize hmcl_sim hmcl_pf hmcl_maps hmcl_obs hmcl_terrain ${TORCH_LIBRARIES} mrpt::slam mrpt::config
  opencv_core benchmark::benchmark OpenMP::OpenMP_CXX hmcl_warnings)
target_compile_definitions(hmcl-bench PRIVATE HMCL_SOURCE_DIR="${HMCL_SOURCE_DIR}"
  HMCL_BINARY_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(hmcl-bench hmcl-site)
