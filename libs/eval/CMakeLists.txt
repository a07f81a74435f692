# SPDX-License-Identifier: BSD-3-Clause
add_library(hmcl_eval STATIC
  src/trajectory.cpp
  src/plots.cpp)
add_library(hmcl::eval ALIAS hmcl_eval)
target_include_directories(hmcl_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmcl_eval PUBLIC mrpt::poses PRIVATE mrpt::system hmcl_warnings)

if(HMCL_BUILD_TESTS)
  hmcl_add_test(NAME test_eval SOURCES tests/test_eval.cpp LIBS hmcl_eval)
endif()
