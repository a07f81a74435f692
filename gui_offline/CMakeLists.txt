# SPDX-License-Identifier: BSD-3-Clause
# haptic-viewer: the offline viewer (MRPT's CDisplayWindowGUI window, CFBORender headless).
find_package(MRPT 2.5 REQUIRED COMPONENTS gui opengl img)

add_library(hmcl_viewer STATIC
  src/ViewerRun.cpp
  src/ViewerScene.cpp
  src/viewer_app.cpp)
target_include_directories(hmcl_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmcl_viewer
  PUBLIC hmcl_localize mrpt::opengl mrpt::img
  PRIVATE hmcl_apps hmcl_common mrpt::gui hmcl_warnings)
target_include_directories(hmcl_viewer SYSTEM PRIVATE ${HMCL_TCLAP_INCLUDE})

add_executable(haptic-viewer haptic-viewer/main.cpp)
target_link_libraries(haptic-viewer PRIVATE hmcl_viewer hmcl_warnings)

if(HMCL_BUILD_TESTS)
  set(viewer_env)
  if(HMCL_SANITIZE)
    # MRPT's nanogui frees its widgets with Eigen's aligned delete (free) where C++17 code
    # allocates them with operator new: ASan's new/free check is off for the viewer's runs
    set(viewer_env "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:alloc_dealloc_mismatch=0")
  endif()
  hmcl_add_test(NAME test_viewer SOURCES tests/test_viewer.cpp
    LIBS hmcl_viewer hmcl_hwdrivers mrpt::img mrpt::system ENV ${viewer_env})
  add_dependencies(test_viewer haptic-viewer)
  target_include_directories(test_viewer PRIVATE ${HMCL_SOURCE_DIR}/tests)
endif()
