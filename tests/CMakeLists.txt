# SPDX-License-Identifier: BSD-3-Clause
hmcl_add_test(NAME test_e2e SOURCES test_e2e.cpp LIBS hmcl_localize hmcl_obs)
add_dependencies(test_e2e haptic-localize haptic-simulate haptic-eval)
if(HMCL_SANITIZE)
  # MRPT's own programs are not built with the sanitizers: loading our sanitized plugins
  # into them needs the runtimes preloaded
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
    OUTPUT_VARIABLE HMCL_LIBASAN OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so
    OUTPUT_VARIABLE HMCL_LIBUBSAN OUTPUT_STRIP_TRAILING_WHITESPACE)
  target_compile_definitions(test_e2e PRIVATE
    HMCL_SANITIZER_PRELOAD="${HMCL_LIBASAN}:${HMCL_LIBUBSAN}")
endif()
hmcl_add_test(NAME test_live SOURCES test_live.cpp LIBS mrpt::system SERIAL)
if(HMCL_SANITIZE)
  target_compile_definitions(test_live PRIVATE
    HMCL_SANITIZER_PRELOAD="${HMCL_LIBASAN}:${HMCL_LIBUBSAN}")
endif()
add_dependencies(test_live haptic-localize robot-emulator hmcl_obs hmcl_hwdrivers)
