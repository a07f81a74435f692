# SPDX-License-Identifier: BSD-3-Clause
add_library(hmcl_maps SHARED
  src/CElevationGridMap.cpp
  src/CContactPointCloudMap.cpp
  src/CTerrainClassGridMap.cpp
  src/load_maps.cpp
  src/registration.cpp
  src/mapgen.cpp
  src/ply_check.cpp
  src/GridTiles.cpp)
add_library(hmcl::maps ALIAS hmcl_maps)
target_include_directories(hmcl_maps PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmcl_maps
  PUBLIC hmcl_obs hmcl_kernels mrpt::maps
  PRIVATE hmcl_common OpenMP::OpenMP_CXX dynamicedt3d octomap octomath mrpt::opengl mrpt::img opencv_core opencv_imgproc opencv_imgcodecs hmcl_warnings)

if(HMCL_BUILD_TESTS)
  hmcl_add_test(NAME test_maps SOURCES tests/test_elevation_map.cpp tests/test_point_cloud_map.cpp
    tests/test_class_map.cpp tests/test_mapgen.cpp tests/test_tiled_map.cpp LIBS hmcl_maps hmcl_common opencv_imgcodecs mrpt::random)
endif()
