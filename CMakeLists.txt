cmake_minimum_required(VERSION 3.25)
project(anacald VERSION 0.1.0 DESCRIPTION "Cluster weak-lensing measurement service (AnaCal/FPFS)" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ANACAL_BUILD_TESTS "Build the GoogleTest suites" ON)
option(ANACAL_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(ANACAL_WERROR "Treat warnings as errors" OFF)

add_compile_options(-Wall -Wextra)
# Bit-level agreement with the reference implementations needs IEEE evaluation as written:
# no fused multiply-add contraction (it changes k-space cut tests on lattice points).
add_compile_options(-ffp-contract=off)
if(ANACAL_WERROR)
  add_compile_options(-Werror)
endif()

# Reference data sits beside the checkout (../shared); tests find it relative to the source tree.
get_filename_component(ANACAL_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)

find_package(PkgConfig REQUIRED)
pkg_check_modules(CFITSIO REQUIRED IMPORTED_TARGET cfitsio)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)

include(cmake/AnacalHelpers.cmake)
include(cmake/GitRevision.cmake)

add_subdirectory(core)
add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(client)

if(ANACAL_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ANACAL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
