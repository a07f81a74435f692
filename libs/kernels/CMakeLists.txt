# SPDX-License-Identifier: BSD-3-Clause
# The vectorized inner loops (include/hmcl/kernels/kernels.h), built apart: with the build
# machine's instruction set and hidden symbols, so only this library's plain-pointer API is
# shared with the rest of the project and Eigen's packet code for this CPU cannot clash with
# the baseline instantiations elsewhere (see doc/benchmarks.md).
option(HMCL_NATIVE_KERNELS "Build the filter kernels for this machine's CPU (-march=native)" ON)
add_library(hmcl_kernels SHARED src/kernels.cpp)
add_library(hmcl::kernels ALIAS hmcl_kernels)
target_include_directories(hmcl_kernels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmcl_kernels PRIVATE Eigen3::Eigen opencv_core hmcl_warnings)
set_target_properties(hmcl_kernels PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
# GCC 12 warns inside its own AVX-512 headers (_mm512_undefined_*) under Eigen: not ours
target_compile_options(hmcl_kernels PRIVATE -O3 -fopenmp-simd -fno-math-errno -Wno-uninitialized
  -Wno-maybe-uninitialized)
if(HMCL_NATIVE_KERNELS)
  target_compile_options(hmcl_kernels PRIVATE -march=native)
endif()
