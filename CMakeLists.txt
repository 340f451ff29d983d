cmake_minimum_required(VERSION 3.20)
project(ZeroCast VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ZC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ZC_BUILD_BENCH "Build zerocast-bench (Google Benchmark, zfp peer)" ON)
option(ZC_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(ZC_TSAN "Build with the thread sanitizer (not with ZC_SANITIZE)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ZcDependencies)
include(GNUInstallDirs)
# The OpenImageIO module's directory in an installed tree (common/image finds it from bin/).
set(ZC_INSTALL_MODULEDIR "${CMAKE_INSTALL_LIBDIR}/zerocast" CACHE STRING
  "where `cmake --install` puts libzc_image_oiio.so (relative to the prefix)")

# Warnings and the floating-point contract every target shares. Frames must be bit-identical
# across machines (DESIGN §3): no fast-math, no FMA contraction.
add_library(zc_warnings INTERFACE)
add_library(zc::warnings ALIAS zc_warnings)
target_compile_options(zc_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion -ffp-contract=off -fno-fast-math)
# x86-64-v2 (SSE4.2, POPCNT: every x86 PC since about 2009) for the codec's bit twiddling;
# hot kernels add AVX2 clones chosen at run time. Integer decode is exact on every variant.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set(ZC_ARCH "x86-64-v2" CACHE STRING "-march value for x86-64 builds")
  target_compile_options(zc_warnings INTERFACE -march=${ZC_ARCH})
endif()
if(ZC_SANITIZE)
  target_compile_options(zc_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(zc_warnings INTERFACE -fsanitize=address,undefined)
endif()
if(ZC_TSAN)
  target_compile_options(zc_warnings INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(zc_warnings INTERFACE -fsanitize=thread)
endif()

add_subdirectory(common/util)
add_subdirectory(proto)
add_subdirectory(common/net)
add_subdirectory(common/image)
add_subdirectory(common/volume)
add_subdirectory(common/codec)
add_subdirectory(common/render)
add_subdirectory(common/farm)
add_subdirectory(common/redist)
add_subdirectory(master)
add_subdirectory(worker)
add_subdirectory(client)
if(ZC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
include(ZcInstall)
if(ZC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
