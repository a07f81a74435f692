# SPDX-License-Identifier: BSD-3-Clause
add_library(hmcl_obs SHARED
  src/CObservationFootContacts.cpp
  src/CObservationTerrainClass.cpp
  src/increment_cov.cpp
  src/robot_pose.cpp
  src/rawlog_entry.cpp
  src/registration.cpp)
add_library(hmcl::obs ALIAS hmcl_obs)
target_include_directories(hmcl_obs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmcl_obs PUBLIC mrpt::obs mrpt::poses PRIVATE Eigen3::Eigen hmcl_warnings)

if(HMCL_BUILD_TESTS)
  hmcl_add_test(NAME test_obs SOURCES tests/test_obs.cpp LIBS hmcl_obs)
endif()
