# SPDX-License-Identifier: BSD-3-Clause
# The localization pipeline every program shares: the step sources (a rawlog, the live robot),
# the classifier on touchdown signals, ground truth kept from the filter, the start policy,
# the step and the outputs.
add_library(hmcl_localize STATIC
  src/rawlog_source.cpp
  src/step_source.cpp)
add_library(hmcl::localize ALIAS hmcl_localize)
target_include_directories(hmcl_localize PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmcl_localize
  PUBLIC hmcl_pf hmcl_hwdrivers hmcl_obs mrpt::obs mrpt::poses
  PRIVATE hmcl_common mrpt::io mrpt::serialization hmcl_warnings)
