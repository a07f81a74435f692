# SPDX-License-Identifier: BSD-3-Clause
add_library(hmcl_apps STATIC
  lib/src/localize_app.cpp
  lib/src/simulate_app.cpp
  lib/src/eval_app.cpp
  lib/src/run_program.cpp
  lib/src/snapshot.cpp
  lib/src/terrain_train_app.cpp
  lib/src/terrain_classify_app.cpp
  lib/src/robot_emulator_app.cpp
  lib/src/mapgen_app.cpp)
add_library(hmcl::apps ALIAS hmcl_apps)
target_include_directories(hmcl_apps PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/lib/include)
target_link_libraries(hmcl_apps
  PUBLIC hmcl_localize hmcl_pf hmcl_eval hmcl_sim hmcl_maps hmcl_obs hmcl_terrain hmcl_hwdrivers
  PRIVATE hmcl_common mrpt::io mrpt::serialization mrpt::config mrpt::opengl mrpt::img hmcl_warnings)
# MRPT bundles TCLAP as a header-only copy outside the component include paths.
find_path(HMCL_TCLAP_INCLUDE mrpt/3rdparty/tclap/CmdLine.h PATHS /usr/include/mrpt/tclap/include REQUIRED)
target_include_directories(hmcl_apps SYSTEM PRIVATE ${HMCL_TCLAP_INCLUDE})

foreach(prog localize simulate eval mapgen)
  add_executable(haptic-${prog} haptic-${prog}/main.cpp)
  target_link_libraries(haptic-${prog} PRIVATE hmcl_apps hmcl_warnings)
endforeach()
add_executable(robot-emulator robot-emulator/main.cpp)
target_link_libraries(robot-emulator PRIVATE hmcl_apps hmcl_warnings)
foreach(prog train classify)
  add_executable(terrain-${prog} terrain-${prog}/main.cpp)
  target_link_libraries(terrain-${prog} PRIVATE hmcl_apps hmcl_warnings)
endforeach()
