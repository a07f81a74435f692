# SPDX-License-Identifier: BSD-3-Clause
# The localization pipeline every program shares: the step sources (a rawlog, the live robot),
# the classifier on touchdown signals, ground truth kept from the filter, the start policy,
# the step and the outputs.
add_library(hmcl_localize STATIC
  src/rawlog_source.cpp
  src/step_source.cpp
  src/LocalizeConfig.cpp
  src/TouchdownClassifier.cpp
  src/ClassAgreement.cpp
  src/StartPolicy.cpp
  src/OutputWriter.cpp
  src/evaluation.cpp
  src/Pipeline.cpp
  src/LocalizeRun.cpp)
add_library(hmcl::localize ALIAS hmcl_localize)
target_include_directories(hmcl_localize PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmcl_localize
  PUBLIC hmcl_pf hmcl_maps hmcl_eval hmcl_hwdrivers hmcl_obs hmcl_common mrpt::obs mrpt::poses
  mrpt::maps
  PRIVATE hmcl_terrain mrpt::io mrpt::serialization hmcl_warnings)
