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

if(DEMTRACK_BUILD_TESTS OR DEMTRACK_FUZZ)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DEMTRACK_BUILD_BENCH AND NOT DEMTRACK_FUZZ)
  add_subdirectory(bench)
endif()
