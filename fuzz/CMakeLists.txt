# SPDX-License-Identifier: BSD-3-Clause
# libFuzzer targets over every parser of outside data (doc/fuzzing.md).
# HMCL_FUZZ=ON (clang, scripts/fuzz.sh): fuzz_<name> programs, all built by the target
# hmcl_fuzz, listed with their options in <build>/fuzz/targets.txt.
# Otherwise, with the tests: fuzz_<name>_replay, the same entry point without libFuzzer, and
# a test fuzz_regressions.<name> replaying the seeds and fuzz/regressions/<name>/.
if(HMCL_FUZZ)
  add_custom_target(hmcl_fuzz)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/targets.txt "# name max_len\n")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/preload.txt "${HMCL_ASAN_RUNTIME}\n")
elseif(NOT HMCL_BUILD_TESTS)
  return()
endif()

# the rawlog reader and the ini reading of libs/localize, compiled into the targets (nothing
# else of the library, which links libtorch)
set(HMCL_RAWLOG_SOURCE ${PROJECT_SOURCE_DIR}/libs/localize/src/rawlog_source.cpp)
set(HMCL_LOCALIZE_INCLUDE ${PROJECT_SOURCE_DIR}/libs/localize/include)

# hmcl_fuzz_target(NAME <name> MAX_LEN <bytes> SOURCES <extra sources> LIBS <libs>
#                  [INCLUDES <dirs>])
function(hmcl_fuzz_target)
  cmake_parse_arguments(F "" "NAME;MAX_LEN" "SOURCES;LIBS;INCLUDES" ${ARGN})
  set(src fuzz_${F_NAME}.cpp fuzz_common.cpp alloc_limit.cpp ${F_SOURCES})
  if(HMCL_FUZZ)
    set(t fuzz_${F_NAME})
    add_executable(${t} ${src})
    target_link_options(${t} PRIVATE -fsanitize=fuzzer)
    add_dependencies(hmcl_fuzz ${t})
    file(APPEND ${CMAKE_CURRENT_BINARY_DIR}/targets.txt "${F_NAME} ${F_MAX_LEN}\n")
  else()
    set(t fuzz_${F_NAME}_replay)
    add_executable(${t} ${src} replay_main.cpp)
    add_test(NAME fuzz_regressions.${F_NAME}
      COMMAND ${t} --seeds ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${F_NAME})
  endif()
  set_target_properties(${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${F_INCLUDES})
  target_compile_definitions(${t} PRIVATE HMCL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${t} PRIVATE ${F_LIBS} hmcl_warnings ${CMAKE_DL_LIBS})
endfunction()

hmcl_fuzz_target(NAME rawlog MAX_LEN 100000 SOURCES ${HMCL_RAWLOG_SOURCE}
  INCLUDES ${HMCL_LOCALIZE_INCLUDE} LIBS hmcl_obs hmcl_common mrpt::io mrpt::serialization)
hmcl_fuzz_target(NAME obs MAX_LEN 4096 SOURCES ${HMCL_RAWLOG_SOURCE}
  INCLUDES ${HMCL_LOCALIZE_INCLUDE} LIBS hmcl_obs hmcl_common mrpt::io mrpt::serialization)
hmcl_fuzz_target(NAME maps MAX_LEN 16384 SOURCES map_seeds.cpp
  LIBS hmcl_maps hmcl_common mrpt::io mrpt::serialization)
hmcl_fuzz_target(NAME hmap MAX_LEN 8192 SOURCES map_seeds.cpp
  LIBS hmcl_maps hmcl_common mrpt::io mrpt::serialization)
hmcl_fuzz_target(NAME cloud MAX_LEN 8192 SOURCES map_seeds.cpp
  LIBS hmcl_maps hmcl_common mrpt::io mrpt::serialization)
hmcl_fuzz_target(NAME course MAX_LEN 4096 SOURCES ${PROJECT_SOURCE_DIR}/libs/sim/src/TerrainCourse.cpp
  INCLUDES ${PROJECT_SOURCE_DIR}/libs/sim/include LIBS hmcl_maps mrpt::random)
hmcl_fuzz_target(NAME dataset MAX_LEN 4096 SOURCES ${PROJECT_SOURCE_DIR}/libs/terrain/src/dataset.cpp
  INCLUDES ${PROJECT_SOURCE_DIR}/libs/terrain/include)
hmcl_fuzz_target(NAME ini MAX_LEN 8192
  SOURCES ${PROJECT_SOURCE_DIR}/libs/localize/src/LocalizeConfig.cpp
  INCLUDES ${HMCL_LOCALIZE_INCLUDE} LIBS hmcl_common hmcl_maps hmcl_hwdrivers hmcl_pf hmcl_eval)
hmcl_fuzz_target(NAME datagram MAX_LEN 1024 SOURCES protocol_seeds.cpp LIBS hmcl_hwdrivers)
hmcl_fuzz_target(NAME stream MAX_LEN 32768 SOURCES protocol_seeds.cpp ${HMCL_RAWLOG_SOURCE}
  INCLUDES ${HMCL_LOCALIZE_INCLUDE} LIBS hmcl_hwdrivers hmcl_obs hmcl_common mrpt::io
  mrpt::serialization)
