# SPDX-License-Identifier: BSD-3-Clause
add_library(hmcl_common STATIC
  src/ini.cpp
  src/progress.cpp)
add_library(hmcl::common ALIAS hmcl_common)
target_include_directories(hmcl_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmcl_common PUBLIC mrpt::config mrpt::system PRIVATE hmcl_warnings)

if(HMCL_BUILD_TESTS)
  hmcl_add_test(NAME test_common SOURCES tests/test_ini.cpp LIBS hmcl_common)
endif()
