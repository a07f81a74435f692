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

if(HMCL_BUILD_TESTS)
  hmcl_add_test(NAME test_localize
    SOURCES tests/test_config.cpp tests/test_outputs.cpp tests/test_pipeline.cpp
    LIBS hmcl_localize mrpt::system)
endif()
