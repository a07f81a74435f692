# SPDX-License-Identifier: BSD-3-Clause
add_library(hmcl_pf STATIC
  src/CHapticPF.cpp
  src/CHapticPF_hypotheses.cpp
  src/CHapticLocalizer.cpp
  src/LineageStore.cpp
  src/LostDetector.cpp
  src/MotionModel.cpp
  src/RivalTest.cpp)
add_library(hmcl::pf ALIAS hmcl_pf)
target_include_directories(hmcl_pf PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmcl_pf
  PUBLIC hmcl_maps mrpt::bayes mrpt::slam mrpt::random mrpt::poses
  PRIVATE hmcl_common hmcl_kernels hmcl_warnings OpenMP::OpenMP_CXX)

if(HMCL_BUILD_TESTS)
  hmcl_add_test(NAME test_pf SOURCES tests/test_pf.cpp LIBS hmcl_pf hmcl_maps)
  hmcl_add_test(NAME test_motion_model SOURCES tests/test_motion_model.cpp LIBS hmcl_pf)
  hmcl_add_test(NAME test_rival_test SOURCES tests/test_rival_test.cpp LIBS hmcl_pf)
  hmcl_add_test(NAME test_lost_detector SOURCES tests/test_lost_detector.cpp LIBS hmcl_pf)
  hmcl_add_test(NAME test_lost_found SOURCES tests/test_lost_found.cpp LIBS hmcl_pf hmcl_maps hmcl_common)
endif()
