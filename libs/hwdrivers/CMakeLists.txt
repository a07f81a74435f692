# SPDX-License-Identifier: BSD-3-Clause
# The live path: the wire protocol, UDP, the stream monitor, touchdown segmentation and the
# CGenericSensor driver. A shared library so MRPT's rawlog-grabber loads it with -p.
add_library(hmcl_hwdrivers SHARED
  src/protocol.cpp
  src/UdpSocket.cpp
  src/StreamMonitor.cpp
  src/odometry_cov.cpp
  src/TouchdownSegmenter.cpp
  src/CQuadrupedStateSensor.cpp
  src/StateStreamGenerator.cpp
  src/FaultInjector.cpp
  src/registration.cpp)
add_library(hmcl::hwdrivers ALIAS hmcl_hwdrivers)
target_include_directories(hmcl_hwdrivers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmcl_hwdrivers
  PUBLIC hmcl_obs mrpt::hwdrivers mrpt::obs mrpt::poses mrpt::config Threads::Threads
  PRIVATE hmcl_common ZLIB::ZLIB Eigen3::Eigen mrpt::random hmcl_warnings)

if(HMCL_BUILD_TESTS)
  hmcl_add_test(NAME test_hwdrivers
    SOURCES tests/test_protocol.cpp tests/test_segmenter.cpp tests/test_sensor.cpp
    LIBS hmcl_hwdrivers hmcl_pf hmcl_common)
  target_compile_definitions(test_hwdrivers PRIVATE HMCL_PYTHON="${Python3_EXECUTABLE}")
endif()
