# SPDX-License-Identifier: BSD-3-Clause
cmake_minimum_required(VERSION 3.16)
project(haptic-mcl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(HMCL_BUILD_TESTS "Build unit and end-to-end tests" ON)
option(HMCL_BUILD_BENCH "Build Google Benchmark programs" ON)
option(HMCL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (scripts/test.sh --sanitize)" OFF)
if(HMCL_SANITIZE)
  # every UB report is fatal; alignment reports only go through the runtime's suppressions
  # first (scripts/ubsan.supp: MRPT's opengl classes, over-aligned in its headers, come from
  # its own allocations at 16 bytes)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined -fsanitize-recover=alignment)
  add_link_options(-fsanitize=address,undefined)
endif()
option(HMCL_FUZZ "Build the libFuzzer targets of fuzz/ (clang; scripts/fuzz.sh)" OFF)
if(HMCL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR HMCL_SANITIZE)
    message(FATAL_ERROR "HMCL_FUZZ needs clang++ (CMAKE_CXX_COMPILER) and HMCL_SANITIZE=OFF")
  endif()
  # the libraries get coverage instrumentation and both sanitizers; the fuzz targets add
  # libFuzzer's main (fuzz/CMakeLists.txt)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)
  # GCC's warning options and clang's vectorizer remarks on the kernels are noise here
  add_compile_options(-Wno-unknown-warning-option -Wno-pass-failed)
  # the sanitizer runtime as a shared library, so fuzz/alloc_limit.cpp can pass allocations on
  # to it (scripts/fuzz.sh preloads it, ahead of libstdc++)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libclang_rt.asan-x86_64.so
    OUTPUT_VARIABLE HMCL_ASAN_RUNTIME OUTPUT_STRIP_TRAILING_WHITESPACE)
  get_filename_component(HMCL_ASAN_RUNTIME_DIR ${HMCL_ASAN_RUNTIME} DIRECTORY)
  add_link_options(-fsanitize=address,undefined -shared-libsan -Wl,-rpath,${HMCL_ASAN_RUNTIME_DIR})
endif()

find_package(MRPT 2.5 REQUIRED COMPONENTS slam maps obs bayes poses opengl img
  serialization io config rtti system math random containers hwdrivers)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs ml)
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(octomap REQUIRED)
find_package(dynamicEDT3D REQUIRED)
find_package(Torch REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter)

include(cmake/HmclWarnings.cmake)

if(HMCL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# Source-tree paths the tests need (committed rawlogs, configs, maps).
set(HMCL_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(libs/common)
add_subdirectory(libs/kernels)
add_subdirectory(libs/obs)
add_subdirectory(libs/maps)
add_subdirectory(libs/eval)
add_subdirectory(libs/pf)
add_subdirectory(libs/sim)
add_subdirectory(libs/hwdrivers)
add_subdirectory(libs/terrain)
add_subdirectory(libs/localize)
add_subdirectory(apps)
add_subdirectory(gui_offline)
if(HMCL_BUILD_TESTS)
  add_subdirectory(tests)
endif()
add_subdirectory(fuzz)
if(HMCL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
