# Google Benchmark suites and benchmark programs. Each area folder
# (bench/fusion, ...) owns its CMakeLists.txt.
find_package(benchmark REQUIRED)

# demtrack_bench(<name> SOURCES <files...> LIBS <targets...>)
function(demtrack_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  demtrack_defaults(${name})
  target_link_libraries(${name} PRIVATE ${B_LIBS} demtrack_source_root benchmark::benchmark
                                benchmark::benchmark_main)
endfunction()

# Every subfolder with a CMakeLists.txt is an area of its own.
file(GLOB areas LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT areas)
foreach(area ${areas})
  if(NOT area STREQUAL "fuzz" AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
