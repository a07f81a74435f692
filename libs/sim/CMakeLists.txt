# SPDX-License-Identifier: BSD-3-Clause
add_library(hmcl_sim STATIC
  src/TerrainCourse.cpp
  src/OdometryDrift.cpp
  src/Simulator.cpp
  src/ProbingSimulator.cpp
  src/RawlogStepWriter.cpp
  src/TouchdownSynthesizer.cpp)
add_library(hmcl::sim ALIAS hmcl_sim)
target_include_directories(hmcl_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmcl_sim
  PUBLIC hmcl_maps hmcl_eval mrpt::obs mrpt::random mrpt::config mrpt::io
  PRIVATE hmcl_common mrpt::serialization hmcl_warnings)

if(HMCL_BUILD_TESTS)
  hmcl_add_test(NAME test_sim SOURCES tests/test_sim.cpp LIBS hmcl_sim hmcl_common)
endif()
