# SPDX-License-Identifier: BSD-3-Clause
# Terrain classification (issue 3). So far: the dataset format; the network (libtorch)
# comes next.
add_library(hmcl_terrain STATIC
  src/dataset.cpp
  src/TerrainNet.cpp
  src/training.cpp
  src/TerrainClassifier.cpp)
add_library(hmcl::terrain ALIAS hmcl_terrain)
target_include_directories(hmcl_terrain PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmcl_terrain PUBLIC hmcl_obs mrpt::config PRIVATE hmcl_common ${TORCH_LIBRARIES} opencv_ml opencv_core hmcl_warnings)

if(HMCL_BUILD_TESTS)
  hmcl_add_test(NAME test_terrain SOURCES tests/test_dataset.cpp tests/test_network.cpp LIBS hmcl_terrain hmcl_sim hmcl_common)
endif()
