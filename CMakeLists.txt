cmake_minimum_required(VERSION 3.25)
project(demtrack VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# gnu++20, not c++20: the DEM accuracy oracle needs __float128 literals.
set(CMAKE_CXX_EXTENSIONS ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(DEMTRACK_WERROR "Treat compiler warnings as errors" OFF)
option(DEMTRACK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DEMTRACK_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(DEMTRACK_BUILD_TESTS "Build the GoogleTest suites" ON)
option(DEMTRACK_BUILD_BENCH "Build the Google Benchmark suites" ON)

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(DemtrackCcache)
include(DemtrackDefaults)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
# JSON (header-only): sim/ (recordings' JSON channels) and daemon/ (status).
find_package(nlohmann_json 3 REQUIRED)

# Dependency order (DESIGN.md): daemon -> sim -> devices -> fusion,
# daemon -> drivers. tests/layering_test checks the includes follow it.
add_subdirectory(fusion)
add_subdirectory(drivers)
add_subdirectory(devices)
add_subdirectory(sim)
# client/: the DEM stream receiver for simulators; standard library only.
add_subdirectory(client)
add_subdirectory(daemon)
# packaging/: install rules and the Debian package (CPack).
add_subdirectory(packaging)

# The source tree's path for tests, benchmarks and fuzz targets that read
# shipped files, from one translation unit (tests/source_root.hpp says why).
if(DEMTRACK_BUILD_TESTS OR DEMTRACK_FUZZ OR DEMTRACK_BUILD_BENCH)
  add_library(demtrack_source_root STATIC tests/source_root.cpp)
  demtrack_defaults(demtrack_source_root)
  target_compile_definitions(demtrack_source_root PRIVATE
                             DEMTRACK_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
endif()

# liblo: the reference OSC implementation, a third-party reader for the
# tests of what the VMC output sends and the baseline of bench/daemon's
# osc_bench. The product does not link it.
if((DEMTRACK_BUILD_TESTS OR DEMTRACK_BUILD_BENCH) AND NOT DEMTRACK_FUZZ)
  pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET GLOBAL liblo)
endif()

if(DEMTRACK_BUILD_TESTS OR DEMTRACK_FUZZ)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DEMTRACK_BUILD_BENCH AND NOT DEMTRACK_FUZZ)
  add_subdirectory(bench)
endif()
