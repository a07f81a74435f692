# SPDX-License-Identifier: BSD-3-Clause
# hmcl_warnings: an interface target every project target links, so that our own code
# builds with -Wall -Wextra -Wpedantic (MRPT headers stay on -isystem via imported targets).
add_library(hmcl_warnings INTERFACE)
target_compile_options(hmcl_warnings INTERFACE -Wall -Wextra -Wpedantic)
option(HMCL_WERROR "Treat warnings as errors" OFF)
if(HMCL_WERROR)
  target_compile_options(hmcl_warnings INTERFACE -Werror)
endif()

# hmcl_add_test(NAME <name> SOURCES <src...> LIBS <libs...> [SERIAL])
# SERIAL: its tests never run beside other tests (they bind fixed ports, stream for seconds).
function(hmcl_add_test)
  # ENV: environment entries (VAR=value) of the test's runs
  cmake_parse_arguments(T "SERIAL" "NAME" "SOURCES;LIBS;ENV" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest_main GTest::gmock hmcl_warnings)
  target_compile_definitions(${T_NAME} PRIVATE HMCL_SOURCE_DIR="${HMCL_SOURCE_DIR}"
    HMCL_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}" HMCL_LIB_DIR="${CMAKE_LIBRARY_OUTPUT_DIRECTORY}")
  set_target_properties(${T_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  set(props)
  if(T_SERIAL)
    list(APPEND props RUN_SERIAL TRUE)
  endif()
  if(T_ENV)
    list(APPEND props ENVIRONMENT "${T_ENV}")
  endif()
  if(props)
    gtest_discover_tests(${T_NAME} DISCOVERY_TIMEOUT 60 WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
      PROPERTIES ${props})
  else()
    gtest_discover_tests(${T_NAME} DISCOVERY_TIMEOUT 60 WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  endif()
endfunction()
