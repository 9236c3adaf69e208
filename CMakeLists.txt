# Kestrel: a visual-inertial autonomous drone stack for the DJI Matrice 100 and the Intel ZR300.
cmake_minimum_required(VERSION 3.25)
project(kestrel VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(KESTREL_BUILD_TESTS "Build the test suites" ON)
option(KESTREL_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
set(KESTREL_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined (empty: none)")

# Programs land in build/bin, libraries in build/lib.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(KestrelTarget)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
find_package(Ceres QUIET)
find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs)

if(KESTREL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(KESTREL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Where tests find ../shared (real data); tests skip with a message when it is absent.
set(KESTREL_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "The shared data folder")

add_subdirectory(common)
add_subdirectory(calib)
add_subdirectory(missions)
add_subdirectory(daemon)
add_subdirectory(sim)
add_subdirectory(gcs)
if(KESTREL_BUILD_TESTS)
  add_subdirectory(tests)
endif()
